"""CoralPlan reproduction: the logic behind every rule of the Snakemake workflow."""

from coralplan.runtime import pin_numerics

__version__ = "0.1.0"

# Before anything can import torch: see coralplan.runtime (CPU numerics).
NUMERICS = pin_numerics()
