#!/usr/bin/env bash
# The SlipHold-v2 leaderboard's reference entries: the fixed grips, the fragile-flag rule, the
# online predictor trigger and the three privileged reactions (disturbance start, 0.5 s late,
# slip onset), each on leaderboards/specs/SlipHold-v2.yml (200 episodes).
#
#   scripts/sliphold_v2_leaderboard.sh [baselines|trigger|lead]...   (WORKERS=2 in the environment)
#
# trigger: the v1 GRU's PredictorTrigger entry; lead: that GRU's warning on the nominal grip's
# episodes (scripts/trigger_lead.py -> docs/leaderboard/SlipHold-v2-trigger-lead.json).
#
# Run it from a clean checkout (scripts/provenance.sh refuses a dirty tree), then copy
# leaderboards/results/SlipHold-v2/ into the repository (its COMMAND file logs every run) and
# render the tables there: python -m softgrasp_gym.cli leaderboard render --html leaderboards/site
set -euo pipefail
cd "$(dirname "$0")/.."
LOG=leaderboards/results/SlipHold-v2/COMMAND
source scripts/provenance.sh
export MUJOCO_GL=${MUJOCO_GL:-egl} OMP_NUM_THREADS=1
WORKERS=${WORKERS:-2}
PREDICTOR=softhand-averta17-v1-gru1
board() { timed python -m softgrasp_gym.cli leaderboard run --task SlipHold-v2 --workers "$WORKERS" --no-progress "$@"; }
stage() {
  case $1 in
    baselines)
      for policy in no_reaction max_grip fragile_flag privileged_disturbance privileged_disturbance_late privileged_slip_onset; do
        board --entry "$policy" --policy "$policy"
      done ;;
    trigger) board --entry predictor_trigger_v1 --policy predictor_trigger --predictor "$PREDICTOR" ;;
    lead) timed python scripts/trigger_lead.py --task SlipHold-v2 --predictor "$PREDICTOR" \
            --out docs/leaderboard/SlipHold-v2-trigger-lead.json ;;
    *) echo "unknown stage $1; expected baselines, trigger or lead" >&2; exit 2 ;;
  esac
}
if [ $# -eq 0 ]; then set -- baselines trigger lead; fi
for s in "$@"; do stage "$s"; done
timed python -m softgrasp_gym.cli leaderboard render --html leaderboards/site
