#!/usr/bin/env bash
# The type gate (mypy, config in pyproject.toml): src/ and scripts/ at the configured strictness,
# then tests/ with unannotated test bodies left unchecked (their helpers and fixtures are checked).
# Run by scripts/test.sh and the pre-commit hook; exits non-zero on any error.
set -euo pipefail
cd "$(dirname "$0")/.."
.venv/bin/mypy
.venv/bin/mypy --no-check-untyped-defs --allow-incomplete-defs --disable-error-code annotation-unchecked tests
