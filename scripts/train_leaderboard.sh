#!/usr/bin/env bash
# The SlipHold-v0 leaderboard's full runs (leaderboards/specs/SlipHold-v0.yml, 100 episodes), in stages:
#
#   scripts/train_leaderboard.sh [baselines|ppo|predictor|tuned|tuned-predictor|tuned-shaped|tuned-curves|render|all]...
#                                                                            (WORKERS=2 in the environment)
#
#   baselines        the random, nominal and maximal grips
#   ppo              PPO at agents/hyperparams/ppo.yml's budget, 3 training seeds (group ppo)
#   predictor        PredictorTrigger on the shipped v0 GRU, and PPO observing it
#                    (FailurePredictorObservation; group ppo+predictor), 3 seeds
#   tuned            the predictor's worth at equal budgets, 5 seeds each: PPO on the SlipHold-v2 sweep's
#                    winning config (agents/hyperparams/sweeps/sliphold_v0_effort0-gsde.yml, 50 000 steps;
#                    group ppo-tuned); tuned-predictor the same observing the v0 GRU (ppo-tuned+predictor);
#                    tuned-shaped the same trained on its FailurePredictorReward shaping
#                    (ppo-tuned+predictor-reward); tuned-curves their learning curves
#   render           the tables and the web site
#
# Run it from a clean checkout (scripts/provenance.sh refuses a dirty tree; leaderboards/results/SlipHold-v0/COMMAND
# logs every command with its commit); runs go to out/leaderboard-runs/ (not committed), the results
# JSONs to leaderboards/results/. The predictor stages need the shipped predictor weights
# (softgrasp_gym.wrappers.predictor.DEFAULT_PREDICTOR).
set -euo pipefail
cd "$(dirname "$0")/.."
LOG=leaderboards/results/SlipHold-v0/COMMAND
source scripts/provenance.sh
export MUJOCO_GL=${MUJOCO_GL:-egl} OMP_NUM_THREADS=1
TASK=SlipHold-v0
WORKERS=${WORKERS:-2}
RUNS=out/leaderboard-runs
SEEDS=(0 1 2)
EVAL_EPISODES=5
TUNED_SEEDS=(0 1 2 3 4)
TUNED=(--hyperparams agents/hyperparams/sweeps/sliphold_v0_effort0-gsde.yml)
TUNED_NAMES=(ppo-tuned ppo-tuned-predictor ppo-tuned-shaped)
declare -A LABELS=([ppo-tuned]="PPO tuned" [ppo-tuned-predictor]="PPO tuned + predictor observation"
                   [ppo-tuned-shaped]="PPO tuned + predictor reward")
source scripts/train_and_enter.sh

tuned() {  # name, group, extra train args...: 5 seeds, 20 episodes an evaluation (the learning curves)
  local SEEDS=("${TUNED_SEEDS[@]}") EVAL_EPISODES=20
  train_and_enter "$@" "${TUNED[@]}"
}

stage() {
  case $1 in
    baselines) for p in random no_reaction max_grip; do board --entry "$p" --policy "$p"; done ;;
    ppo) train_and_enter ppo ppo ;;
    predictor)
      board --entry predictor_trigger --policy predictor_trigger
      train_and_enter ppo-predictor ppo+predictor --predictor-observation ;;
    tuned) tuned ppo-tuned ppo-tuned ;;
    tuned-predictor) tuned ppo-tuned-predictor ppo-tuned+predictor --predictor-observation ;;
    tuned-shaped) tuned ppo-tuned-shaped ppo-tuned+predictor-reward --predictor-reward ;;
    tuned-curves) plot_curves docs/leaderboard/SlipHold-v0-learning-tuned.png "${TUNED_NAMES[@]}" ;;
    render) sg leaderboard render --html leaderboards/site ;;
    all) for s in baselines ppo predictor tuned tuned-predictor tuned-shaped tuned-curves render; do stage "$s"; done ;;
    *) echo "unknown stage $1; expected baselines, ppo, predictor, tuned, tuned-predictor, tuned-shaped," \
            "tuned-curves, render or all" >&2; exit 2 ;;
  esac
}

for s in "${@:-all}"; do stage "$s"; done
