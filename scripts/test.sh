#!/usr/bin/env bash
# Creates .venv if missing, installs servonet with its extras at the exact versions of
# constraints.txt (and Debian's chromium for the MLflow UI browser test when CI=true), runs the gates
# (ruff check, ruff format --check, mypy via scripts/typecheck.sh), then the test suite; any
# failure fails the script (and CI).
# Usage: scripts/test.sh [--fast] [pytest args...]
#   (no flag)  the gates and the full suite, as CI runs it (.ci/run)
#   --fast     the edit-test lane: ruff gates, then -m "not slow" (no sim collections, training,
#              MLflow store or twin); skips mypy (~20 s warm, over a minute cold, on 2 cores)
# Both lanes run pytest on SERVONET_TEST_WORKERS processes (pytest-xdist; default 2, this machine's
# cores; 0 = one process, as when a test needs a debugger), each first given a contiguous half of the
# tests (--dist worksteal: neighbours share session fixtures) and then the other's when idle; each worker
# builds the session fixtures its tests use.
set -euo pipefail
cd "$(dirname "$0")/.."
fast=0
if [ "${1:-}" = "--fast" ]; then
  fast=1
  shift
fi
source scripts/venv.sh  # creates .venv if missing (after a free-space check); install_servonet
# viewer (rerun-sdk) and cluster (Hydra launchers, ray) are tested here too.
install_servonet dev,hardware,viewer,cluster
# tests/test_mlflow_ui.py opens the MLflow UI in Debian's headless Chromium; CI installs it when
# missing (apt, ~130 MB download, ~1-2 min) instead of letting the test skip.
if [ "${CI:-}" = "true" ] && [ ! -x /usr/bin/chromium ] && [ "$fast" -eq 0 ]; then
  echo "== apt-get install chromium (browser test)" >&2
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
fi
echo "== ruff check" >&2
.venv/bin/ruff check .
echo "== ruff format --check" >&2
.venv/bin/ruff format --check .
if [ "$fast" -eq 0 ]; then
  echo "== mypy" >&2
  scripts/typecheck.sh
fi
echo "== pytest" >&2
export MUJOCO_GL="${MUJOCO_GL:-egl}"
export PYOPENGL_PLATFORM="${PYOPENGL_PLATFORM:-egl}"
lane=(-n "${SERVONET_TEST_WORKERS:-2}" --dist worksteal)
if [ "$fast" -eq 1 ]; then
  lane+=(-m "not slow")
fi
set +e
.venv/bin/python -m pytest "${lane[@]}" "$@"
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
  echo "pytest collected no tests: that is a failure" >&2
  exit 1
fi
exit "$rc"
