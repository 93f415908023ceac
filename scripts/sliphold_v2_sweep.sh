#!/usr/bin/env bash
# The SlipHold-v2 PPO sweep (issue 18): which training reward and exploration make PPO learn
# a grip that holds more often. Each config of agents/hyperparams/sweeps/sliphold_v2_*.yml is
# trained on 2 seeds at 50 000 steps and evaluated on 60 development episodes (root seed
# 31337, never the leaderboard's 20261216), beside the reference policies on the same
# episodes, then tabulated by scripts/sweep_results.py.
#
#   scripts/sliphold_v2_sweep.sh [config ...]        (default: every config)
#
# Run it from a clean checkout (scripts/provenance.sh); runs go to out/v2-sweep/ (not committed),
# the table and COMMAND to docs/leaderboard/sweep/.
set -euo pipefail
cd "$(dirname "$0")/.."
LOG=docs/leaderboard/sweep/COMMAND
source scripts/provenance.sh
export MUJOCO_GL=${MUJOCO_GL:-egl} OMP_NUM_THREADS=1
RUNS=out/v2-sweep
DEV_SEED=31337
EPISODES=60
SEEDS=(0 1)
# the fixed grips between nominal and full too: the simplest policies that could explain a learner
REFERENCES=(no_reaction fragile_flag privileged_disturbance constant_grip:0.25 constant_grip:0.5 constant_grip:0.75)
sg() { timed python -m softgrasp_gym.cli "$@"; }
if [ $# -eq 0 ]; then
  set -- $(ls agents/hyperparams/sweeps/sliphold_v2_*.yml | sed 's|.*/sliphold_v2_||; s|\.yml$||')
fi
for config in "$@"; do
  sg train --algo ppo --env softgrasp/SlipHold-v2 --hyperparams "agents/hyperparams/sweeps/sliphold_v2_$config.yml" \
    --seeds "${SEEDS[@]}" --out "$RUNS/$config" --workers 2 --eval-episodes 5 --no-progress --resume
  pids=()
  for seed in "${SEEDS[@]}"; do  # both seeds' evaluations at once, one per core
    out="docs/leaderboard/sweep/$config-seed$seed.json"
    [ -f "$out" ] && continue
    sg evaluate --policy "$RUNS/$config/seed-$seed/model.zip" --trust-pickle \
      --env softgrasp/SlipHold-v2 --episodes "$EPISODES" --seed "$DEV_SEED" --out "$out" &
    pids+=($!)
  done
  for pid in "${pids[@]}"; do wait "$pid"; done
done
for policy in "${REFERENCES[@]}"; do
  out="docs/leaderboard/sweep/ref-${policy//:/_}.json"
  [ -f "$out" ] || sg evaluate --policy "$policy" --env softgrasp/SlipHold-v2 --episodes "$EPISODES" --seed "$DEV_SEED" --out "$out"
done
timed python scripts/sweep_results.py --results docs/leaderboard/sweep --out docs/leaderboard/sweep/RESULTS.md
