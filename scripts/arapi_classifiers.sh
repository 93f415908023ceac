#!/usr/bin/env bash
# One physics version (issue 11; PHYSICS=v1, v2 or v3, default v2): the arapi2020 files of paper 1's
# three columns (SoftHand, RBO hand, both merged), their dataset checks, and Arapi's
# success/failure classifier trained on each with scripts/train_pretrained.sh's settings into
# softgrasp_gym/predictor/weights/<hand>-arapi16-$PHYSICS-classifier (other versions' weights are
# left alone), evaluated on the test file of the same column (root seeds never used in
# development or training: v1 21-24, v2 41-44, v3 61-64). Writes docs/predictors/$PHYSICS/arapi_dataset_checks.txt,
# <hand>-arapi16-$PHYSICS-classifier/ (evaluate's outputs) and appends to
# docs/predictors/$PHYSICS/COMMAND (commit, commands, wall times).
# Arapi's per-step predictor (the CNN + LSTM) is trained on these files by scripts/arapi_predictors.sh.
#
# Run it from a clean checkout of a commit, e.g. git worktree add --detach /tmp/wt HEAD;
# cd /tmp/wt; PHYSICS=v2 DATA=/path/to/data/v2 PYTHONPATH=$PWD scripts/arapi_classifiers.sh
# (DATA keeps the generated files; v1's SoftHand training file is train_pretrained.sh's).
set -euo pipefail
PHYSICS=${PHYSICS:-v2}
case $PHYSICS in
  v1) SEED0=21 ;;
  v2) SEED0=41 ;;
  v3) SEED0=61 ;;
  *) echo "PHYSICS must be v1, v2 or v3, got '$PHYSICS'" >&2; exit 2 ;;
esac
DATA=${DATA:-data/$PHYSICS}
WEIGHTS=softgrasp_gym/predictor/weights
EVAL=docs/predictors/$PHYSICS
WORKERS=${WORKERS:-2}
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-2}
mkdir -p "$DATA"
LOG="$EVAL/COMMAND"
# shellcheck source=scripts/provenance.sh
source "$(dirname "$0")/provenance.sh"

gen() {  # n seed hand name
  [ -f "$DATA/$4.h5" ] || timed softgrasp dataset generate --protocol arapi2020 --physics "$PHYSICS" --n "$1" \
    --seed "$2" --hand "$3" --out "$DATA/$4.h5" --workers "$WORKERS" --resume
}
gen 200 "$SEED0" softhand arapi2020_softhand_train
gen 80 $((SEED0 + 1)) softhand arapi2020_softhand_test
gen 200 $((SEED0 + 2)) rbo arapi2020_rbo_train
gen 80 $((SEED0 + 3)) rbo arapi2020_rbo_test
for part in train test; do
  [ -f "$DATA/arapi2020_mixed_$part.h5" ] || timed softgrasp dataset merge --out "$DATA/arapi2020_mixed_$part.h5" \
    --data "$DATA/arapi2020_softhand_$part.h5" "$DATA/arapi2020_rbo_$part.h5"
done

{
  printf '# Dataset checks of the physics %s arapi2020 files (issue 11), at commit %s, %s\n' "$PHYSICS" "$COMMIT" "$(date -u +%FT%TZ)"
  printf '# by scripts/arapi_classifiers.sh; each command is shown above its output.\n'
  check() { printf '\n$ softgrasp %s\n' "$*"; softgrasp "$@"; }
  for hand in softhand rbo mixed; do
    check dataset info --data "$DATA/arapi2020_${hand}_test.h5"
  done
  for hand in softhand rbo; do
    check dataset baseline --data "$DATA/arapi2020_${hand}_test.h5" --train "$DATA/arapi2020_${hand}_train.h5"
  done
} > "$EVAL/arapi_dataset_checks.txt.tmp"
mv "$EVAL/arapi_dataset_checks.txt.tmp" "$EVAL/arapi_dataset_checks.txt"
note "arapi2020 dataset checks -> $EVAL/arapi_dataset_checks.txt  # commit $COMMIT, $(date -u +%FT%TZ)"

for hand in softhand rbo mixed; do
  timed softgrasp predictor train --arch classifier --data "$DATA/arapi2020_${hand}_train.h5" --seed 0 \
    --weights-dtype float16 --out "$WEIGHTS/$hand-arapi16-$PHYSICS-classifier" --no-progress
  timed softgrasp predictor evaluate --model "$WEIGHTS/$hand-arapi16-$PHYSICS-classifier" \
    --data "$DATA/arapi2020_${hand}_test.h5" --out "$EVAL/$hand-arapi16-$PHYSICS-classifier"
done
sha256sum "$WEIGHTS"/*-arapi16-"$PHYSICS"-classifier/model.safetensors >> "$LOG"
