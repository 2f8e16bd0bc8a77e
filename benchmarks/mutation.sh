#!/usr/bin/env bash
# Mutation testing of the modules that implement the paper's definitions, with
# mutmut (pinned in the dev part of environment.lock). A benchmark, not part of
# CI: it prints, per module, how many mutants the module's tests kill.
#
#   bash benchmarks/mutation.sh                      # every module below
#   bash benchmarks/mutation.sh coralplan/planner/parser.py
#
# Each module is mutated in its own scratch copy of the package and tests
# ($MUTATION_DIR/<module>, default /tmp/coralplan-mutation), with only the test
# files that exercise it (TESTS below), so a run never touches the checkout.
# MUTATION_CHILDREN (default 1) mutants run at a time. Surviving mutants are
# listed in $MUTATION_DIR/<module>/survivors.txt (`mutmut show NAME` there shows
# one); each is killed by a test or listed in tests/mutation_survivors.md as
# equivalent, with the reason.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
work=${MUTATION_DIR:-/tmp/coralplan-mutation}
children=${MUTATION_CHILDREN:-1}

declare -A TESTS=(
  [coralplan/scoring/metrics.py]="tests/scoring/test_metrics.py tests/report/test_known_answers.py"
  [coralplan/scoring/rescore.py]="tests/scoring/test_rescore.py tests/scoring/test_margins.py tests/scoring/test_metrics.py tests/scoring/test_targets_table.py tests/scoring/test_assumptions_table.py tests/report/test_known_answers.py"
  [coralplan/hardware/paired.py]="tests/hardware/test_paired.py tests/report/test_known_answers.py"
  [coralplan/planner/parser.py]="tests/planner/test_parser.py"
  [coralplan/planner/metrics.py]="tests/planner/test_metrics.py tests/planner/test_scores.py"
)
ORDER=(coralplan/scoring/metrics.py coralplan/scoring/rescore.py coralplan/hardware/paired.py
  coralplan/planner/parser.py coralplan/planner/metrics.py)
modules=("$@")
[ "${#modules[@]}" -gt 0 ] || modules=("${ORDER[@]}")

toml_list() { printf '"%s", ' "$@" | sed 's/, $//'; }

summary=()
for module in "${modules[@]}"; do
  [ -n "${TESTS[$module]:-}" ] || { echo "mutation: no tests listed for $module" >&2; exit 2; }
  dir=$work/$(echo "${module%.py}" | tr / .)
  rm -rf "$dir"
  mkdir -p "$dir"
  cp -r coralplan tests resources config workflow pyproject.toml "$dir"/
  find "$dir" -name __pycache__ -prune -exec rm -rf {} +
  # shellcheck disable=SC2086
  cat >>"$dir/pyproject.toml" <<EOF

[tool.mutmut]
source_paths = ["coralplan"]
only_mutate = ["$module"]
also_copy = ["resources", "config", "workflow"]
pytest_add_cli_args_test_selection = [$(toml_list ${TESTS[$module]})]
# A worker forked from mutmut's process hangs in a MuJoCo episode test until it times
# out, which would count as a kill; a fork server's workers start clean.
process_isolation = "forkserver"
EOF
  echo "== mutmut on $module ($(date -u +%H:%M:%S); log: $dir/run.log)"
  start=$SECONDS
  # PYTHONPATH would import the checkout instead of mutmut's mutated copy.
  (cd "$dir" && env -u PYTHONPATH MUJOCO_GL="${MUJOCO_GL:-egl}" OMP_NUM_THREADS=1 \
    "$root/.venv/bin/python" -m mutmut run --max-children "$children") >"$dir/run.log" 2>&1 || {
    echo "mutation: mutmut failed on $module (see $dir/run.log)" >&2
    tail -20 "$dir/run.log" >&2
    exit 1
  }
  (cd "$dir" && env -u PYTHONPATH "$root/.venv/bin/python" -m mutmut export-cicd-stats >/dev/null)
  (cd "$dir" && env -u PYTHONPATH "$root/.venv/bin/python" -m mutmut results) | grep -v ': killed$' >"$dir/survivors.txt" || true
  line=$("$root/.venv/bin/python" - "$dir/mutants/mutmut-cicd-stats.json" "$module" $((SECONDS - start)) <<'PY'
import json
import sys

s = json.load(open(sys.argv[1]))
# Killed: a test failed (or the mutant timed out); every other mutant is not killed.
killed = s["killed"] + s["timeout"]
total = s["total"] - s["skipped"]
score = 100 * killed / total if total else float("nan")
print(f"{sys.argv[2]}: {score:.1f}% killed ({killed}/{total}; survived {s['survived']}, "
      f"no tests {s['no_tests']}, suspicious {s['suspicious']}) in {sys.argv[3]} s")
PY
)
  echo "$line"
  summary+=("$line")
done
echo "== mutation score (mutmut $("$root/.venv/bin/python" -c 'import importlib.metadata as m; print(m.version("mutmut"))'), $children at a time)"
printf '%s\n' "${summary[@]}"
