#!/usr/bin/env bash
# Serves the MLflow UI for servonet's runs on 127.0.0.1 (no remote access).
# Usage: scripts/mlflow_ui.sh [PORT] [TRACKING_URI]
#   defaults: port 5000, paths.mlflow_uri of conf/paths/default.yaml (where every app logs)
# One server process (MLFLOW_UI_WORKERS overrides): mlflow's default of 4 each import the whole
# server, which on a 2-core machine took the UI 36 s to answer instead of ~10 s, for one person browsing.
# Artifacts are read from where each experiment stored them (runs/mlartifacts by default).
set -euo pipefail
cd "$(dirname "$0")/.."
port="${1:-5000}"
uri="${2:-$(.venv/bin/python -c "from servonet.paths import default_paths; print(default_paths().mlflow_uri)")}"
.venv/bin/python -c "import sys; from servonet.tracking import default_artifact_location as d; d(sys.argv[1])" "$uri"  # the sqlite folder
exec .venv/bin/mlflow ui --host 127.0.0.1 --port "$port" --backend-store-uri "$uri" --workers "${MLFLOW_UI_WORKERS:-1}"
