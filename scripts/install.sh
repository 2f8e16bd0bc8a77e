#!/usr/bin/env bash
# Installs everything the workflow needs on a fresh Debian machine: the Debian
# libraries for headless MuJoCo rendering (EGL and OSMesa through Mesa) and a
# virtual environment .venv with the exact Python packages of environment.lock
# plus the coralplan package itself. Safe to rerun.
set -euo pipefail
cd "$(dirname "$0")/.."

debs=(libegl1 libopengl0 libegl-mesa0 libgl1-mesa-dri libosmesa6)
missing=()
for deb in "${debs[@]}"; do
  dpkg-query -W -f='${Status}' "$deb" 2>/dev/null | grep -q "install ok installed" || missing+=("$deb")
done
if [ "${#missing[@]}" -gt 0 ]; then
  sudo=""
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${missing[@]}"
fi

python=${PYTHON:-python3}
"$python" -c 'import sys; sys.exit(sys.version_info < (3, 11))' \
  || { echo "Python >= 3.11 is required (set PYTHON=...)" >&2; exit 1; }
[ -x .venv/bin/python ] || "$python" -m venv .venv
.venv/bin/python -m pip install -q --upgrade pip
# The CPU build of torch lies on this kind of machine's disk; elsewhere pip
# takes torch 2.13.0 from the package index.
find_links=()
[ -d /opt/wheels ] && find_links=(--find-links /opt/wheels)
.venv/bin/python -m pip install -q "${find_links[@]}" -r environment.lock
.venv/bin/python -m pip install -q --no-deps -e .
echo "installed: $(.venv/bin/python -c 'import coralplan, snakemake, torch, mujoco; print("coralplan", coralplan.__version__, "snakemake", snakemake.__version__, "torch", torch.__version__, "mujoco", mujoco.__version__)')"
