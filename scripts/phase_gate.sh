#!/usr/bin/env bash
# Does gating the failure predictor's trigger by the recognised phase lower its false triggers
# (issue 15 item 4)? Every figure of docs/phase_gate/RESULTS.md, in stages:
#
#   scripts/phase_gate.sh [recogniser|offline|sliphold|recovery|results]...   (WORKERS=2 in the environment)
#
#   recogniser  the gate's recogniser: the glove-only LSTM of the averta17 glove
#               (scripts/train_primitive_recogniser.py, its own root seeds, unseen test objects)
#   offline     the averta2021 v1 test file (root seed 12, 360 trials, approach to hold) replayed
#               through the online loop of the v0 and v1 GRUs, with and without the gate
#               (softgrasp predictor evaluate --phase-gate); needs $DATA/averta2021_test.h5
#               (PHYSICS=v1 scripts/averta_predictors.sh makes it)
#   sliphold    the GRU's warning on the nominal grip's episodes of SlipHold-v0 (v0 GRU) and
#               SlipHold-v2 (v1 GRU), with and without the gate (scripts/trigger_lead.py)
#   recovery    DualArmRecovery-v0's scripted controller on the v1 GRU, with and without the gate
#   results     the table (scripts/phase_gate_results.py)
#
# Run it from a clean checkout (scripts/provenance.sh refuses a dirty tree) and copy
# docs/phase_gate/, the recogniser's weights folder and leaderboards/results/DualArmRecovery-v0/
# into the repository.
set -euo pipefail
cd "$(dirname "$0")/.."
LOG=docs/phase_gate/COMMAND
source scripts/provenance.sh
export MUJOCO_GL=${MUJOCO_GL:-egl} OMP_NUM_THREADS=1
WORKERS=${WORKERS:-2}
DATA=${DATA:-data/v1}
GATE=softhand-averta17-primitive-glove
OUT=docs/phase_gate

stage() {
  case $1 in
    recogniser)
      timed python scripts/train_primitive_recogniser.py --imu-layout averta17 --inputs glove --no-frames \
        --train-seed 1611 --test-seed 1613 --out "softgrasp_gym/predictor/weights/$GATE" --data out/phase-gate-episodes ;;
    offline)
      for gru in softhand-averta17-gru1 softhand-averta17-v1-gru1 softhand-averta17-v1-gru2 softhand-averta17-v1-gru3; do
        rm -rf "$OUT/offline/$gru"
        timed python -m softgrasp_gym.cli predictor evaluate --model "softgrasp_gym/predictor/weights/$gru" \
          --data "$DATA/averta2021_test.h5" --out "$OUT/offline/$gru" --phase-gate "$GATE" > /dev/null
      done ;;
    sliphold)
      for task in "SlipHold-v0 softhand-averta17-gru1" "SlipHold-v2 softhand-averta17-v1-gru1"; do
        set -- $task
        timed python scripts/trigger_lead.py --task "$1" --predictor "$2" --out "$OUT/$1-trigger-lead.json"
        timed python scripts/trigger_lead.py --task "$1" --predictor "$2" --phase-gate "$GATE" \
          --out "$OUT/$1-trigger-lead-gated.json"
      done ;;
    recovery)
      for policy in scripted_gru scripted_gru_gated; do
        timed python scripts/dual_arm_leaderboard.py run --task DualArmRecovery-v0 --entry "${policy/scripted_gru/scripted_gru_v1}" \
          --policy "$policy" --predictor softhand-averta17-v1-gru1 --workers "$WORKERS"
      done ;;
    results) timed python scripts/phase_gate_results.py --out "$OUT/RESULTS.md" ;;
    *) echo "unknown stage $1; expected recogniser, offline, sliphold, recovery or results" >&2; exit 2 ;;
  esac
}
if [ $# -eq 0 ]; then set -- recogniser offline sliphold recovery results; fi
for s in "$@"; do stage "$s"; done
