# The paper-scale profile: used with `snakemake --configfile config/paper.yaml`
# (and, on a cluster, `--workflow-profile profiles/paper-slurm`). Overrides the
# embedded default key by key. Point data.release.root at a CoralVLM release to
# use the real records instead of the procedural generator.
data:
  source: procedural
