"""Time and agreement of the two depth backends (mj_multiRay ray casting, MuJoCo GL depth) on
GraspPose-v0 scenes: every grasp-pose object at its first training placement, the robot hidden.

    MUJOCO_GL=egl python scripts/depth_benchmark.py [--repeats 10] [--out docs/grasp_pose/depth_benchmark.json]

Per resolution: median milliseconds per view of each backend, the share of pixels where both
see something or both see nothing, the depth difference where both see (median, 99th
percentile, max, in mm; the large ones are silhouette pixels, where rasterisation and rays
round the other way), and the voxel grids' agreement (intersection over union of the occupied
voxels: the lower-centre alignment follows the cloud's extreme points, so a point more or less at
a silhouette moves the whole voxel lattice by a fraction of a voxel). The load average is
recorded: the times are CPU times on a shared machine.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import softgrasp_gym  # noqa: E402, F401
from softgrasp_gym.grasp_pose.dataset import instance_seed  # noqa: E402
from softgrasp_gym.io import atomic_write_text  # noqa: E402
from softgrasp_gym.models.objects import OBJECT_GROUPS  # noqa: E402
from softgrasp_gym.sensors.depth import DepthCameraSpec, DepthView, point_cloud, segment_table, voxelize  # noqa: E402
from softgrasp_gym.tasks.grasp_pose import CAMERA  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=10)
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("docs/grasp_pose/depth_benchmark.json"))
    args = parser.parse_args()
    objects = OBJECT_GROUPS["grasp_pose_train"] + OBJECT_GROUPS["grasp_pose_test"]
    report = {"objects": len(objects), "repeats": args.repeats, "load_average_start": os.getloadavg(), "resolutions": {}}
    for width, height in ((160, 120), (320, 240)):
        camera = DepthCameraSpec(pos=CAMERA.pos, target=CAMERA.target, fovy=CAMERA.fovy, width=width, height=height)
        views = {b: DepthView(camera, b) for b in ("raycast", "gl")}
        times = {b: [] for b in views}
        same_hit, diffs, iou = [], [], []
        for i, name in enumerate(objects):
            env = gym.make("softgrasp/GraspPose-v0", objects=name, imu_noise=False)
            env.reset(seed=instance_seed(0, i))
            sim = env.unwrapped.sim
            _, scenery = sim.geom_masks()
            scenery = scenery.copy()
            scenery[sim.model.geom("table").id] = True
            depth = {}
            for backend, view in views.items():
                view.render(sim.model, sim.data, hidden=~scenery)  # warm up (GL context, caches)
                for _ in range(args.repeats):
                    t0 = time.perf_counter()
                    depth[backend] = view.render(sim.model, sim.data, hidden=~scenery)
                    times[backend].append(time.perf_counter() - t0)
            ray, gl = depth["raycast"], depth["gl"]
            same_hit.append(float((np.isfinite(ray) == np.isfinite(gl)).mean()))
            both = np.isfinite(ray) & np.isfinite(gl)
            diffs.append(np.abs(ray[both] - gl[both]))
            grids = [voxelize(segment_table(point_cloud(d, camera), np.random.default_rng(0))[0]).grid > 0
                     for d in (ray, gl)]  # fmt: skip
            iou.append(float((grids[0] & grids[1]).sum() / max((grids[0] | grids[1]).sum(), 1)))
            env.close()
        for view in views.values():
            view.close()
        diff = np.concatenate(diffs) * 1000.0
        report["resolutions"][f"{width}x{height}"] = {
            "ms_per_view": {b: round(1000.0 * float(np.median(t)), 2) for b, t in times.items()},
            "same_hit_or_miss": round(float(np.mean(same_hit)), 5),
            "depth_difference_mm": {"median": float(np.median(diff)), "p99": float(np.percentile(diff, 99)),
                                    "p99.9": float(np.percentile(diff, 99.9)), "max": float(diff.max()),
                                    "share_over_1mm": float((diff > 1.0).mean())},
            "voxel_iou": {"mean": round(float(np.mean(iou)), 4), "min": round(float(np.min(iou)), 4)},
        }  # fmt: skip
        print(width, height, report["resolutions"][f"{width}x{height}"], flush=True)
    report["load_average_end"] = os.getloadavg()
    atomic_write_text(args.out, json.dumps(report, indent=2) + "\n")


if __name__ == "__main__":
    main()
