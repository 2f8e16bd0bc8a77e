# Rules of the sim stage (see docs/contracts.md).
