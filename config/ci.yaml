# The small CI subset: used with `snakemake --configfile config/ci.yaml`.
# Overrides the embedded default (config/config.yaml) key by key.
data:
  generator:
    synthetic_counts: {healthy: 24, partial_bleaching: 24, severe_bleaching: 24, dead: 24}
    wild_complete_counts: {healthy: 2, partial_bleaching: 2, severe_bleaching: 1, dead: 1}
    wild_indeterminate: 2
    physical_views_per_target: 2
  split:
    per_class: 20
