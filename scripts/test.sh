#!/usr/bin/env bash
# The project's test command (what .ci/run calls): installs, then lint and
# format checks, a dry run of the full default DAG, a real run of the small CI
# subset, the unit tests, and beside them the SLURM cluster check of the same
# subset.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install.sh
export MUJOCO_GL=${MUJOCO_GL:-egl} PYTHONHASHSEED=0
bin=.venv/bin

echo "== lint and format"
"$bin/ruff" check coralplan tests benchmarks
"$bin/ruff" format --check coralplan tests benchmarks
"$bin/snakefmt" --check Snakefile workflow
"$bin/snakemake" --lint

echo "== dry run of the full default DAG"
"$bin/snakemake" -n --quiet rules

# The subset runs before the unit tests: the rerun-scope tests dry-run config
# changes on this finished run (tests/test_workflow.py).
subset=${CORALPLAN_SUBSET_DIR:-/tmp/coralplan-ci-subset}
echo "== the CI subset, for real"
bash scripts/run_subset.sh "$subset"

# Outputs that move fail CI until resources/repro/ci-subset.json is regenerated
# (the command is printed; README "Did my run reproduce?").
echo "== the CI subset against its committed reproduction manifest"
"$bin/python" -m coralplan.report verify --quiet --results "$subset/results" \
  --configfile config/ci.yaml --against resources/repro/ci-subset.json

# The real-SLURM check never skips silently; on CI (CI=true) a skip fails the
# command unless CORALPLAN_SKIP_CLUSTER=1 disables the check explicitly.
cluster_pid=""
if [ "${CORALPLAN_SKIP_CLUSTER:-0}" = 1 ]; then
  echo "== SKIPPED: the CI subset through a real SLURM (CORALPLAN_SKIP_CLUSTER=1)"
elif [ -x scripts/slurm/ci_cluster_test.sh ]; then
  # It runs beside the unit tests: the plugin runs the jobs of a SLURM group job
  # one at a time, so the check keeps about one of two CPUs busy for most of its
  # run, and waits on status polls (docs/cluster.md, "The cluster path in CI").
  # Its output follows the unit tests'. A failure elsewhere waits for it to end
  # (its own trap stops the daemons) and still prints its log.
  cluster_log=$(mktemp /tmp/coralplan-cluster-check.XXXXXX)
  echo "== the CI subset through a real SLURM on loopback: started beside the unit tests (log: $cluster_log)"
  CORALPLAN_SUBSET_DIR="$subset" bash scripts/slurm/ci_cluster_test.sh >"$cluster_log" 2>&1 &
  cluster_pid=$!
elif [ "${CI:-}" = true ]; then
  echo "error: scripts/slurm/ci_cluster_test.sh is not executable: the real-SLURM check" \
    "would be skipped on CI (set CORALPLAN_SKIP_CLUSTER=1 to skip it on purpose)" >&2
  exit 1
else
  echo "== SKIPPED: the CI subset through a real SLURM (scripts/slurm/ci_cluster_test.sh not executable)"
fi
cluster_check() {  # waits for the SLURM check, prints its log; its exit status
  local rc=0
  wait "$cluster_pid" || rc=$?
  cluster_pid=""
  cat "$cluster_log"
  rm -f "$cluster_log"
  return "$rc"
}
trap 'if [ -n "$cluster_pid" ]; then echo "== waiting for the SLURM check to end"; cluster_check || true; fi' EXIT

echo "== unit tests"
CORALPLAN_FINISHED_SUBSET="$subset" "$bin/pytest" -q

# The determinism tests once more under a random hash seed (printed, to rerun it).
seed=$(((RANDOM << 15 | RANDOM) + 1))
echo "== determinism tests, PYTHONHASHSEED=$seed"
PYTHONHASHSEED=$seed "$bin/pytest" -q -k "determinis or identical"

if [ -n "$cluster_pid" ]; then
  echo "== the CI subset through a real SLURM on loopback (ran beside the unit tests)"
  cluster_check
fi
