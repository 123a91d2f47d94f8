#!/usr/bin/env bash
# The main job, from a fresh clone, all in the simulated world on this CPU:
# collect the coarse and refine datasets in a varied world (world=varied: every
# trajectory its own die, light, table, camera, latency and clutter; the mount error
# is left out of the data, see NOMOUNT below) plus one coarse set in the nominal
# world, train both networks with augmentation side by side, export them, servo once with video,
# evaluate >= 50 unseen placements and every variation factor (the mount's too),
# print the summary.
# Sizes live in conf/demo/*.yaml (the +demo=... presets), not here.
#   scripts/demo.sh            # outputs under runs/demo (override: DEMO_OUT=DIR)
# Rerunning resumes the collections (same config) and retrains.
set -euo pipefail
cd "$(dirname "$0")/.."
T0=$(date +%s)
OUT="${DEMO_OUT:-runs/demo}"
source scripts/venv.sh  # creates .venv if missing (after a free-space check); install_servonet
install_servonet hardware,viewer
export MUJOCO_GL="${MUJOCO_GL:-egl}" PYOPENGL_PLATFORM="${PYOPENGL_PLATFORM:-egl}"
export PYTHONUNBUFFERED=1  # the side-by-side stages' lines appear as they are printed
B=.venv/bin
step() { echo; echo "== [$(( $(date +%s) - T0 )) s] $*"; }
best_ckpt() { ls -t "$1"/checkpoints/best-*.ckpt | head -n 1; }

# NOMOUNT: an unknown mount error shifts the image by up to ~2 mm against the TCP label
# (README, A varied world), so frames of one cell disagree at the refine net's scale:
# with it in the data the refine net reached 96 % / p95 0.70 mm nominal, without 100 % / 0.29.
VARIED=(world=varied world.randomize.mount.enabled=false)
step "1/7 collect the coarse datasets: varied world, and nominal from a lower base pose (conf/demo/collect_coarse*.yaml)"
$B/servonet-collect grid=coarse "${VARIED[@]}" +demo=collect_coarse out="$OUT/data/coarse"
$B/servonet-collect grid=coarse +demo=collect_coarse_low out="$OUT/data/coarse_low"
step "2/7 collect the refine datasets in the varied world, from z = 40 and from z = 25 (conf/demo/collect_refine*.yaml)"
$B/servonet-collect grid=refine "${VARIED[@]}" +demo=collect_refine out="$OUT/data/refine"
$B/servonet-collect grid=refine "${VARIED[@]}" +demo=collect_refine_low out="$OUT/data/refine_low"

declare -A DATA=([coarse]="$OUT/data/coarse,$OUT/data/coarse_low" [refine]="$OUT/data/refine,$OUT/data/refine_low")
# Each network is trained and then exported in its own process, the two side by side on the
# 2 cores (torch_threads: 1 in the train presets); their lines carry [coarse] / [refine].
train_and_export() {
  local role=$1
  step "3/7 train the $role network (conf/demo/train_$role.yaml)"
  rm -rf "$OUT/train/$role"
  $B/servonet-train +demo=train_$role "data.paths=[${DATA[$role]}]" out_dir="$OUT/train/$role" \
    callbacks.progress_bar.leave=false
  step "4/7 export the $role policy (an MLflow model of its training run, registered as servonet-$role@champion)"
  $B/servonet-export checkpoint="$(best_ckpt "$OUT/train/$role")" out="$OUT/policies/$role" role=$role register=true
}
step "3-4/7 train and export the coarse and the refine network side by side"
pids=()
for role in coarse refine; do
  ( train_and_export "$role" 2>&1 | while IFS= read -r line; do printf '[%s] %s\n' "$role" "$line"; done ) &
  pids+=($!)
done
rc=0
for pid in "${pids[@]}"; do wait "$pid" || rc=$?; done  # both end before the script does, even on a failure
if [ "$rc" -ne 0 ]; then
  echo "training or export failed (exit $rc): see the [coarse] / [refine] lines above" >&2
  exit "$rc"
fi
POLICIES=(policy.coarse="$OUT/policies/coarse" policy.refine="$OUT/policies/refine")

step "5/7 servo once with video (die at an unseen spot)"
rm -rf "$OUT/servo"  # servonet-servo never overwrites a record
rc=0
$B/servonet-servo "${POLICIES[@]}" +demo=servo out="$OUT/servo" || rc=$?
if [ "$rc" -eq 3 ]; then  # exit 3: the run ended without reaching the die; its record is complete
  echo "servo did not reach the die (exit 3): see $OUT/servo/summary.json; the evaluation goes on"
elif [ "$rc" -ne 0 ]; then
  exit "$rc"
fi

step "6/7 evaluate: coarse-only vs two-network (thesis law and fast law) vs IBVS on unseen placements (conf/demo/evaluate.yaml),"
echo "    then the two-network scheme vs IBVS under each variation factor (conf/demo/evaluate_robustness.yaml)"
rm -rf "$OUT/eval" "$OUT/eval_robustness"  # servonet-evaluate never overwrites a report either
$B/servonet-evaluate "${POLICIES[@]}" +demo=evaluate out="$OUT/eval"
$B/servonet-evaluate "${POLICIES[@]}" +demo=evaluate_robustness out="$OUT/eval_robustness"

step "7/7 done"
cat <<TXT

Summary table:   $OUT/eval/report.md  (above), numbers in $OUT/eval/report.json
Robustness:      $OUT/eval_robustness/report.md  (a row per variation factor, IBVS beside)
Plots:           $OUT/eval/error_hist.png  $OUT/eval/final_positions.png  $OUT/eval/scenario_bars.png
Servo video:     $OUT/servo/endoscope.mp4  $OUT/servo/scene.mp4  (record: $OUT/servo/)
Rerun recording: $OUT/servo/servo.rrd  (replay: .venv/bin/rerun $OUT/servo/servo.rrd)
Learning curves: $OUT/train/coarse/  $OUT/train/refine/  (and in MLflow)
MLflow UI:       scripts/mlflow_ui.sh   (runs/mlflow.db; experiments servonet-coarse, -refine, -servo, -evaluate;
                 models servonet-coarse@champion, servonet-refine@champion)
Elapsed:         $(( $(date +%s) - T0 )) s
TXT
