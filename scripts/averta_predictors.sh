#!/usr/bin/env bash
# The averta2021 files of one physics version (issue 11), their dataset checks, the three
# Averta GRUs (Delta 1 / 2 / 3 s) trained on the training file with scripts/train_pretrained.sh's
# settings into softgrasp_gym/predictor/weights/softhand-averta17-$PHYSICS-gruD (other versions'
# weights, which back their results, are left alone), and their evaluations on the test file
# (a root seed never used in development or training; with a confidence trigger calibrated on the
# training file's validation split to <= 10 % false triggers). Writes docs/predictors/$PHYSICS/:
# dataset_checks.txt (each command above its output), softhand-averta17-$PHYSICS-gruD/
# (evaluate's outputs) and COMMAND (the commit, every command and its wall time).
#
# Run it from a clean checkout of a commit (a dirty tree is refused: the figures must come from
# committed code), e.g. a worktree: git worktree add --detach /tmp/wt HEAD; cd /tmp/wt;
# PHYSICS=v2 DATA=/path/to/data/v2 PYTHONPATH=$PWD scripts/averta_predictors.sh.
# The data stage makes DATA's files (kept between runs; an existing file is not remade):
#   v1 (scripts/train_pretrained.sh's data stage): training root seed 11, 720 trials; test 12, 360
#   v2: training root seed 31, 1440 trials; test 32, 360 (Averta's 1800 trials, 20 % test)
#   v3: training root seed 51, 1440 trials; test 52, 360 (as v2, on seeds never used before)
# STAGES (default "data checks train evaluate") runs a subset; PARALLEL=1 trains and evaluates the
# three GRUs one after the other instead of side by side (one torch thread each either way).
# SEGMENT_MODE=stream trains on the lead segments plus windows from the successes' whole streams
# (softgrasp_gym/datasets/segment.py), into softhand-averta17-$PHYSICS-stream-gruD (weights and
# evaluations), tested like the others on the lead segments and online.
set -euo pipefail
PHYSICS=${PHYSICS:-v2}
case $PHYSICS in
  v1) TRAIN_SEED=11 TRAIN_N=720 TEST_SEED=12 TEST_N=360 ;;
  v2) TRAIN_SEED=31 TRAIN_N=1440 TEST_SEED=32 TEST_N=360 ;;
  v3) TRAIN_SEED=51 TRAIN_N=1440 TEST_SEED=52 TEST_N=360 ;;
  *) echo "PHYSICS must be v1, v2 or v3, got '$PHYSICS'" >&2; exit 2 ;;
esac
DATA=${DATA:-data/$PHYSICS}
WORKERS=${WORKERS:-2}
WEIGHTS=softgrasp_gym/predictor/weights
EVAL=docs/predictors/$PHYSICS
STAGES=${STAGES:-"data checks train evaluate"}
PARALLEL=${PARALLEL:-3}
SEGMENT_MODE=${SEGMENT_MODE:-lead}
case $SEGMENT_MODE in
  lead) NAME=softhand-averta17-$PHYSICS ;;
  stream) NAME=softhand-averta17-$PHYSICS-stream ;;
  *) echo "SEGMENT_MODE must be lead or stream, got '$SEGMENT_MODE'" >&2; exit 2 ;;
esac
export OMP_NUM_THREADS=1
has() { [[ " $STAGES " == *" $1 "* ]]; }

LOG="$EVAL/COMMAND"
# shellcheck source=scripts/provenance.sh
source "$(dirname "$0")/provenance.sh"
[ -f "$LOG" ] || printf '# scripts/averta_predictors.sh (PHYSICS=%s) at commit %s\n' "$PHYSICS" "$COMMIT" > "$LOG"

if has data; then
  mkdir -p "$DATA"
  gen() {  # n seed name
    [ -f "$DATA/$3.h5" ] || timed softgrasp dataset generate --protocol averta2021 --physics "$PHYSICS" --n "$1" \
      --seed "$2" --hand softhand --out "$DATA/$3.h5" --workers "$WORKERS" --resume
  }
  gen "$TRAIN_N" "$TRAIN_SEED" averta2021_train
  gen "$TEST_N" "$TEST_SEED" averta2021_test
fi

if has checks; then
  {
    printf '# Dataset checks of the physics %s files (issue 11), at commit %s, %s\n' "$PHYSICS" "$COMMIT" "$(date -u +%FT%TZ)"
    printf '# by scripts/averta_predictors.sh; each command is shown above its output.\n'
    check() { printf '\n$ OMP_NUM_THREADS=1 softgrasp %s\n' "$*"; softgrasp "$@"; }
    check dataset info --data "$DATA/averta2021_test.h5"
    check dataset info --data "$DATA/averta2021_train.h5"
    for delta in 1 2 3; do
      check dataset baseline --data "$DATA/averta2021_test.h5" --train "$DATA/averta2021_train.h5" --delta "$delta"
    done
  } > "$EVAL/dataset_checks.txt.tmp"
  mv "$EVAL/dataset_checks.txt.tmp" "$EVAL/dataset_checks.txt"
  note "dataset checks -> $EVAL/dataset_checks.txt  # commit $COMMIT, $(date -u +%FT%TZ)"
fi

run_deltas() {  # fn: each Delta, PARALLEL at a time
  local fn=$1 pids=() delta
  for delta in 1 2 3; do
    "$fn" "$delta" &
    pids+=($!)
    if [ "$PARALLEL" -le 1 ]; then wait "${pids[-1]}"; fi
  done
  for pid in "${pids[@]}"; do wait "$pid"; done
}
train_one() {
  timed softgrasp predictor train --arch gru --delta "$1" --data "$DATA/averta2021_train.h5" --seed 0 \
    --segment-mode "$SEGMENT_MODE" --out "$WEIGHTS/$NAME-gru$1" --no-progress
}
evaluate_one() {  # remakes the evaluation; the online figures add a trigger calibrated on the validation split
  rm -rf "$EVAL/$NAME-gru$1"
  timed softgrasp predictor evaluate --model "$WEIGHTS/$NAME-gru$1" --data "$DATA/averta2021_test.h5" \
    --calibrate-on "$DATA/averta2021_train.h5" --out "$EVAL/$NAME-gru$1"
}
if has train; then run_deltas train_one; fi
if has evaluate; then run_deltas evaluate_one; fi
sha256sum "$WEIGHTS/$NAME"-gru*/model.safetensors >> "$LOG" 2>/dev/null || true
