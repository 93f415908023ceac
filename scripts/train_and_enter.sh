# Sourced by the leaderboard scripts (scripts/train_leaderboard.sh, scripts/sliphold_v2_leaderboard.sh),
# after scripts/provenance.sh: train one method over seeds and enter each seed, exported as a safe policy.
# Needs TASK (e.g. SlipHold-v2), RUNS, SEEDS (an array), WORKERS and EVAL_EPISODES; ALGO (default ppo);
# plot_curves needs LABELS (an associative array: run name -> label).
sg() { timed python -m softgrasp_gym.cli "$@"; }
board() { sg leaderboard run --task "$TASK" --workers "$WORKERS" --no-progress "$@"; }

train_and_enter() {  # name, group, extra train args...
  local name=$1 group=$2; shift 2
  sg train --algo "${ALGO:-ppo}" --env "softgrasp/$TASK" --seeds "${SEEDS[@]}" --out "$RUNS/$name" --workers "$WORKERS" \
    --eval-episodes "$EVAL_EPISODES" --no-progress --resume "$@"
  for seed in "${SEEDS[@]}"; do
    local safe="$RUNS/safe/$name-seed$seed"  # our own zip, trusted once; entered in the safe format
    [ -f "$safe/policy.json" ] || sg export-policy --model "$RUNS/$name/seed-$seed/model.zip" --out "$safe" --trust-pickle
    board --entry "$name-seed$seed" --group "$group" --policy "$safe"
  done
}

plot_curves() {  # out.png, then run names: the learning curves of those trained so far, labelled by LABELS[name]
  local out=$1 runs=() labels=(); shift
  for name in "$@"; do
    [ -d "$RUNS/$name" ] && runs+=("$RUNS/$name") && labels+=("${LABELS[$name]}")
  done
  timed python scripts/learning_curves.py --runs "${runs[@]}" --labels "${labels[@]}" --out "$out"
}
