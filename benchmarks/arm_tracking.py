"""Arm mount: wrist tracking of straight lines in free space, and a random-action soak.

Tracking: from a free-space pose above the table (palm down, 0.30 m high), the wrist is
commanded along each of +-x, +-y, +-z at 0.1 m/s for 1 s through the task's own action
(GraspLift-v0's wrist velocity), and the wrist pose is compared with its target every step.
Reported per control mode: the largest position (mm) and orientation (deg) error over all
lines, and the same after the first 0.3 s of each line (the start transient).

Scripted grasps: the scripted top and lateral grasps of the rough cylinder, seeds 0-9, with
the arm and with the floating wrist: how many lift it 10 cm and hold it 3 s.

Soak: random actions, uniform in the action box, for ``--soak`` steps of GraspLift-v0 with
the arm (episodes of 700 steps, over all eigen-objects); reported: physics errors, the
largest joint-limit violation (rad), the largest joint torque as a fraction of its limit.

    python benchmarks/arm_tracking.py [--soak 10000] [--out benchmarks/results/arm_tracking.json]

The JSON records the commit it ran at (make it from a clean committed tree).
"""

from __future__ import annotations

import argparse
import json

import gymnasium as gym
import mujoco
import numpy as np
from tqdm import tqdm

import softgrasp_gym  # noqa: F401  (registers the tasks)
from softgrasp_gym.controllers import ScriptedGrasp
from softgrasp_gym.controllers.wrist import MAX_WRIST_SPEED
from softgrasp_gym.io import atomic_write_text
from softgrasp_gym.leaderboard import git_commit
from softgrasp_gym.models.arms import PandaSpec
from softgrasp_gym.models.mounts import ArmMount
from softgrasp_gym.sim.ik import pose_error

SPEED = 0.1  # m/s
LINE_TIME = 1.0  # s
TRANSIENT = 0.3  # s excluded from the steady-state figures (the start of the line)
START = np.array([-0.05, 0.0, 0.30])
MODES = {
    "cartesian (default)": ArmMount(),
    "joint, tracking preset": ArmMount(control="joint"),
    "joint, chapter preset (K 1e3, D 0.7)": ArmMount(arm=PandaSpec(impedance="chapter"), control="joint"),
}


def free_space_env(mount: ArmMount) -> gym.Env:
    return gym.make(
        "softgrasp/GraspLift-v0", mount=mount, objects="cylinder_rough", imu_noise=False,
        slip_vibration=False, max_episode_steps=None,
    )  # fmt: skip


def tracking(mount: ArmMount) -> dict:
    """Errors while following the six lines, each from the same start pose."""
    env = free_space_env(mount)
    dt = env.unwrapped.dt
    worst, steady = np.zeros(2), np.zeros(2)
    for axis in range(3):
        for sign in (1.0, -1.0):
            env.reset(seed=0)
            sim = env.unwrapped.sim
            quat = sim.wrist_target()[1]
            sim.arm().place(sim.model, sim.data, START, quat)  # lift into free space
            sim.set_wrist_target(START, quat)
            mujoco.mj_forward(sim.model, sim.data)
            for _ in range(35):  # settle there
                env.step(np.zeros(7))
            action = np.zeros(7)
            action[axis] = sign * SPEED / MAX_WRIST_SPEED
            for k in range(round(LINE_TIME / dt)):
                env.step(action)
                target_pos, target_quat = sim.wrist_target()
                pos, wrist_quat = sim.wrist_pose()
                error = pose_error(pos, wrist_quat, target_pos, target_quat)
                sample = np.array([np.linalg.norm(error[:3]) * 1000, np.degrees(np.linalg.norm(error[3:]))])
                worst = np.maximum(worst, sample)
                if (k + 1) * dt > TRANSIENT:
                    steady = np.maximum(steady, sample)
    env.close()
    return {"max_position_mm": worst[0], "max_orientation_deg": worst[1],
            "steady_position_mm": steady[0], "steady_orientation_deg": steady[1]}  # fmt: skip


def scripted_grasps(mount: str, grasp: str, seeds: range) -> int:
    """Episodes in which the scripted grasp lifts the rough cylinder 10 cm and holds it 3 s."""
    held = 0
    for seed in seeds:
        env = gym.make("softgrasp/GraspLift-v0", mount=mount, objects="cylinder_rough", grasp=grasp)
        obs, info = env.reset(seed=seed)
        policy = ScriptedGrasp(grasp, env.unwrapped.dt)
        done = False
        while not done:
            obs, _, terminated, truncated, info = env.step(policy(obs))
            done = terminated or truncated
        held += bool(info["is_success"])
        env.close()
    return held


def soak(steps: int, seed: int = 0) -> dict:
    """Random actions with the default arm mount; divergence, limits and torques."""
    env = gym.make("softgrasp/GraspLift-v0", mount="panda", objects="eigen")
    env.action_space.seed(seed)
    env.reset(seed=seed)
    sim = env.unwrapped.sim
    errors, episodes, violation, torque = 0, 1, 0.0, 0.0
    for _ in tqdm(range(steps), desc="soak", unit="step"):
        _, _, terminated, truncated, info = env.step(env.action_space.sample())
        arm = sim.arm()
        q, _ = arm.joint_state(sim.data)
        violation = max(violation, float(np.max(np.maximum(arm.ranges[:, 0] - q, q - arm.ranges[:, 1]))))
        limits = sim.model.jnt_actfrcrange[sim.model.dof_jntid[arm.dof_adr], 1]
        torque = max(torque, float(np.max(np.abs(sim.data.qfrc_actuator[arm.dof_adr]) / limits)))
        if "physics_error" in info:
            errors += 1
        if terminated or truncated:
            env.reset()
            episodes += 1
    env.close()
    return {"steps": steps, "episodes": episodes, "physics_errors": errors,
            "max_joint_limit_violation_rad": violation, "max_torque_fraction_of_limit": torque}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--soak", type=int, default=10_000)
    parser.add_argument("--out", default=None, help="also write the figures as JSON here")
    args = parser.parse_args()
    results = {"commit": git_commit(), "tracking": {}, "scripted_grasps": {}, "soak": None}
    print(f"lines at {SPEED} m/s for {LINE_TIME} s along +-x, +-y, +-z from {START.tolist()} (palm down)")
    print(f"{'control':<38} {'max mm':>7} {'max deg':>8} {'steady mm':>10} {'steady deg':>11}")
    for name, mount in MODES.items():
        r = tracking(mount)
        results["tracking"][name] = r
        print(
            f"{name:<38} {r['max_position_mm']:>7.2f} {r['max_orientation_deg']:>8.2f} "
            f"{r['steady_position_mm']:>10.2f} {r['steady_orientation_deg']:>11.2f}"
        )
    seeds = range(10)
    for grasp in ("top", "lateral"):
        for mount in ("panda", "floating"):
            held = scripted_grasps(mount, grasp, seeds)
            results["scripted_grasps"][f"{grasp}, {mount}"] = held
            print(f"scripted {grasp} grasp of the rough cylinder, {mount}: held in {held} of {len(seeds)} seeds")
    results["soak"] = soak(args.soak)
    s = results["soak"]
    print(
        f"soak: {s['steps']} random-action steps, {s['episodes']} episodes, {s['physics_errors']} physics errors, "
        f"max joint-limit violation {s['max_joint_limit_violation_rad']:.2e} rad, "
        f"max torque {s['max_torque_fraction_of_limit']:.2f} of the limit"
    )
    if args.out:
        atomic_write_text(args.out, json.dumps(results, indent=2) + "\n")


if __name__ == "__main__":
    main()
