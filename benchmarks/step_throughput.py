"""Env steps/s against raw MuJoCo physics, per hand, and the arm mount against the floating one.

For each hand, a scripted grasp rollout of GraspLift-v0 is timed through ``env.step`` (the
full stack: action checks, wrist target, physics, IMU noise and window, labels, reward),
with the floating wrist and with the Panda-like arm (``mount="panda"``), side by side.
For the floating wrist the same physics is then replayed with bare
``mujoco.mj_step(model, data, nstep)`` from the same initial state, with the recorded
actuator, mocap and applied-force inputs (the slip vibration's forces included), so both
runs integrate the same trajectory with the same contacts. Reported: medians over repeats
and their ratios.

    python benchmarks/step_throughput.py [--steps 600] [--repeats 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

import gymnasium as gym
import mujoco

import softgrasp_gym  # noqa: F401  (registers the tasks)
from softgrasp_gym.controllers import ScriptedGrasp
from softgrasp_gym.models.hands import HANDS

OBJECT = "cylinder_rough"
GRASPS = ("lateral", "top")  # the raw-physics replay uses the first


def make(hand: str, mount: str, grasp: str) -> gym.Env:
    return gym.make("softgrasp/GraspLift-v0", hand=hand, mount=mount, objects=OBJECT, grasp=grasp, max_episode_steps=None)


def env_rollout(hand: str, mount: str, grasp: str, steps: int) -> float:
    """Time ``steps`` env steps of the scripted grasp; return steps/s."""
    env = make(hand, mount, grasp)
    obs, _ = env.reset(seed=0)
    policy = ScriptedGrasp(grasp, env.unwrapped.dt)
    start = time.perf_counter()
    for _ in range(steps):
        obs, _, _, _, _ = env.step(policy(obs))
    elapsed = time.perf_counter() - start
    env.close()
    return steps / elapsed


def record_inputs(hand: str, steps: int) -> dict:
    """Re-run the floating rollout untimed and record what each step applied."""
    env = make(hand, "floating", GRASPS[0])
    obs, _ = env.reset(seed=0)
    sim = env.unwrapped.sim
    d = sim.data
    replay = {
        "model": sim.model,
        "initial": (d.qpos.copy(), d.qvel.copy(), d.act.copy(), d.mocap_pos.copy(), d.mocap_quat.copy()),
        "ctrl": [], "mocap_pos": [], "mocap_quat": [], "xfrc": [],
        "n_substeps": sim.scene.n_substeps,
    }  # fmt: skip
    policy = ScriptedGrasp(GRASPS[0], env.unwrapped.dt)
    for _ in range(steps):
        obs, _, _, _, _ = env.step(policy(obs))
        replay["ctrl"].append(d.ctrl.copy())
        replay["mocap_pos"].append(d.mocap_pos.copy())
        replay["mocap_quat"].append(d.mocap_quat.copy())
        replay["xfrc"].append(d.xfrc_applied.copy())  # slip vibration, pulls: what the step applied
    env.close()
    return replay


def raw_rollout(replay: dict) -> float:
    """Replay the recorded inputs with bare mj_step; return control steps/s."""
    model = replay["model"]
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:], data.act[:], data.mocap_pos[:], data.mocap_quat[:] = replay["initial"]
    mujoco.mj_forward(model, data)
    n = replay["n_substeps"]
    start = time.perf_counter()
    for u, pos, quat, xfrc in zip(replay["ctrl"], replay["mocap_pos"], replay["mocap_quat"], replay["xfrc"]):
        data.mocap_pos[:] = pos
        data.mocap_quat[:] = quat
        data.xfrc_applied[:] = xfrc
        data.ctrl[:] = u
        mujoco.mj_step(model, data, nstep=n)
    return len(replay["ctrl"]) / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=600)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    print(f"GraspLift-v0, {OBJECT}, scripted grasps, {args.steps} steps, median of {args.repeats}")
    print(
        f"{'hand':<9} {'grasp':<8} {'floating env/s':>15} {'raw steps/s':>12} {'raw mj_step/s':>14} {'env/raw':>8} "
        f"{'panda env/s':>12} {'panda/floating':>15}"
    )
    rates = {}
    for hand in HANDS:
        replay = record_inputs(hand, args.steps)
        for grasp in GRASPS:
            floating, raw, panda = [], [], []
            for _ in range(args.repeats):  # interleaved, so that machine noise hits all alike
                floating.append(env_rollout(hand, "floating", grasp, args.steps))
                if grasp == GRASPS[0]:
                    raw.append(raw_rollout(replay))
                panda.append(env_rollout(hand, "panda", grasp, args.steps))
            arm_ratio = statistics.median(p / f for p, f in zip(panda, floating))
            if grasp == GRASPS[0]:
                rates[hand] = statistics.median(floating)
                env_raw = statistics.median(f / r for f, r in zip(floating, raw))
                raw_cols = f"{statistics.median(raw):>12.0f} {statistics.median(raw) * replay['n_substeps']:>14.0f} {env_raw:>8.2f}"
            else:
                raw_cols = f"{'':>12} {'':>14} {'':>8}"
            print(
                f"{hand:<9} {grasp:<8} {statistics.median(floating):>15.0f} {raw_cols} "
                f"{statistics.median(panda):>12.0f} {arm_ratio:>15.2f}"
            )
    if "softhand" in rates:
        for hand, rate in rates.items():
            if hand != "softhand":
                print(f"{hand} / softhand env speed (floating, {GRASPS[0]}): {rate / rates['softhand']:.2f}")


if __name__ == "__main__":
    main()
