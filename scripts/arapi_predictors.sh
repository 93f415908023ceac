#!/usr/bin/env bash
# One physics version (issue 11; PHYSICS=v1, v2 or v3, default v2): Arapi's per-step failure predictor
# (the CNN + LSTM) for paper 1's three columns (SoftHand, RBO hand, both merged), trained on
# the arapi2020 training file of each column with the v1 predictors' settings (12 epochs,
# 32 convolution channels) into softgrasp_gym/predictor/weights/<hand>-arapi16-$PHYSICS-predictor
# and evaluated on the column's test file (offline and online figures, evaluate's outputs in
# docs/predictors/$PHYSICS/<hand>-arapi16-$PHYSICS-predictor/). Appends the commands, their wall
# times, the commit and the weights' sha256 to docs/predictors/$PHYSICS/COMMAND.
#
# Needs the files of scripts/arapi_classifiers.sh (same PHYSICS and DATA). Run it from a clean
# checkout of a commit, e.g. git worktree add --detach /tmp/wt HEAD; cd /tmp/wt;
# PHYSICS=v2 DATA=/path/to/data/v2 PYTHONPATH=$PWD scripts/arapi_predictors.sh [softhand|rbo|mixed ...]
set -euo pipefail
PHYSICS=${PHYSICS:-v2}
case $PHYSICS in
  v1|v2|v3) ;;
  *) echo "PHYSICS must be v1, v2 or v3, got '$PHYSICS'" >&2; exit 2 ;;
esac
DATA=${DATA:-data/$PHYSICS}
WEIGHTS=softgrasp_gym/predictor/weights
EVAL=docs/predictors/$PHYSICS
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-2}
LOG="$EVAL/COMMAND"
# shellcheck source=scripts/provenance.sh
source "$(dirname "$0")/provenance.sh"

if [ $# -eq 0 ]; then set -- softhand rbo mixed; fi
for hand in "$@"; do
  case $hand in
    softhand|rbo|mixed) ;;
    *) echo "unknown column '$hand'; expected softhand, rbo or mixed" >&2; exit 2 ;;
  esac
  for part in train test; do
    [ -f "$DATA/arapi2020_${hand}_$part.h5" ] || { echo "missing $DATA/arapi2020_${hand}_$part.h5: run scripts/arapi_classifiers.sh first" >&2; exit 1; }
  done
done
for hand in "$@"; do
  name=$hand-arapi16-$PHYSICS-predictor
  timed softgrasp predictor train --arch predictor --data "$DATA/arapi2020_${hand}_train.h5" --seed 0 \
    --weights-dtype float16 --epochs 12 --hparams '{"conv_channels": 32}' --out "$WEIGHTS/$name" --no-progress
  timed softgrasp predictor evaluate --model "$WEIGHTS/$name" --data "$DATA/arapi2020_${hand}_test.h5" --out "$EVAL/$name"
  sha256sum "$WEIGHTS/$name/model.safetensors" >> "$LOG"
done
