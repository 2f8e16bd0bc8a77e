# Local workflow profile. Snakemake loads it automatically for this workflow
# and it overrides a `--profile` key by key, so it holds only run behaviour
# that is right everywhere: no executor, no resources, no job limits (those
# belong to profiles/slurm and profiles/paper-slurm, which are used with
# `--workflow-profile`, replacing this file). `--workflow-profile none`
# turns it off.
cores: all
printshellcmds: true
rerun-incomplete: true
keep-going: false
show-failed-logs: true
