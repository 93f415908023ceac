#!/usr/bin/env bash
# Every figure of the primitive tasks (docs/primitives/, leaderboards/results/{PrimitiveSelect,ReactiveAdapt}-v0),
# in order. Run from a clean checkout (the records keep the commit). About 3 hours of CPU on a shared 2-core machine.
set -euo pipefail
export MUJOCO_GL=${MUJOCO_GL:-egl}
RUNS=${RUNS:-runs/primitives}
W=${WORKERS:-2}
ROLL="python scripts/primitive_rollouts.py --workers $W"
PRIMS="top top_left top_right bottom pinch pinch_left pinch_right slide lateral"

# 1. the 13 basis adaptation profiles (about 1 min)
python scripts/record_adaptations.py --out softgrasp_gym/controllers/data/adaptations.npz --report docs/primitives/adaptations.md

# 2. exhaustive rollouts of the nine primitives on 110 training configurations -> the kind oracle
for p in $PRIMS; do
  $ROLL --env softgrasp/PrimitiveSelect-v0 --objects household_train --episodes 110 --root-seed 20261301 \
        --policy fixed:$p --out $RUNS/train/fixed-$p.json
done
python scripts/primitive_results.py oracle --runs $RUNS/train --oracle-out docs/primitives/kind_oracle.json

# 3. the RGB classifier (1500 rendered training configurations) and the learned reaction (DQN)
python scripts/train_primitive_classifier.py --episodes 1500 --epochs 30 --out docs/primitives/classifier
python scripts/train_reaction.py --algo dqn --timesteps 600 --seed 0 --out $RUNS/reaction/dqn-0

# 4. the 111 test configurations of each leaderboard
SEL="--env softgrasp/PrimitiveSelect-v0 --objects household_test --episodes 111 --root-seed 20261313"
for p in $PRIMS; do $ROLL $SEL --policy fixed:$p --out $RUNS/test/fixed-$p.json; done
$ROLL $SEL --policy label --out $RUNS/test/label.json
$ROLL $SEL --policy kind:docs/primitives/kind_oracle.json --out $RUNS/test/kind-oracle.json
$ROLL $SEL --policy classifier:docs/primitives/classifier --out $RUNS/test/classifier.json
COV=$(python -c "from softgrasp_gym.tasks.reactive_adapt import covariation_objects; print(','.join(covariation_objects('test')))")
ADA="--env softgrasp/ReactiveAdapt-v0 --objects $COV --episodes 111 --root-seed 20261314"
$ROLL $ADA --policy adapt:0 --out $RUNS/test/no-reaction.json
$ROLL $ADA --policy covariation --out $RUNS/test/covariation.json
$ROLL $ADA --policy correction --out $RUNS/test/correction.json
$ROLL $ADA --policy sb3:$RUNS/reaction/dqn-0/model.zip --out $RUNS/test/dqn-0.json

# 5. results files, tables, the leaderboards' README and site
python scripts/primitive_results.py report --runs $RUNS/test --out docs/primitives/RESULTS.md
softgrasp leaderboard render --html leaderboards/site
