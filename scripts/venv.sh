# Sourced by scripts/test.sh and scripts/demo.sh: creates .venv if missing, first checking that
# the disk can hold it (the CUDA torch wheel makes it ~8 GB; pip's own message for a full disk is
# "OSError: [Errno 28]" halfway through the install).
# Override the check with SERVONET_VENV_MIN_GB=0.
if [ ! -x .venv/bin/python ]; then
  need_gb="${SERVONET_VENV_MIN_GB:-9}"
  free_gb=$(( $(df -Pk . | awk 'NR == 2 {print $4}') / 1024 / 1024 ))
  if [ "$free_gb" -lt "$need_gb" ]; then
    echo "$(basename "$0"): ${free_gb} GB free on $(df -P . | awk 'NR == 2 {print $6}'), a new .venv needs ~${need_gb} GB (torch); free some space" >&2
    exit 1
  fi
  python3.11 -m venv .venv 2>/dev/null || python3 -m venv .venv
fi

# install_servonet EXTRAS: pip install -c constraints.txt -e ".[EXTRAS]" (the exact set of
# constraints.txt; torch/torchvision come from this machine's disk), skipped when this .venv has had
# that install since pyproject.toml and constraints.txt last changed (pip's resolve alone takes ~20 s);
# always run with CI=true.
install_servonet() {
  local stamp=".venv/.servonet-install-$1.sha256" want
  want="$(cat pyproject.toml constraints.txt | sha256sum | cut -d' ' -f1)"
  if [ "${CI:-}" = "true" ] || [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
    .venv/bin/python -m pip install -q --upgrade pip >/dev/null
    .venv/bin/python -m pip install -q -c constraints.txt -e ".[$1]"
    echo "$want" >"$stamp"
  fi
}
