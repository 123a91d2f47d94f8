#!/usr/bin/env bash
# Serves the MLflow UI for servonet's runs on 127.0.0.1 (no remote access).
# Usage: scripts/mlflow_ui.sh [PORT] [TRACKING_URI]
#   defaults: port 5000, sqlite:///runs/mlflow.db (servonet-train's default logger.tracking_uri)
# Artifacts are read from where each experiment stored them (runs/mlartifacts by default).
set -euo pipefail
cd "$(dirname "$0")/.."
port="${1:-5000}"
uri="${2:-sqlite:///runs/mlflow.db}"
mkdir -p runs
exec .venv/bin/mlflow ui --host 127.0.0.1 --port "$port" --backend-store-uri "$uri"
