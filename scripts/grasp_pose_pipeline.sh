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
set -euo pipefail
DATA=${DATA:-data/grasp_pose}
OUT=docs/grasp_pose
PY=${PYTHON:-python}
if [ -n "$(git status --porcelain --untracked-files=no)" ]; then
  echo "the tree has uncommitted changes: commit them (or run in a clean worktree)" >&2
  exit 1
fi
mkdir -p "$DATA" "$OUT"
sg() { nice -n 10 "$PY" -m softgrasp_gym.cli grasp-pose "$@"; }
sg generate --split train --per-object 6 --seed 0 --out "$DATA/train.h5" --workers 2 --resume
sg generate --split test --per-object 5 --seed 1 --out "$DATA/test.h5" --workers 2 --resume
sg info --data "$DATA/train.h5" > "$OUT/labels_train.txt"
sg info --data "$DATA/test.h5" > "$OUT/labels_test.txt"
sg train --arch choi-3dcnn --data "$DATA/train.h5" --out "$DATA/choi-3dcnn" --epochs 15 --seed 0
sg train --arch fcn --data "$DATA/train.h5" --out "$DATA/fcn" --epochs 15 --seed 0
sg evaluate --data "$DATA/test.h5" --train-data "$DATA/train.h5" --cnn "$DATA/choi-3dcnn" --fcn "$DATA/fcn" \
  --out "$OUT/evaluation" --seed 0
sg success --cnn "$DATA/choi-3dcnn" --tries 10 --seed 2 --out "$OUT/success.json"
nice -n 10 "$PY" scripts/grasp_pose_panda.py --labels "$DATA/train.h5" --out "$OUT/panda.json" > "$OUT/panda.txt"
MUJOCO_GL=${MUJOCO_GL:-egl} nice -n 10 "$PY" scripts/depth_benchmark.py --out "$OUT/depth_benchmark.json"
git rev-parse HEAD > "$OUT/COMMIT"
