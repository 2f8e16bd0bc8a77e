"""CoralPlan planner stage: tiny/7B Qwen2.5-VL base, LoRA per seed, controls, Table I."""
