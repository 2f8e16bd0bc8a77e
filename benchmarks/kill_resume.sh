#!/usr/bin/env bash
# A hard kill and a resume give the same results as an uninterrupted run (prints
# figures; not a test). Runs the CI subset in a copy of this tree (as
# scripts/run_subset.sh does), kills Snakemake and every job it started with
# SIGKILL after KILL_AFTER seconds (as a power loss would), then runs
# `snakemake --unlock` and the same command again, and compares results/ with an
# uninterrupted CI-subset run REFERENCE (logs and benchmark timings aside).
#
#   bash benchmarks/kill_resume.sh REFERENCE [KILL_AFTER=60] [DEST=/tmp/coralplan-kill-resume]
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
reference=${1:?usage: kill_resume.sh REFERENCE_TREE [KILL_AFTER] [DEST]}
kill_after=${2:-60}
dest=${3:-/tmp/coralplan-kill-resume}
snakemake=("$repo/.venv/bin/snakemake" --configfile config/ci.yaml --cores 2)

rm -rf "$dest"
mkdir -p "$dest"
(cd "$repo" && git ls-files -z --cached --others --exclude-standard | xargs -0 cp --parents -t "$dest")
cd "$dest"
export PYTHONPATH=$dest

setsid "${snakemake[@]}" >kill.log 2>&1 &
leader=$!
sleep "$kill_after"
kill -KILL -- -"$leader" 2>/dev/null || true
wait "$leader" 2>/dev/null || true
echo "killed after ${kill_after} s: $(grep -c 'Finished jobid' kill.log) jobs had finished"
echo "partial files the killed jobs left: $(find results -name '.*.partial-*' | wc -l)"

set +e
"${snakemake[@]}" >resume-locked.log 2>&1
echo "rerun without unlocking: exit $? ($(grep -c 'LockException' resume-locked.log) LockException)"
set -e
"${snakemake[@]}" --unlock >unlock.log 2>&1
start=$(date +%s)
"${snakemake[@]}" >resume.log 2>&1
echo "resumed: $(grep -c 'Finished jobid' resume.log) jobs in $(($(date +%s) - start)) s"

# `-x logs` would also skip results/hardware/logs (the twin's recordings): drop
# only the top-level logs and timings, and compare every other file.
set +e
diff -rq "$reference/results" results -x benchmarks | grep -v "results/logs" >differences.txt
set -e
echo "results differing from the uninterrupted run: $(wc -l <differences.txt)"
head -20 differences.txt
