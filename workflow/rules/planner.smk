# Rules of the planner stage (see docs/contracts.md).
