#!/usr/bin/env bash
# Every SlipHold-v2 leaderboard entry (leaderboards/specs/SlipHold-v2.yml, 200 episodes), in stages:
#
#   scripts/sliphold_v2_leaderboard.sh [baselines|winnable|trigger|lead|ppo|predictor|curves|tuned|sac|recurrent|...]...   (WORKERS=2 in the environment)
#
# The learners' training seeds are 0-4; SEEDS="5 6 7 8 9" in the environment trains and enters
# further seeds of the same groups (and selects among them in the select stage).
#
# TASK=SlipHold-v3 runs the same stages on SlipHold-v3 (the same task on physics v2: spec
# leaderboards/specs/SlipHold-v3.yml), with the v2 GRU (softhand-averta17-v2-gru1) wherever
# SlipHold-v2's stages use the v1 one; its runs go to out/v3-runs/. TASK=SlipHold-v4 (SlipHold-v3 with
# disturbances some grip holds through, spec leaderboards/specs/SlipHold-v4.yml) uses the same GRU; its
# runs go to out/v4-runs/.
#
#   baselines  the fixed grips, the fragile-flag rule and the three privileged reactions, with
#              their episode records
#   winnable   the episodes none of them wins (scripts/winnable_episodes.py), and whether a fixed grip
#              between the nominal and the full squeeze (0.1-0.9) wins any of them
#   trigger    PredictorTrigger with the v1 GRU
#   lead       that GRU's warning on the nominal grip's episodes (scripts/trigger_lead.py)
#   ppo        PPO, 5 training seeds at agents/hyperparams/ppo.yml's budget, each exported as a
#              safe policy and entered (group ppo)
#   predictor  the same, observing the v1 GRU (FailurePredictorObservation; group ppo+predictor)
#   curves     the learning curves of both over their seeds (scripts/learning_curves.py)
#   tuned      PPO on the sweep's winning config (reward without the effort term, gSDE) at
#              100 000 steps, 5 seeds (group ppo-tuned); tuned-predictor the same observing the
#              v1 GRU, tuned-shaped the same trained on its FailurePredictorReward shaping;
#              tuned-curves the learning curves of those trained (20 episodes per evaluation);
#              tuned-shaped-curves and tuned-shaped-reaction the curves and grip reaction (as reaction) of
#              the predictor-reward group alone;
#              on SlipHold-v3 and -v4 tuned-predictor-v3 the tuned learner observing the v3 GRU
#              (softhand-averta17-v3-gru1; group ppo-tuned+predictor-v3), tuned-predictor-v3-curves its curves,
#              tuned-predictor-v3-reaction its seeds' grip reaction (as reaction)
#   sac        SAC (agents/hyperparams/sac.yml: the tuned PPO's reward and budget, 100 000 steps), 5 seeds
#              (group sac); sac-curves its learning curves; sac-reaction its seeds' grip reaction (as reaction)
#   recurrent  RecurrentPPO (agents/hyperparams/recurrent_ppo.yml: the tuned PPO with an LSTM, observing
#              the latest IMU sample instead of the last 5), 5 seeds (group recurrent-ppo);
#              recurrent-curves its learning curves; recurrent-reaction its seeds' grip before and
#              after the disturbance starts (as reaction)
#   constant   the fixed grips constant_grip:0.75 (the best of 0.25 / 0.5 / 0.75 on the sweep's
#              development episodes) and constant_grip:0.25 (about the tuned learners' effort)
#   reaction   each tuned seed's grip before and after the disturbance starts (scripts/grip_reaction.py)
#   select     every tuned and RecurrentPPO seed on the sweep's 60 development episodes (root seed
#              31337), so that a seed can be chosen without looking at the spec's episodes
#
# Run it from a clean checkout (scripts/provenance.sh refuses a dirty tree); runs go to
# out/v2-runs/ (SlipHold-v3: out/v3-runs/; not committed). Copy leaderboards/results/$TASK/ (its COMMAND file logs
# every command) and docs/leaderboard/ into the repository and render the tables there:
# python -m softgrasp_gym.cli leaderboard render --html leaderboards/site
set -euo pipefail
cd "$(dirname "$0")/.."
TASK=${TASK:-SlipHold-v2}
case $TASK in  # each task's GRU: trained on the physics its env runs
  SlipHold-v2) PREDICTOR=softhand-averta17-v1-gru1 TRIGGER_ENTRY=predictor_trigger_v1 SELECTION=docs/leaderboard/selection
               V3_PREDICTOR= ;;
  SlipHold-v3|SlipHold-v4) PREDICTOR=softhand-averta17-v2-gru1 TRIGGER_ENTRY=predictor_trigger_v2
               SELECTION=docs/leaderboard/$TASK-selection
               V3_PREDICTOR=softhand-averta17-v3-gru1 ;;  # trained on physics v3's files (v2's model, solved faster)
  *) echo "unknown TASK $TASK; expected SlipHold-v2, SlipHold-v3 or SlipHold-v4" >&2; exit 2 ;;
