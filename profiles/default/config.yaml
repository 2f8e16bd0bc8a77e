# Local workflow profile. Snakemake loads it automatically for this workflow
# and it overrides a `--profile` key by key, so it holds only run behaviour
# that is right everywhere: no executor, no job limits, no partition or
# account (those belong to profiles/slurm and profiles/paper-slurm, which are
# used with `--workflow-profile`, replacing this file). `--workflow-profile
# none` turns it off.
cores: all
printshellcmds: true
rerun-incomplete: true
keep-going: false
show-failed-logs: true
# What a rule without a `resources:` block asks for (most small jobs: one
# table, figure or scoring pass); heavier rules declare their own. The SLURM
# profiles repeat it (at least these values). A `--profile` of your own that
# sets default-resources (a partition, say) is overridden by this key: put
# those in a workflow profile (`--workflow-profile`, like profiles/slurm).
default-resources:
  mem_mb: 1000
  runtime: 5
