#!/usr/bin/env bash
# The SlipHold-v2 leaderboard's reference entries: the fixed grips, the fragile-flag rule, the
# online predictor trigger and the three privileged reactions (disturbance start, 0.5 s late,
# slip onset), each on leaderboards/specs/SlipHold-v2.yml (200 episodes).
#
#   scripts/sliphold_v2_leaderboard.sh [WORKERS]
#
# Run it from a clean checkout (scripts/provenance.sh refuses a dirty tree), then copy
# leaderboards/results/SlipHold-v2/ into the repository (its COMMAND file logs every run) and
# render the tables there: python -m softgrasp_gym.cli leaderboard render --html leaderboards/site
set -euo pipefail
cd "$(dirname "$0")/.."
LOG=leaderboards/results/SlipHold-v2/COMMAND
source scripts/provenance.sh
export MUJOCO_GL=${MUJOCO_GL:-egl} OMP_NUM_THREADS=1
WORKERS=${1:-2}
board() { timed python -m softgrasp_gym.cli leaderboard run --task SlipHold-v2 --workers "$WORKERS" --no-progress "$@"; }
for policy in no_reaction max_grip fragile_flag privileged_disturbance privileged_disturbance_late privileged_slip_onset; do
  board --entry "$policy" --policy "$policy"
done
board --entry predictor_trigger_v1 --policy predictor_trigger --predictor softhand-averta17-v1-gru1
timed python -m softgrasp_gym.cli leaderboard render --html leaderboards/site
