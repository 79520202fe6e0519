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
# the test suite, then every docstring example of the library (run apart:
# doctest collection over tests/ would import each conftest.py as a module)
# (arguments, if any, replace the default selection: e.g. tests/lti -x)
if [ "$#" -gt 0 ]; then
  .venv/bin/python -m pytest -n 2 -q "$@"
  rc=$?
  rc2=0
else
  .venv/bin/python -m pytest -n 2 -q tests
  rc=$?
  .venv/bin/python -m pytest -n 2 -q --doctest-modules src/dvsc
  rc2=$?
fi
set -e
for r in "$rc" "$rc2"; do
  if [ "$r" -eq 5 ]; then
    echo "no tests collected: failing" >&2
    exit 1
  fi
done
if [ "$rc" -ne 0 ]; then exit "$rc"; fi
exit "$rc2"
