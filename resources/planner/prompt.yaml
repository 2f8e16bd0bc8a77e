# The one CoralPlan prompt template (paper, "Task Formulation"). Every setting,
# base model and split uses it. `{instruction}` is replaced by the operator
# instruction; the image-only reference uses `user_without_instruction` (the
# identical recipe without the instruction); the instruction-only control
# simply has no image in the message. The answer is the plan as one JSON
# object with the four slots, serialised by coralplan.planner.parser.plan_to_json.
system: >-
  You are CoralPlan, the observation planner of an underwater inspection robot.
  Answer with one JSON object with the keys primitive, view, priority and task_type.
user_with_instruction: "Operator instruction: {instruction}\nReturn the observation plan as JSON."
user_without_instruction: "Return the observation plan as JSON."
