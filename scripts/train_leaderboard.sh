#!/usr/bin/env bash
# The SlipHold-v0 leaderboard's full runs: scripted baselines, PPO and PPO + predictor
# observation over 3 training seeds at one budget (agents/hyperparams/ppo.yml: n_timesteps),
# each exported as a safe policy and evaluated on leaderboards/specs/SlipHold-v0.yml, then the
# table and the web site rendered.
#
#   scripts/train_leaderboard.sh [baselines|ppo|predictor|render|all]...
#
# One process at a time, one torch thread (runs under out/leaderboard-runs/, not committed;
# the results JSONs under leaderboards/results/ are). The predictor stages need the shipped
# predictor weights (softgrasp_gym.wrappers.predictor.DEFAULT_PREDICTOR).
set -euo pipefail
cd "$(dirname "$0")/.."
export MUJOCO_GL=${MUJOCO_GL:-egl} OMP_NUM_THREADS=1
RUNS=out/leaderboard-runs
SEEDS=(0 1 2)
sg() { python -m softgrasp_gym.cli "$@"; }
board() { sg leaderboard run --task SlipHold-v0 "$@"; }

train_and_enter() {  # name, group, extra train args...
  local name=$1 group=$2; shift 2
  for seed in "${SEEDS[@]}"; do
    local run="$RUNS/$name-seed$seed"
    [ -f "$run/model.zip" ] || { rm -rf "$run"; sg train --algo ppo --env softgrasp/SlipHold-v0 --seed "$seed" --out "$run" --no-progress "$@"; }
    local safe="$RUNS/safe/$name-seed$seed"  # our own zip, trusted once; entered in the safe format
    [ -f "$safe/policy.json" ] || sg export-policy --model "$run/model.zip" --out "$safe" --trust-pickle
    board --entry "$name-seed$seed" --group "$group" --policy "$safe"
  done
}

stage() {
  case $1 in
    baselines) for p in random no_reaction max_grip; do board --entry "$p" --policy "$p"; done ;;
    ppo) train_and_enter ppo ppo ;;
    predictor)
      board --entry predictor_trigger --policy predictor_trigger
      train_and_enter ppo-predictor ppo+predictor --predictor-observation ;;
    render) sg leaderboard render --html leaderboards/site ;;
    all) for s in baselines ppo predictor render; do stage "$s"; done ;;
    *) echo "unknown stage $1; expected baselines, ppo, predictor, render or all" >&2; exit 2 ;;
  esac
}

for s in "${@:-all}"; do time stage "$s"; done
