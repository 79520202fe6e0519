#!/usr/bin/env bash
# Set up a virtual environment inside the clone, install dvsc, and run the
# main job: reproduce every thesis example into ./results.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
.venv/bin/python -m pip install -q --upgrade pip
.venv/bin/python -m pip install -q -e .
export MPLBACKEND=Agg
.venv/bin/dvsc reproduce all --out "${1:-results}"
