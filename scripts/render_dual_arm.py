"""A picture of DualArmRecovery-v0 mid-regrasp: both arms, the helper's palm under the object.

    MUJOCO_GL=egl python scripts/render_dual_arm.py --out docs/dual_arm/regrasp.png [--seed 0] [--start 3.5] [--policy scripted_oracle]

Plays one weak-closure episode of the scripted regrasp and renders, with MuJoCo's renderer
(as ``softgrasp render`` does), a 640 x 480 view from beside the table 0.4 s after the helper
first touches the object (or at the episode's last step). ``--policy scripted_gru`` or
``scripted_oracle`` starts the regrasp on that trigger; ``--start T`` starts it at ``T`` s
instead (before the sag: the catch the trigger would allow if it came that early).
"""

from __future__ import annotations

import argparse
import pathlib
import sys

import gymnasium as gym
import mujoco
import numpy as np

import softgrasp_gym  # noqa: F401
from softgrasp_gym.agents.recovery import OracleSlipObservation, ScriptedRecovery
from softgrasp_gym.arguments import seed
from softgrasp_gym.controllers.recovery import RecoveryPrimitive
from softgrasp_gym.io import check_writable, figure_suffixes

SIZE = (480, 640)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=pathlib.Path, required=True)
    parser.add_argument("--seed", type=seed, default=0)
    parser.add_argument("--object", default="handle_cylinder_smooth")
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--start", type=float, default=None, help="start the regrasp at this time (s)")
    group.add_argument("--policy", choices=("scripted_gru", "scripted_oracle"), default=None)
    args = parser.parse_args(argv)
    try:
        check_writable(args.out, suffixes=figure_suffixes())
    except ValueError as error:
        parser.error(str(error))
    if args.start is None and args.policy is None:
        args.start = 3.5
    env = gym.make("softgrasp/DualArmRecovery-v0", scenario="weak_closure", objects=args.object)
    if args.policy == "scripted_gru":
        from softgrasp_gym.wrappers import FailurePredictorObservation

        env = FailurePredictorObservation(env)
    elif args.policy == "scripted_oracle":
        env = OracleSlipObservation(env)
    sim = env.unwrapped.sim
    obs, info = env.reset(seed=args.seed)
    if args.policy is not None:
        policy = ScriptedRecovery(env.action_space, control_dt=env.unwrapped.dt)
        act = lambda o, first: policy.predict({k: v[None] for k, v in o.items()}, None, np.array([first]))[0][0]  # noqa: E731
    else:
        primitive = RecoveryPrimitive(env.unwrapped.dt)

        def act(o, first):
            if primitive.phase == "wait" and info["time"] >= args.start:
                primitive.start("central", o)
            return primitive(o)

    first, done = True, False
    while not done:
        obs, _, terminated, truncated, info = env.step(act(obs, first))
        first, done = False, terminated or truncated
        if info["helper_contact_time"] is not None and info["time"] >= info["helper_contact_time"] + 0.4:
            break  # the helper's hand has closed round the object
    renderer = mujoco.Renderer(sim.model, *SIZE)
    camera = mujoco.MjvCamera()
    camera.lookat[:] = [0.0, 0.0, 0.3]  # level with the hands, from beside the holder's palm
    camera.distance, camera.azimuth, camera.elevation = 0.75, -120.0, -4.0
    renderer.update_scene(sim.data, camera=camera)
    import matplotlib.image

    matplotlib.image.imsave(args.out, renderer.render())
    renderer.close()
    print(f"wrote {args.out}: t = {info['time']:.2f} s, held by {info['held_by']}, {info['object']} "
          f"({'regrasp at ' + str(args.start) + ' s' if args.policy is None else args.policy})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
