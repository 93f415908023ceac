#!/usr/bin/env bash
# SlipHold-v2's learners: PPO, and PPO observing the v1 failure predictor, 5 training seeds
# each at one budget (agents/hyperparams/ppo.yml: n_timesteps), each exported as a safe policy
# and entered on leaderboards/specs/SlipHold-v2.yml (200 episodes); then the learning curves.
#
#   scripts/sliphold_v2_learners.sh [ppo|predictor|curves]... [WORKERS=2 in the environment]
#
# Run it from a clean checkout (scripts/provenance.sh refuses a dirty tree); the runs go to
# out/v2-runs/ (not committed); copy leaderboards/results/SlipHold-v2/ (its COMMAND file logs
# every command) and docs/leaderboard/ into the repository.
set -euo pipefail
cd "$(dirname "$0")/.."
LOG=leaderboards/results/SlipHold-v2/COMMAND
source scripts/provenance.sh
export MUJOCO_GL=${MUJOCO_GL:-egl} OMP_NUM_THREADS=1
WORKERS=${WORKERS:-2}
RUNS=out/v2-runs
SEEDS=(0 1 2 3 4)
PREDICTOR=softhand-averta17-v1-gru1
sg() { timed python -m softgrasp_gym.cli "$@"; }

train_and_enter() {  # name, group, extra train args...
  local name=$1 group=$2; shift 2
  sg train --algo ppo --env softgrasp/SlipHold-v2 --seeds "${SEEDS[@]}" --out "$RUNS/$name" --workers "$WORKERS" \
    --eval-episodes 5 --no-progress --resume "$@"
  for seed in "${SEEDS[@]}"; do
    local safe="$RUNS/safe/$name-seed$seed"  # our own zip, trusted once; entered in the safe format
    [ -f "$safe/policy.json" ] || sg export-policy --model "$RUNS/$name/seed-$seed/model.zip" --out "$safe" --trust-pickle
    sg leaderboard run --task SlipHold-v2 --entry "$name-seed$seed" --group "$group" --policy "$safe" \
      --workers "$WORKERS" --no-progress
  done
}

stage() {
  case $1 in
    ppo) train_and_enter ppo ppo ;;
    predictor) train_and_enter ppo-predictor ppo+predictor --predictor-observation "$PREDICTOR" ;;
    curves) timed python scripts/learning_curves.py --runs "$RUNS/ppo" "$RUNS/ppo-predictor" \
              --labels PPO "PPO + predictor" --out docs/leaderboard/SlipHold-v2-learning.png ;;
    *) echo "unknown stage $1; expected ppo, predictor or curves" >&2; exit 2 ;;
  esac
}

if [ $# -eq 0 ]; then set -- ppo predictor curves; fi
for s in "$@"; do stage "$s"; done
