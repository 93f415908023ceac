"""Env steps/s against raw MuJoCo physics, per physics version and hand, and the arm mount.

For each physics version (GraspLift-v0, GraspLift-v1) and hand, two rollouts are timed
through ``env.step`` (the full stack: action checks, wrist target, physics, IMU noise and
window, slip vibration, friction model, labels, reward): ``open``, the hand held still and
open above the object (no contact), and ``grasp``, the scripted lateral grasp of the rough
cylinder (approach, close, lift, hold). The same physics is then replayed with bare
``mujoco.mj_step(model, data, nstep)`` from the same initial state, with the recorded
actuator, mocap, friction and applied-force inputs, so both runs integrate the same
trajectory with the same contacts. Each hand wears its first glove layout (the SoftHand and
the RBO hand ``arapi16``, choi4 ``arapi13``). The Panda-like arm (``mount="panda"``) is timed on the
grasp beside the floating wrist. Repeats are interleaved (every variant once per round),
so that a shared machine's load hits all alike; rates are medians over rounds, from
wall-clock time and from the process's CPU time (``time.process_time``, which a busy
neighbour inflates less).

    python benchmarks/step_throughput.py [--steps 600] [--repeats 5] [--hands softhand,rbo]
"""

from __future__ import annotations

import argparse
import statistics
import time

import gymnasium as gym
import mujoco
import numpy as np

import softgrasp_gym  # noqa: F401  (registers the tasks)
from softgrasp_gym.controllers import ScriptedGrasp
from softgrasp_gym.models.hands import HANDS
from softgrasp_gym.testing import hand_layouts

OBJECT = "cylinder_rough"
GRASP = "lateral"
VERSIONS = ("v0", "v1")


def make(version: str, hand: str, mount: str = "floating") -> gym.Env:
    return gym.make(f"softgrasp/GraspLift-{version}", hand=hand, imu_layout=hand_layouts(hand)[0], mount=mount,
                    objects=OBJECT, grasp=GRASP, max_episode_steps=None)  # fmt: skip


