# Rules of the scoring stage (see docs/contracts.md).
