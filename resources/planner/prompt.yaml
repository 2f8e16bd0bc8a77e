# The one CoralPlan prompt template (paper, "Task Formulation"). Every setting,
# base model and split uses it. `{instruction}` is replaced by the operator
# instruction; the image-only reference uses `user_without_instruction` (the
# identical recipe without the instruction); the instruction-only control
# simply has no image in the message. The answer is the plan as one JSON
# object with the four slots, serialised by coralplan.planner.parser.plan_to_json.
system: "You are CoralPlan, an underwater inspection planner. Reply with a JSON plan: primitive, view, priority, task_type."
user_with_instruction: "Instruction: {instruction}"
user_without_instruction: "Plan the observation."
