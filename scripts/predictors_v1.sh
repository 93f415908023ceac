#!/usr/bin/env bash
# Physics v1 (issue 11): the dataset checks of the averta2021 v1 files, the three Averta GRUs
# (Delta 1 / 2 / 3 s) trained on the v1 training file with scripts/train_pretrained.sh's
# settings into NEW directories softgrasp_gym/predictor/weights/softhand-averta17-v1-gruD (the
# v0 weights, which back the v0 results, are left alone), and their evaluations on the v1 test
# file (root seed never used in development or training). Writes docs/predictors/v1/:
# dataset_checks.txt (each command above its output), softhand-averta17-v1-gruD/ (evaluate's
# outputs) and COMMAND (the commit, every command and its wall time).
#
# Run it from a clean checkout of a commit (a dirty tree is refused: the figures must come from
# committed code), e.g. a worktree: git worktree add --detach /tmp/wt HEAD; cd /tmp/wt;
# DATA=/path/to/data/v1 PYTHONPATH=$PWD scripts/predictors_v1.sh. DATA holds the files of
# scripts/train_pretrained.sh's data stage (same protocol, seeds and sizes):
#   softgrasp dataset generate --protocol averta2021 --n 720 --seed 11 --hand softhand --out $DATA/averta2021_train.h5
#   softgrasp dataset generate --protocol averta2021 --n 360 --seed 12 --hand softhand --out $DATA/averta2021_test.h5
#   softgrasp dataset generate --protocol arapi2020 --n 200 --seed 21 --hand softhand --out $DATA/arapi2020_softhand_train.h5
# STAGES (default "checks train evaluate") runs a subset; PARALLEL=1 trains and evaluates the
# three GRUs one after the other instead of side by side (one torch thread each either way).
set -euo pipefail
DATA=${DATA:-data/v1}
WEIGHTS=softgrasp_gym/predictor/weights
EVAL=docs/predictors/v1
STAGES=${STAGES:-"checks train evaluate"}
PARALLEL=${PARALLEL:-3}
export OMP_NUM_THREADS=1
has() { [[ " $STAGES " == *" $1 "* ]]; }

LOG="$EVAL/COMMAND"
# shellcheck source=scripts/provenance.sh
source "$(dirname "$0")/provenance.sh"
[ -f "$LOG" ] || printf '# scripts/predictors_v1.sh at commit %s\n' "$COMMIT" > "$LOG"

if has checks; then
  {
    printf '# Dataset checks of the physics v1 files (issue 11), at commit %s, %s\n' "$COMMIT" "$(date -u +%FT%TZ)"
    printf '# by scripts/predictors_v1.sh; each command is shown above its output.\n'
    check() { printf '\n$ OMP_NUM_THREADS=1 softgrasp %s\n' "$*"; softgrasp "$@"; }
    check dataset info --data "$DATA/averta2021_test.h5"
    check dataset info --data "$DATA/averta2021_train.h5"
    check dataset info --data "$DATA/arapi2020_softhand_train.h5"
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
    --out "$WEIGHTS/softhand-averta17-v1-gru$1" --no-progress
}
evaluate_one() {
  timed softgrasp predictor evaluate --model "$WEIGHTS/softhand-averta17-v1-gru$1" --data "$DATA/averta2021_test.h5" \
    --out "$EVAL/softhand-averta17-v1-gru$1"
}
if has train; then run_deltas train_one; fi
if has evaluate; then run_deltas evaluate_one; fi
sha256sum "$WEIGHTS"/softhand-averta17-v1-gru*/model.safetensors >> "$LOG" 2>/dev/null || true
