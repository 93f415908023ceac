#!/usr/bin/env bash
# Rebuilds the shipped failure predictors (softgrasp_gym/predictor/weights/) from scratch on
# physics v1 (dataset schema 3): generates the datasets, runs the dataset checks, trains every
# network with the papers' settings, evaluates each on test files generated from root seeds
# never used in development or training, and writes the figures quoted in
# softgrasp_gym/predictor/weights/MODEL_CARD.md into docs/predictors/.
# Sizes: arapi2020 200 training + 80 test trials per hand (SoftHand, RBO, and both merged:
# paper 1's three columns); averta2021 720 training + 360 test trials (the paper's test size;
# its 1800 in all would add 720 training trials: AVERTA_TRAIN=1440); everyday 130 trials.
# Measured times are in the model card (a shared 2-core CPU: most of it dataset generation
# and the CNN+LSTM). DATA (default ./data/v1) holds the generated .h5 files; STAGES
# (default "data checks train evaluate") runs a subset.
set -euo pipefail
DATA=${DATA:-data/v1}
WEIGHTS=softgrasp_gym/predictor/weights
EVAL=docs/predictors
WORKERS=${WORKERS:-2}
AVERTA_TRAIN=${AVERTA_TRAIN:-720}
STAGES=${STAGES:-"data checks train evaluate"}
mkdir -p "$DATA" "$EVAL"
has() { [[ " $STAGES " == *" $1 "* ]]; }

gen() {  # protocol n seed hand name
  [ -f "$DATA/$5.h5" ] || softgrasp dataset generate --protocol "$1" --n "$2" --seed "$3" --hand "$4" \
    --out "$DATA/$5.h5" --workers "$WORKERS" --resume
}
if has data; then
  gen arapi2020 200 21 softhand arapi2020_softhand_train
  gen arapi2020 80 22 softhand arapi2020_softhand_test
  gen arapi2020 200 23 rbo arapi2020_rbo_train
  gen arapi2020 80 24 rbo arapi2020_rbo_test
  gen averta2021 "$AVERTA_TRAIN" 11 softhand averta2021_train
  gen averta2021 360 12 softhand averta2021_test
  gen everyday 130 13 softhand everyday
  for part in train test; do
    [ -f "$DATA/arapi2020_mixed_$part.h5" ] || softgrasp dataset merge --out "$DATA/arapi2020_mixed_$part.h5" \
      --data "$DATA/arapi2020_softhand_$part.h5" "$DATA/arapi2020_rbo_$part.h5"
  done
fi

if has checks; then  # the dataset checks, on the test files (root seeds never used for training)
  {
    for f in averta2021_test averta2021_train arapi2020_softhand_test arapi2020_rbo_test everyday; do
      softgrasp dataset info --data "$DATA/$f.h5"
    done
    for delta in 1 2 3; do
      softgrasp dataset baseline --data "$DATA/averta2021_test.h5" --train "$DATA/averta2021_train.h5" --delta "$delta"
    done
    for hand in softhand rbo; do
      softgrasp dataset baseline --data "$DATA/arapi2020_${hand}_test.h5" --train "$DATA/arapi2020_${hand}_train.h5"
    done
    softgrasp dataset baseline --data "$DATA/averta2021_test.h5"
  } > "$EVAL/dataset_checks.txt"
fi

if has train; then
  rm -rf "$WEIGHTS"/softhand-* "$WEIGHTS"/rbo-* "$WEIGHTS"/mixed-*
  for hand in softhand rbo mixed; do
    softgrasp predictor train --arch classifier --data "$DATA/arapi2020_${hand}_train.h5" --seed 0 \
      --weights-dtype float16 --out "$WEIGHTS/$hand-arapi16-classifier"
    # 32 conv kernels (in the paper's search space {32, 64, 96, 128}) and 12 epochs: the
    # 64-kernel network costs 6x more per batch, beyond a 2-core CPU's budget
    OMP_NUM_THREADS=1 softgrasp predictor train --arch predictor --data "$DATA/arapi2020_${hand}_train.h5" --seed 0 \
      --weights-dtype float16 --epochs 12 --hparams '{"conv_channels": 32}' --out "$WEIGHTS/$hand-arapi16-predictor"
  done
  # one intra-op thread: the small GRUs run 3-4x faster than with two on a busy 2-core machine
  # (and float reductions, hence the weights, are reproducible for a given thread count)
  for delta in 1 2 3; do
    OMP_NUM_THREADS=1 softgrasp predictor train --arch gru --delta "$delta" --data "$DATA/averta2021_train.h5" --seed 0 \
      --out "$WEIGHTS/softhand-averta17-gru$delta"
  done
fi

if has evaluate; then
  rm -rf "${EVAL:?}"/*-arapi16-* "$EVAL"/softhand-averta17-* "$EVAL"/unseen-*
  for hand in softhand rbo mixed; do
    for arch in classifier predictor; do
      softgrasp predictor evaluate --model "$WEIGHTS/$hand-arapi16-$arch" --data "$DATA/arapi2020_${hand}_test.h5" \
        --out "$EVAL/$hand-arapi16-$arch"
    done
  done
  for delta in 1 2 3; do
    name=softhand-averta17-gru$delta
    softgrasp predictor evaluate --model "$WEIGHTS/$name" --data "$DATA/averta2021_test.h5" --out "$EVAL/$name"
  done
  # Unseen objects (paper 1's last row): the handle-trained GRU on the everyday protocol, before
  # and after fine-tuning on two of its objects, always tested on the ten others.
  TUNE=everyday_lshape_rough,everyday_lshape_smooth
  softgrasp predictor evaluate --model "$WEIGHTS/softhand-averta17-gru1" --data "$DATA/everyday.h5" \
    --exclude-objects "$TUNE" --out "$EVAL/unseen-gru1-before"
  rm -rf "$DATA/gru1-finetuned"
  OMP_NUM_THREADS=1 softgrasp predictor train --arch gru --delta 1 --data "$DATA/everyday.h5" --objects "$TUNE" --seed 0 \
    --init "$WEIGHTS/softhand-averta17-gru1" --out "$DATA/gru1-finetuned"
  softgrasp predictor evaluate --model "$DATA/gru1-finetuned" --data "$DATA/everyday.h5" \
    --exclude-objects "$TUNE" --out "$EVAL/unseen-gru1-after"
fi
