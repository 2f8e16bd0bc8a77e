# Rules of the report stage (see docs/contracts.md).