class Rollout:
    """One timed rollout kind: ``open`` (still, open hand, no contact) or ``grasp`` (scripted)."""

    def __init__(self, kind: str, steps: int) -> None:
        self.kind, self.steps = kind, steps

    def actions(self, env):
        if self.kind == "open":
            action = np.zeros(7, dtype=np.float32)
            action[6] = -1.0
            return lambda obs: action
        return ScriptedGrasp(GRASP, env.unwrapped.dt)

    def env_rates(self, version: str, hand: str, mount: str = "floating") -> tuple[float, float]:
        """(wall, CPU) env steps/s."""
        env = make(version, hand, mount)
        obs, _ = env.reset(seed=0)
        policy = self.actions(env)
        wall, cpu = time.perf_counter(), time.process_time()
        for _ in range(self.steps):
            obs, _, _, _, _ = env.step(policy(obs))
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        env.close()
        return self.steps / wall, self.steps / cpu

    def record(self, version: str, hand: str) -> dict:
        """Re-run the floating rollout untimed and record what each step applied."""
        env = make(version, hand)
        obs, _ = env.reset(seed=0)
        sim = env.unwrapped.sim
        d = sim.data
        replay = {
            "model": sim.model,
            "initial": (d.qpos.copy(), d.qvel.copy(), d.act.copy(), d.mocap_pos.copy(), d.mocap_quat.copy()),
            "inputs": [],
            "n_substeps": sim.scene.n_substeps,
        }
        geoms = sim.object_geoms()
        policy = self.actions(env)
        for _ in range(self.steps):
            obs, _, _, _, _ = env.step(policy(obs))
            # what the step applied: commands, wrist target, slip vibration / pull forces, and
            # the friction the friction model wrote (v1) before the step's substeps
            replay["inputs"].append((d.ctrl.copy(), d.mocap_pos.copy(), d.mocap_quat.copy(), d.xfrc_applied.copy(),
                                     sim.model.geom_friction[geoms].copy()))  # fmt: skip
        replay["geoms"] = geoms
        env.close()
        return replay

    @staticmethod
    def raw_rates(replay: dict) -> tuple[float, float]:
        """Replay the recorded inputs with bare mj_step; (wall, CPU) control steps/s."""
        model = replay["model"]
        data = mujoco.MjData(model)
        data.qpos[:], data.qvel[:], data.act[:], data.mocap_pos[:], data.mocap_quat[:] = replay["initial"]
        mujoco.mj_forward(model, data)
        n, geoms = replay["n_substeps"], replay["geoms"]
        wall, cpu = time.perf_counter(), time.process_time()
        for u, pos, quat, xfrc, friction in replay["inputs"]:
            data.mocap_pos[:] = pos
            data.mocap_quat[:] = quat
            data.xfrc_applied[:] = xfrc
            data.ctrl[:] = u
            model.geom_friction[geoms] = friction
            mujoco.mj_step(model, data, nstep=n)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        steps = len(replay["inputs"])
        return steps / wall, steps / cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=600)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--hands", default=",".join(HANDS), help="comma-separated hands (default: all registered)")
    parser.add_argument("--no-arm", action="store_true", help="skip the panda mount")
    args = parser.parse_args()
    hands = args.hands.split(",")
    rollouts = [Rollout("open", args.steps // 2), Rollout("grasp", args.steps)]
    print(f"GraspLift, {OBJECT}, {GRASP} grasp; open: {args.steps // 2} steps, grasp: {args.steps} steps; "
          f"interleaved, median of {args.repeats} rounds; rates as wall / CPU")  # fmt: skip
    print(f"{'hand':<9} {'physics':<7} {'rollout':<7} {'env steps/s':>13} {'raw steps/s':>13} "
          f"{'raw mj_step/s':>15} {'env/raw':>11} {'panda env/s':>13}")  # fmt: skip
    results = {}
    for hand in hands:
        replays = {(v, r.kind): r.record(v, hand) for v in VERSIONS for r in rollouts}
        samples: dict = {}
        for _ in range(args.repeats):
            for version in VERSIONS:
                for rollout in rollouts:
                    key = (version, rollout.kind)
                    s = samples.setdefault(key, {"env": [], "raw": [], "panda": []})
                    s["env"].append(rollout.env_rates(version, hand))
                    s["raw"].append(Rollout.raw_rates(replays[key]))
                    if rollout.kind == "grasp" and not args.no_arm:
                        s["panda"].append(rollout.env_rates(version, hand, "panda"))
        for (version, kind), s in samples.items():
            n = replays[version, kind]["n_substeps"]
            env = [statistics.median(x[i] for x in s["env"]) for i in (0, 1)]
            raw = [statistics.median(x[i] for x in s["raw"]) for i in (0, 1)]
            ratio = [statistics.median(e[i] / r[i] for e, r in zip(s["env"], s["raw"])) for i in (0, 1)]
            panda = f"{statistics.median(x[1] for x in s['panda']):>13.0f}" if s["panda"] else f"{'':>13}"
            results[hand, version, kind] = (env, raw, n)
            print(f"{hand:<9} {version:<7} {kind:<7} {env[0]:>6.0f} /{env[1]:>5.0f} {raw[0]:>6.0f} /{raw[1]:>5.0f} "
                  f"{raw[0] * n:>7.0f} /{raw[1] * n:>6.0f} {ratio[0]:>5.2f} /{ratio[1]:>4.2f} {panda}")  # fmt: skip
    for hand in hands:
        for kind in ("open", "grasp"):
            (e0, r0, n0), (e1, r1, n1) = results[hand, "v0", kind], results[hand, "v1", kind]
            print(f"{hand} {kind}: v1 / v0 CPU rates: env {e1[1] / e0[1]:.2f}x, raw physics {r1[1] / r0[1]:.2f}x, "
                  f"raw mj_step {r1[1] * n1 / (r0[1] * n0):.2f}x")  # fmt: skip


if __name__ == "__main__":
    main()
