#!/usr/bin/env bash
# DualArmRecovery-v1's entries (leaderboards/specs/DualArmRecovery-v1.yml, 100 episodes), each
# logged with its wall time and commit in leaderboards/results/DualArmRecovery-v1/COMMAND, then
# the tables beside the paper (docs/dual_arm/RESULTS.md):
#
#   scripts/dual_arm_v1_leaderboard.sh   (WORKERS=2 in the environment)
#
# no_recovery, scripted_always (the helper sent at once in every episode), scripted_oracle (the
# true onset and direction), the paper's controller on the v2 GRU (trained on physics v2, the
# task's) and on the default GRU (trained on physics v0).
set -euo pipefail
cd "$(dirname "$0")/.."
LOG=leaderboards/results/DualArmRecovery-v1/COMMAND
. scripts/provenance.sh
WORKERS=${WORKERS:-2}
entry() { timed python scripts/dual_arm_leaderboard.py run --task DualArmRecovery-v1 --workers "$WORKERS" "$@"; }
entry --entry no_recovery --policy no_recovery
entry --entry scripted_always --policy scripted_always
entry --entry scripted_oracle --policy scripted_oracle
entry --entry scripted_gru_v2 --policy scripted_gru --predictor softhand-averta17-v2-gru1
entry --entry scripted_gru --policy scripted_gru
timed python scripts/dual_arm_leaderboard.py paper --out docs/dual_arm/RESULTS.md
