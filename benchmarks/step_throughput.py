"""Env steps/s against raw MuJoCo physics, per physics version and hand, and the arm mount.

For each physics version (v0 to v3; ``--versions``) and hand, three rollouts are timed through ``env.step``
(the full stack: action checks, wrist target, physics, IMU noise and window, slip vibration,
friction model, labels, reward, info): ``open``, GraspLift with the hand held still and open
before the object (in the lateral start the thumb rests on the rough cylinder's side);
``grasp``, GraspLift's scripted lateral grasp of the rough cylinder (approach, close, lift,
hold); ``hold``, SlipHold's held grasp after its scripted hand-over (no scenario, nominal
grip, no tilt; on v2 and v3, SlipHold-v1's task with ``physics="v2"`` or ``"v3"``). The same physics is then replayed with bare ``mujoco.mj_step(model, data,
nstep)`` from the same initial state, with the recorded actuator, force-limit, mocap,
friction and applied-force inputs, so both runs integrate the same trajectory with the same
contacts. ``python ms/step`` is the env's step time less the raw physics' (CPU time): what
the env adds per step. Each hand wears its first glove layout (the SoftHand and the RBO hand
``arapi16``, choi4 ``arapi13``). The Panda-like arm (``mount="panda"``) is timed on the grasp
beside the floating wrist. Repeats are interleaved (every variant once per round), so that
a shared machine's load hits all alike; rates are medians over rounds, from wall-clock time
and from the process's CPU time (``time.process_time``, which a busy neighbour inflates less).

    python benchmarks/step_throughput.py [--steps 600] [--repeats 5] [--hands softhand,rbo] [--rollouts open,hold]
                                         [--versions v1,v2]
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
VERSIONS = ("v0", "v1", "v2", "v3")
#: the SlipHold id whose task the ``hold`` rollout runs, per physics version (given as ``physics``)
HOLD_ENV = {"v0": "softgrasp/SlipHold-v0", "v1": "softgrasp/SlipHold-v1", "v2": "softgrasp/SlipHold-v1",
            "v3": "softgrasp/SlipHold-v1"}


ROLLOUTS = ("open", "grasp", "hold")


class Rollout:
    """One timed rollout kind: ``open`` (still, open hand), ``grasp`` (scripted) or ``hold``
    (SlipHold's held grasp)."""

    def __init__(self, kind: str, steps: int) -> None:
        self.kind, self.steps = kind, steps

    def make(self, version: str, hand: str, mount: str = "floating") -> gym.Env:
        layout = hand_layouts(hand)[0]
        if self.kind == "hold":
            return gym.make(HOLD_ENV[version], physics=version, hand=hand, imu_layout=layout, mount=mount,
                            scenario="none", max_episode_steps=None)  # fmt: skip
        return gym.make(f"softgrasp/GraspLift-{version}", hand=hand, imu_layout=layout, mount=mount,
                        objects=OBJECT, grasp=GRASP, max_episode_steps=None)  # fmt: skip

    def actions(self, env):
        if self.kind == "grasp":
            return ScriptedGrasp(GRASP, env.unwrapped.dt)
        action = np.zeros(env.action_space.shape, dtype=np.float32)
        if self.kind == "open":
            action[6] = -1.0
        return lambda obs: action

    def env_rates(self, version: str, hand: str, mount: str = "floating") -> tuple[float, float]:
        """(wall, CPU) env steps/s."""
        env = self.make(version, hand, mount)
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
        env = self.make(version, hand)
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
            # what the step applied: commands, wrist target, slip vibration / pull forces, the
            # friction the friction model wrote (v1) and the grip's force limit (SlipHold)
            replay["inputs"].append((d.ctrl.copy(), d.mocap_pos.copy(), d.mocap_quat.copy(), d.xfrc_applied.copy(),
                                     sim.model.geom_friction[geoms].copy(),
                                     sim.model.actuator_forcerange.copy()))  # fmt: skip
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
        for u, pos, quat, xfrc, friction, forcerange in replay["inputs"]:
            data.mocap_pos[:] = pos
            data.mocap_quat[:] = quat
            data.xfrc_applied[:] = xfrc
            data.ctrl[:] = u
            model.geom_friction[geoms] = friction
            model.actuator_forcerange[:] = forcerange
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
    parser.add_argument("--rollouts", default=",".join(ROLLOUTS), help="comma-separated rollouts (default: all)")
    parser.add_argument("--versions", default=",".join(VERSIONS), help="comma-separated physics versions (default: all)")
    args = parser.parse_args()
    hands = args.hands.split(",")
    versions = args.versions.split(",")
    unknown = sorted(set(versions) - set(VERSIONS))
    if unknown:
        parser.error(f"--versions: unknown physics {unknown}; expected from {list(VERSIONS)}")
    lengths = {"open": args.steps // 2, "grasp": args.steps, "hold": args.steps // 2}
    rollouts = [Rollout(kind, lengths[kind]) for kind in args.rollouts.split(",")]
    print(f"open, grasp: GraspLift, {OBJECT}, {GRASP} grasp; hold: SlipHold, no scenario; open, hold: "
          f"{args.steps // 2} steps, grasp: {args.steps} steps; interleaved, median of {args.repeats} rounds; "
          f"rates as wall / CPU")  # fmt: skip
    print(f"{'hand':<9} {'physics':<7} {'rollout':<7} {'env steps/s':>13} {'raw steps/s':>13} "
          f"{'raw mj_step/s':>15} {'env/raw':>11} {'python ms/step':>14} {'panda env/s':>13}")  # fmt: skip
    results = {}
    for hand in hands:
        replays = {(v, r.kind): r.record(v, hand) for v in versions for r in rollouts}
        samples: dict = {}
        for _ in range(args.repeats):
            for version in versions:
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
            python = statistics.median(1e3 / e[1] - 1e3 / r[1] for e, r in zip(s["env"], s["raw"]))
            panda = f"{statistics.median(x[1] for x in s['panda']):>13.0f}" if s["panda"] else f"{'':>13}"
            results[hand, version, kind] = (env, raw, n)
            print(f"{hand:<9} {version:<7} {kind:<7} {env[0]:>6.0f} /{env[1]:>5.0f} {raw[0]:>6.0f} /{raw[1]:>5.0f} "
                  f"{raw[0] * n:>7.0f} /{raw[1] * n:>6.0f} {ratio[0]:>5.2f} /{ratio[1]:>4.2f} {python:>14.3f} "
                  f"{panda}")  # fmt: skip
    for hand in hands:
        for kind in (r.kind for r in rollouts):
            for old, new in zip(versions, versions[1:]):
                (e0, r0, n0), (e1, r1, n1) = results[hand, old, kind], results[hand, new, kind]
                print(f"{hand} {kind}: {new} / {old} CPU rates: env {e1[1] / e0[1]:.2f}x, raw physics "
                      f"{r1[1] / r0[1]:.2f}x, raw mj_step {r1[1] * n1 / (r0[1] * n0):.2f}x")  # fmt: skip


if __name__ == "__main__":
    main()