esac
LOG=leaderboards/results/$TASK/COMMAND
source scripts/provenance.sh
export MUJOCO_GL=${MUJOCO_GL:-egl} OMP_NUM_THREADS=1
WORKERS=${WORKERS:-2}
RUNS=out/${TASK#SlipHold-}-runs
read -r -a SEEDS <<< "${SEEDS:-0 1 2 3 4}"
for seed in "${SEEDS[@]}"; do
  [[ $seed =~ ^[0-9]+$ ]] || { echo "SEEDS must be non-negative integers separated by spaces, got '$seed'" >&2; exit 2; }
done
EVAL_EPISODES=5
DEV_SEED=31337  # the development episodes of scripts/sliphold_v2_sweep.sh
DEV_EPISODES=60
# the sweep's winner (scripts/sliphold_v2_sweep.sh, docs/leaderboard/sweep/RESULTS.md) at twice its budget
TUNED=(--hyperparams agents/hyperparams/sweeps/sliphold_v2_effort0-gsde.yml --timesteps 100000)
TUNED_NAMES=(ppo-tuned ppo-tuned-predictor ppo-tuned-shaped)
declare -A LABELS=([ppo-tuned]="PPO tuned" [ppo-tuned-predictor]="PPO tuned + predictor observation"
                   [ppo-tuned-shaped]="PPO tuned + predictor reward" [sac]=SAC [recurrent-ppo]=RecurrentPPO
                   [ppo-tuned-predictor-v3]="PPO tuned + v3 GRU observation")
source scripts/train_and_enter.sh

grip_reaction() {  # out.json, then policies: their grip before and after the disturbance starts, beside the
  local out=$1; shift  # privileged reaction (30 development episodes)
  timed python scripts/grip_reaction.py --policies privileged_disturbance "$@" --episodes 30 --seed 4242 \
    --env "softgrasp/$TASK" --out "$out"
}
group_reaction() { grip_reaction "docs/leaderboard/$TASK-reaction-$2.json" "${SEEDS[@]/#/$RUNS/safe/$1-seed}"; }  # run name, suffix

stage() {
  case $1 in
    baselines)
      for policy in no_reaction max_grip fragile_flag privileged_disturbance privileged_disturbance_late privileged_slip_onset; do
        board --entry "$policy" --policy "$policy" --episode-records
      done ;;
    winnable) timed python scripts/winnable_episodes.py --task "$TASK" --entries no_reaction max_grip fragile_flag \
                privileged_disturbance privileged_disturbance_late privileged_slip_onset \
                --try-grips 0.1 0.2 0.3 0.4 0.5 0.6 0.7 0.8 0.9 --out docs/leaderboard/$TASK-winnable.json ;;
    trigger) board --entry "$TRIGGER_ENTRY" --policy predictor_trigger --predictor "$PREDICTOR" ;;
    lead) timed python scripts/trigger_lead.py --task "$TASK" --predictor "$PREDICTOR" \
            --out docs/leaderboard/$TASK-trigger-lead.json ;;
    ppo) train_and_enter ppo ppo ;;
    predictor) train_and_enter ppo-predictor ppo+predictor --predictor-observation "$PREDICTOR" ;;
    curves) timed python scripts/learning_curves.py --runs "$RUNS/ppo" "$RUNS/ppo-predictor" \
              --labels PPO "PPO + predictor" --out docs/leaderboard/$TASK-learning.png ;;
    tuned) EVAL_EPISODES=20 train_and_enter ppo-tuned ppo-tuned "${TUNED[@]}" ;;
    tuned-predictor) EVAL_EPISODES=20 train_and_enter ppo-tuned-predictor ppo-tuned+predictor "${TUNED[@]}" \
                       --predictor-observation "$PREDICTOR" ;;
    tuned-shaped) EVAL_EPISODES=20 train_and_enter ppo-tuned-shaped ppo-tuned+predictor-reward "${TUNED[@]}" \
                    --predictor-reward "$PREDICTOR" ;;
    tuned-curves) plot_curves docs/leaderboard/$TASK-learning-tuned.png "${TUNED_NAMES[@]}" ;;
    tuned-shaped-curves) plot_curves docs/leaderboard/$TASK-learning-tuned-shaped.png ppo-tuned-shaped ;;
    tuned-shaped-reaction) group_reaction ppo-tuned-shaped shaped ;;  # as reaction, for that group alone
    tuned-predictor-v3)  # the tuned learner observing the v3 GRU, the best trigger of SlipHold-v3 (README)
      [ -n "$V3_PREDICTOR" ] || { echo "tuned-predictor-v3 is a SlipHold-v3 and SlipHold-v4 stage" >&2; exit 2; }
      EVAL_EPISODES=20 train_and_enter ppo-tuned-predictor-v3 ppo-tuned+predictor-v3 "${TUNED[@]}" \
        --predictor-observation "$V3_PREDICTOR" ;;
    tuned-predictor-v3-curves) plot_curves docs/leaderboard/$TASK-learning-tuned-predictor-v3.png ppo-tuned-predictor-v3 ;;
    tuned-predictor-v3-reaction) group_reaction ppo-tuned-predictor-v3 predictor-v3 ;;  # as reaction, for that group alone
    sac) EVAL_EPISODES=20 ALGO=sac train_and_enter sac sac ;;
    sac-curves) plot_curves docs/leaderboard/$TASK-learning-sac.png sac ;;
    sac-reaction) group_reaction sac sac ;;
    recurrent) EVAL_EPISODES=20 ALGO=recurrent_ppo train_and_enter recurrent-ppo recurrent-ppo ;;
    recurrent-curves) plot_curves docs/leaderboard/$TASK-learning-recurrent.png recurrent-ppo ;;
    recurrent-reaction) group_reaction recurrent-ppo recurrent ;;
    constant)  # the best fixed grip of the sweep's development episodes, and the one of the tuned learners' effort
      for grip in 0.75 0.25; do board --entry "constant_grip_$grip" --policy "constant_grip:$grip"; done ;;
    select)  # every tuned seed on the sweep's development episodes: the seed a user would pick, without the spec's
      mkdir -p "$SELECTION"
      for name in "${TUNED_NAMES[@]}" ppo-tuned-predictor-v3 recurrent-ppo; do
        [ -d "$RUNS/$name" ] || continue
        for seed in "${SEEDS[@]}"; do
          out="$SELECTION/$name-seed$seed.json"
          [ -f "$out" ] || sg evaluate --policy "$RUNS/safe/$name-seed$seed" --env "softgrasp/$TASK" \
            --episodes "$DEV_EPISODES" --seed "$DEV_SEED" --out "$out" &
        done
        wait
      done
      timed python scripts/sweep_results.py --results "$SELECTION" \
        --title "$TASK tuned PPO and RecurrentPPO seeds" --out "$SELECTION/RESULTS.md" ;;
    reaction)  # does a tuned seed react to the disturbance? (30 development episodes; the privileged reaction as control)
      local policies=()
      for name in "${TUNED_NAMES[@]}"; do
        for seed in "${SEEDS[@]}"; do [ -d "$RUNS/safe/$name-seed$seed" ] && policies+=("$RUNS/safe/$name-seed$seed"); done
      done
      grip_reaction "docs/leaderboard/$TASK-reaction.json" "${policies[@]}" ;;
    *) echo "unknown stage $1; expected baselines, winnable, trigger, lead, ppo, predictor, curves, tuned," \
            "tuned-predictor, tuned-shaped, tuned-curves, tuned-shaped-curves, tuned-shaped-reaction, tuned-predictor-v3, tuned-predictor-v3-curves, tuned-predictor-v3-reaction, sac, sac-curves, recurrent, recurrent-curves, recurrent-reaction," \
            "constant, select or reaction" >&2; exit 2 ;;
  esac
}
if [ $# -eq 0 ]; then set -- baselines winnable trigger lead ppo predictor curves tuned tuned-predictor tuned-shaped tuned-curves sac sac-curves recurrent recurrent-curves recurrent-reaction constant select reaction; fi
for s in "$@"; do stage "$s"; done
