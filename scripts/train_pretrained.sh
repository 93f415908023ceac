#!/usr/bin/env bash
# Rebuilds the shipped failure predictors (softgrasp_gym/predictor/weights/) from scratch:
# generates the datasets, trains every network with the papers' settings, evaluates each on
# a test file generated from a root seed never used in training, and writes the figures
# quoted in softgrasp_gym/predictor/weights/MODEL_CARD.md into docs/predictors/.
# About 2 hours on a shared 2-core CPU (most of it dataset generation and the CNN+LSTM). DATA (default ./data) holds the generated .h5 files.
set -euo pipefail
DATA=${DATA:-data}
WEIGHTS=softgrasp_gym/predictor/weights
EVAL=docs/predictors
WORKERS=${WORKERS:-2}
mkdir -p "$DATA" "$EVAL"

gen() {  # protocol n seed name
  [ -f "$DATA/$4.h5" ] || softgrasp dataset generate --protocol "$1" --n "$2" --seed "$3" --hand softhand \
    --out "$DATA/$4.h5" --workers "$WORKERS"
}
gen arapi2020 200 1 arapi2020_train
gen arapi2020 80 2 arapi2020_test
gen averta2021 450 1 averta2021_train
gen averta2021 150 2 averta2021_test
gen everyday 130 3 everyday

fresh() { rm -rf "$@"; }
fresh "$WEIGHTS"/softhand-* "$EVAL"/*
softgrasp predictor train --arch classifier --data "$DATA/arapi2020_train.h5" --seed 0 --weights-dtype float16 \
  --out "$WEIGHTS/softhand-arapi16-classifier"
# 32 conv kernels (in the paper's search space {32, 64, 96, 128}) and 12 epochs: the 64-kernel
# network costs 6x more per batch, beyond a 2-core CPU's budget (36 s per batch of 8 trials)
OMP_NUM_THREADS=1 softgrasp predictor train --arch predictor --data "$DATA/arapi2020_train.h5" --seed 0 --weights-dtype float16 \
  --epochs 12 --hparams '{"conv_channels": 32}' --out "$WEIGHTS/softhand-arapi16-predictor"
# one intra-op thread: the small GRUs run 3-4x faster than with two on a busy 2-core machine
# (and float reductions, hence the weights, are reproducible for a given thread count)
for delta in 1 2 3; do
  OMP_NUM_THREADS=1 softgrasp predictor train --arch gru --delta "$delta" --data "$DATA/averta2021_train.h5" --seed 0 \
    --out "$WEIGHTS/softhand-averta17-gru$delta"
done

for name in softhand-arapi16-classifier softhand-arapi16-predictor; do
  softgrasp predictor evaluate --model "$WEIGHTS/$name" --data "$DATA/arapi2020_test.h5" --out "$EVAL/$name"
done
for delta in 1 2 3; do
  name=softhand-averta17-gru$delta
  softgrasp predictor evaluate --model "$WEIGHTS/$name" --data "$DATA/averta2021_test.h5" --out "$EVAL/$name"
done

# Unseen objects (paper 1's last row): the handle-trained GRU on the everyday protocol, before
# and after fine-tuning on two of its objects, always tested on the ten others (most of
# them are never held by the scripted grasp, so only a few objects give both classes).
TUNE=everyday_lshape_rough,everyday_lshape_smooth  # the two held objects with both classes
softgrasp predictor evaluate --model "$WEIGHTS/softhand-averta17-gru1" --data "$DATA/everyday.h5" \
  --exclude-objects "$TUNE" --out "$EVAL/unseen-gru1-before"
OMP_NUM_THREADS=1 softgrasp predictor train --arch gru --delta 1 --data "$DATA/everyday.h5" --objects "$TUNE" --seed 0 \
  --init "$WEIGHTS/softhand-averta17-gru1" --out "$DATA/gru1-finetuned"
softgrasp predictor evaluate --model "$DATA/gru1-finetuned" --data "$DATA/everyday.h5" \
  --exclude-objects "$TUNE" --out "$EVAL/unseen-gru1-after"
