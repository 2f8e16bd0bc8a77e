# Rules of the hardware stage (see docs/contracts.md).
