#!/usr/bin/env bash
# Runs the small CI subset (config/ci.yaml) in a copy of the working tree at
# DEST, so a developer's own results/ is never touched. Extra arguments go to
# snakemake.
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
dest=${1:?usage: run_subset.sh DEST [snakemake args...]}
shift
rm -rf "$dest"
mkdir -p "$dest"
(cd "$repo" && git ls-files -z --cached --others --exclude-standard | xargs -0 cp --parents -t "$dest")
cd "$dest"
"$repo/.venv/bin/snakemake" --configfile config/ci.yaml --cores 2 "$@"
