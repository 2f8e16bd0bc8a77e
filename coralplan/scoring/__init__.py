"""Pure scoring functions shared by simulation and hardware (paper, Sec. IV-C/D)."""
