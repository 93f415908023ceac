#!/usr/bin/env bash
# Every figure of the primitive tasks on physics v2 (PrimitiveSelect-v1, ReactiveAdapt-v1):
# docs/primitives/v1/ and leaderboards/results/{PrimitiveSelect,ReactiveAdapt}-v1. v0's pipeline
# (scripts/primitives_pipeline.sh) with what depends on the physics re-made: the kind oracle's
# training rollouts, the DQN reaction, every test rollout. What does not is reused: the RGB
# classifier (it sees the object at rest before any contact) and the covariation templates
# (controllers/data/adaptations.npz, recorded on physics v0: the chapter's rule as shipped).
# Run from a clean checkout (the records keep the commit). About 1 hour on a 2-core machine.
# DQN_SEEDS (default "0 1 2") names the reaction's training seeds.
set -euo pipefail
export MUJOCO_GL=${MUJOCO_GL:-egl}
RUNS=${RUNS:-runs/primitives-v1}
OUT=docs/primitives/v1
W=${WORKERS:-2}
ROLL="python scripts/primitive_rollouts.py --workers $W"
PRIMS="top top_left top_right bottom pinch pinch_left pinch_right slide lateral"
mkdir -p "$RUNS" "$OUT"

DQN_SEEDS=${DQN_SEEDS:-0 1 2}

# 1. the learned reaction (DQN, v0's budget), one run per seed, trained beside the rollouts (one core each)
TRAIN=()
for s in $DQN_SEEDS; do
  python scripts/train_reaction.py --env softgrasp/ReactiveAdapt-v1 --algo dqn --timesteps 600 --seed $s \
         --out $RUNS/reaction/dqn-$s > $RUNS/train_reaction-$s.log 2>&1 &
  TRAIN+=($!)
done

# 2. exhaustive rollouts of the nine primitives on v0's 110 training configurations -> the kind oracle
for p in $PRIMS; do
  $ROLL --env softgrasp/PrimitiveSelect-v1 --objects household_train --episodes 110 --root-seed 20261301 \
        --policy fixed:$p --out $RUNS/train/fixed-$p.json
done
python scripts/primitive_results.py oracle --runs $RUNS/train --oracle-out $OUT/kind_oracle.json

# 3. the 111 test configurations of each leaderboard (the v1 specs' root seeds)
SEL="--env softgrasp/PrimitiveSelect-v1 --objects household_test --episodes 111 --root-seed 20261721"
for p in $PRIMS; do $ROLL $SEL --policy fixed:$p --out $RUNS/test/fixed-$p.json; done
$ROLL $SEL --policy label --out $RUNS/test/label.json
$ROLL $SEL --policy kind:$OUT/kind_oracle.json --out $RUNS/test/kind-oracle.json
$ROLL $SEL --policy classifier:docs/primitives/classifier --out $RUNS/test/classifier.json
COV=$(python -c "from softgrasp_gym.tasks.reactive_adapt import covariation_objects; print(','.join(covariation_objects('test')))")
ADA="--env softgrasp/ReactiveAdapt-v1 --objects $COV --episodes 111 --root-seed 20261722"
$ROLL $ADA --policy adapt:0 --out $RUNS/test/no-reaction.json
$ROLL $ADA --policy covariation --out $RUNS/test/covariation.json
$ROLL $ADA --policy correction --out $RUNS/test/correction.json
for pid in "${TRAIN[@]}"; do wait $pid; done
for s in $DQN_SEEDS; do $ROLL $ADA --policy sb3:$RUNS/reaction/dqn-$s/model.zip --out $RUNS/test/dqn-$s.json; done

# 4. results files, tables, the leaderboards' README and site
python scripts/primitive_results.py report --runs $RUNS/test --out $OUT/RESULTS.md
softgrasp leaderboard render --html leaderboards/site
