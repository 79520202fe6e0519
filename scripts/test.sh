#!/usr/bin/env bash
# Set up a virtual environment inside the clone, install dvsc with its test
# dependencies, and run the whole test suite. Exit 5 ("no tests collected")
# counts as failure.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
.venv/bin/python -m pip install -q --upgrade pip
.venv/bin/python -m pip install -q -e ".[test]"
export MPLBACKEND=Agg
# 2 pytest workers on 2 cores: one BLAS thread each (oversubscription made
# small Riccati solves ~7x slower).
export OPENBLAS_NUM_THREADS=${OPENBLAS_NUM_THREADS:-1} OMP_NUM_THREADS=${OMP_NUM_THREADS:-1}
set +e
.venv/bin/python -m pytest -n 2 -q "$@"
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
  echo "no tests collected: failing" >&2
  exit 1
fi
exit "$rc"
