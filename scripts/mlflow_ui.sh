#!/usr/bin/env bash
# Serves the MLflow UI for servonet's runs on 127.0.0.1 (no remote access).
# Usage: scripts/mlflow_ui.sh [PORT] [TRACKING_URI]
#   defaults: port 5000, paths.mlflow_uri of conf/paths/default.yaml (where every app logs)
# One server process (MLFLOW_UI_WORKERS overrides): mlflow's default of 4 each import the whole
# server: on the 2-core machine (load 7-9) the UI answered after 36 s with 4, after 25 s with 1.
# Artifacts are read from where each experiment stored them (runs/mlartifacts by default).
set -euo pipefail
cd "$(dirname "$0")/.."
port="${1:-5000}"
uri="${2:-$(.venv/bin/python -c "from servonet.paths import default_paths; print(default_paths().mlflow_uri)")}"
.venv/bin/python -c "import sys; from servonet.tracking import default_artifact_location as d; d(sys.argv[1])" "$uri"  # the sqlite folder
exec .venv/bin/mlflow ui --host 127.0.0.1 --port "$port" --backend-store-uri "$uri" --workers "${MLFLOW_UI_WORKERS:-1}"
