"""CoralPlan reproduction: the logic behind every rule of the Snakemake workflow."""

__version__ = "0.1.0"
