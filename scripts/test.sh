#!/usr/bin/env bash
# Creates .venv if missing, installs servonet with its extras at the exact versions of
# constraints.txt (and Debian's chromium for the MLflow UI browser test when CI=true), runs the gates
# (ruff check, ruff format --check, mypy via scripts/typecheck.sh), then the test suite; any
# failure fails the script (and CI).
# Usage: scripts/test.sh [--fast] [pytest args...]
#   (no flag)  the gates and the full suite, as CI runs it (.ci/run)
#   --fast     the edit-test lane: ruff gates, then -m "not slow" (no sim collections, training,
#              MLflow store or twin); skips mypy (~20 s warm, over a minute cold, on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/.."
fast=0
if [ "${1:-}" = "--fast" ]; then
  fast=1
  shift
fi
source scripts/venv.sh  # creates .venv if missing (after a free-space check)
# (Re)installs in CI and whenever pyproject.toml changed since the last install here
# (pip's resolve alone takes ~20 s, a third of the fast lane's budget).
stamp=.venv/.servonet-pyproject.sha256
want="$(cat pyproject.toml constraints.txt | sha256sum | cut -d' ' -f1)"
if [ "${CI:-}" = "true" ] || [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  .venv/bin/python -m pip install -q --upgrade pip >/dev/null
  # torch/torchvision are capped in pyproject.toml and pinned in constraints.txt; pip takes them from
  # this machine's disk. viewer (rerun-sdk) and cluster (Hydra launchers, ray) are tested here too.
  .venv/bin/python -m pip install -q -c constraints.txt -e '.[dev,hardware,viewer,cluster]'
  echo "$want" >"$stamp"
fi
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
lane=()
if [ "$fast" -eq 1 ]; then
  lane=(-m "not slow")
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
