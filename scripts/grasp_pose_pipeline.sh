#!/usr/bin/env bash
# Rebuilds the GraspPose-v0 labels, networks and every figure of docs/grasp_pose/ (Choi et al. 2018).
#
#   git worktree add --detach /tmp/gp HEAD && cd /tmp/gp && PYTHONPATH=$PWD bash scripts/grasp_pose_pipeline.sh
#
# Needs the train extra and a clean committed tree (the commit is recorded in docs/grasp_pose/COMMIT).
# Sized for a shared 2-core machine: labels ~2 h (110 placements x 24 grasps, 2 workers, on a
# loaded machine), the 3-D CNN ~30 min (15 epochs of 10 800 grids), the FCN ~5 min, evaluation
# ~10 min, grasps ~10 min.
# Re-run it after a physics change: the labels are simulated, nothing is tuned to them.
# EPOCHS (default 15, the paper's) sets both networks' epochs; THREADS (default 1) torch's CPU threads.
# Label files already complete in $DATA are kept (generate --resume checks their settings);
# relabel_check.json then re-plays a few of their instances at this commit, bit for bit.
# The shipped weights (softgrasp_gym/predictor/weights/choi4-3dcnn) are $DATA/choi-3dcnn, copied
# with their sha256 recorded in softgrasp_gym/predictor/pretrained.py, in a later commit.
set -euo pipefail
DATA=${DATA:-data/grasp_pose}
OUT=docs/grasp_pose
PY=${PYTHON:-python}
EPOCHS=${EPOCHS:-15}
THREADS=${THREADS:-1}
export OMP_NUM_THREADS=$THREADS
if [ -n "$(git status --porcelain --untracked-files=no)" ]; then
  echo "the tree has uncommitted changes: commit them (or run in a clean worktree)" >&2
  exit 1
fi
mkdir -p "$DATA" "$OUT"
{ echo "DATA=$DATA EPOCHS=$EPOCHS THREADS=$THREADS bash scripts/grasp_pose_pipeline.sh"; echo "commit $(git rev-parse HEAD)"; } > "$OUT/COMMAND"
stage() { echo "$(date -u +%FT%TZ) $*" >> "$OUT/COMMAND"; }
sg() { stage "grasp-pose $*"; nice -n 10 "$PY" -m softgrasp_gym.cli grasp-pose "$@"; }
sg generate --split train --per-object 6 --seed 0 --out "$DATA/train.h5" --workers 2 --resume
sg generate --split test --per-object 5 --seed 1 --out "$DATA/test.h5" --workers 2 --resume
sg info --data "$DATA/train.h5" > "$OUT/labels_train.txt"
sg info --data "$DATA/test.h5" > "$OUT/labels_test.txt"
stage "relabel check"
nice -n 10 "$PY" scripts/grasp_pose_relabel_check.py --data "$DATA/train.h5" "$DATA/test.h5" --instances 3 --seed 0 \
  --out "$OUT/relabel_check.json"
sg train --arch choi-3dcnn --data "$DATA/train.h5" --out "$DATA/choi-3dcnn" --epochs "$EPOCHS" --seed 0 --threads "$THREADS"
sg train --arch fcn --data "$DATA/train.h5" --out "$DATA/fcn" --epochs "$EPOCHS" --seed 0 --threads "$THREADS"
cp "$DATA/choi-3dcnn/config.json" "$OUT/cnn_config.json"
cp "$DATA/fcn/config.json" "$OUT/fcn_config.json"
sg evaluate --data "$DATA/test.h5" --train-data "$DATA/train.h5" --cnn "$DATA/choi-3dcnn" --fcn "$DATA/fcn" \
  --out "$OUT/evaluation" --seed 0
sg success --cnn "$DATA/choi-3dcnn" --tries 10 --seed 2 --out "$OUT/success.json" --no-progress
stage "prior"
nice -n 10 "$PY" scripts/grasp_pose_prior.py --data "$DATA/test.h5" --train-data "$DATA/train.h5" --cnn "$DATA/choi-3dcnn" \
  --fcn "$DATA/fcn" --tries 10 --seed 2 --out "$OUT/prior.json" > "$OUT/prior.txt"
stage "panda"
nice -n 10 "$PY" scripts/grasp_pose_panda.py --labels "$DATA/train.h5" --out "$OUT/panda.json" > "$OUT/panda.txt"
stage "depth benchmark"
MUJOCO_GL=${MUJOCO_GL:-egl} nice -n 10 "$PY" scripts/depth_benchmark.py --out "$OUT/depth_benchmark.json"
stage "done"
git rev-parse HEAD > "$OUT/COMMIT"
"$PY" scripts/grasp_pose_results.py --docs "$OUT"
