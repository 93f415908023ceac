"""``softgrasp demo``: the scripted grasp on every eigen-object and handle (GraspLift-v2).

Prints a table (object, mass, friction, lifted?, held?, max slip) and writes a PNG of the
IMU streams of one success and one failure, in the style of the seed papers' figures.
"""

from __future__ import annotations

import dataclasses
import pathlib

import gymnasium as gym
import numpy as np

from softgrasp_gym.controllers.scripted import ScriptedGrasp, grasp_for
from softgrasp_gym.tasks.grasp_lift import LIFT_TARGET
from softgrasp_gym.io import atomic_path, check_writable
from softgrasp_gym.models.objects import OBJECT_GROUPS

DEMO_OBJECTS = OBJECT_GROUPS["eigen"] + OBJECT_GROUPS["handles"]
DEMO_ENV = "softgrasp/GraspLift-v2"  # the newest physics


@dataclasses.dataclass
class Trial:
    """Outcome and recorded streams of one scripted grasp."""

    object: str
    grasp: str
    mass: float
    friction: float
    lifted: bool
    held: bool
    max_slip_mm: float
    time: np.ndarray
    imu: np.ndarray  # (T, n_imu, 6) readings as the policy saw them


def run_trial(object_name: str, hand: str, seed: int, max_steps: int = 700) -> Trial:
    """Run the scripted grasp once on one object and record the IMU stream."""
    grasp = grasp_for(object_name)
    env = gym.make(DEMO_ENV, hand=hand, objects=object_name, grasp=grasp)
    obs, info = env.reset(seed=seed)
    policy = ScriptedGrasp(grasp, env.unwrapped.control_dt)
    times, samples, lifted = [info["time"]], [obs["imu"][-1]], False
    for _ in range(max_steps):
        obs, _, terminated, truncated, info = env.step(policy(obs))
        times.append(info["time"])
        samples.append(obs["imu"][-1])
        lifted = lifted or info.get("lift_height", 0.0) >= LIFT_TARGET
        if terminated or truncated:
            break
    env.close()
    return Trial(
        object=object_name,
        grasp=grasp,
        mass=info["mass"],
        friction=info["friction"],
        lifted=lifted,
        held=bool(info.get("is_success", False)),
        max_slip_mm=float(info.get("max_slip", float("nan"))),
        time=np.asarray(times),
        imu=np.asarray(samples),
    )


def render_grasp(hand: str, object_name: str, path: pathlib.Path, seed: int = 0) -> pathlib.Path:
    """Render the scripted grasp of ``object_name`` while it is held, as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    grasp = grasp_for(object_name)
    env = gym.make(
        DEMO_ENV, hand=hand, objects=object_name, grasp=grasp,
        render_mode="rgb_array", max_episode_steps=None,
    )  # fmt: skip
    obs, _ = env.reset(seed=seed)
    policy = ScriptedGrasp(grasp, env.unwrapped.control_dt)
    while policy.phase != "holding":
        obs, *_ = env.step(policy(obs))
    frame = env.render()
    env.close()
    with atomic_path(path) as tmp:
        plt.imsave(tmp, frame)
    return path


def format_table(trials: list[Trial]) -> str:
    header = f"{'object':<24} {'grasp':<8} {'mass kg':>8} {'friction':>8} {'lifted':>7} {'held':>5} {'max slip mm':>12}"
    rows = [header, "-" * len(header)]
    for t in trials:
        rows.append(
            f"{t.object:<24} {t.grasp:<8} {t.mass:>8.3f} {t.friction:>8.2f} "
            f"{'yes' if t.lifted else 'no':>7} {'yes' if t.held else 'no':>5} {t.max_slip_mm:>12.1f}"
        )
    return "\n".join(rows)


def plot_streams(success: Trial | None, failure: Trial | None, path: pathlib.Path) -> None:
    """Acceleration and gyro panels (all IMUs) of a success and a failure."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    trials = [t for t in (success, failure) if t is not None]
    fig, axes = plt.subplots(2, len(trials), figsize=(6 * len(trials), 6), squeeze=False, sharex="col")
    for col, trial in enumerate(trials):
        label = "success" if trial.held else "failure"
        acc = np.linalg.norm(trial.imu[:, :, :3], axis=2)
        gyro = np.linalg.norm(trial.imu[:, :, 3:], axis=2)
        axes[0, col].plot(trial.time, acc, linewidth=0.7)
        axes[0, col].set_title(f"{label}: {trial.object} ({trial.grasp}, {trial.mass:.2f} kg)")
        axes[0, col].set_ylabel("|acceleration| (m/s$^2$)")
        axes[1, col].plot(trial.time, gyro, linewidth=0.7)
        axes[1, col].set_ylabel("|angular velocity| (rad/s)")
        axes[1, col].set_xlabel("time (s)")
    fig.suptitle("IMU glove streams, one line per IMU (70 Hz)")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)


def run_demo(hand: str, seed: int, out: pathlib.Path, progress: bool = True) -> list[Trial]:
    """Run every demo object, print the table, write the IMU figure.

    Raises:
        OutputError: the figure cannot be written in ``out`` (checked before the trials).
    """
    from tqdm import tqdm

    figure = check_writable(out / "demo_imu_streams.png")
    seeds = np.random.SeedSequence(seed).generate_state(len(DEMO_OBJECTS))
    trials = [
        run_trial(name, hand, int(s))
        for name, s in tqdm(list(zip(DEMO_OBJECTS, seeds)), desc="scripted grasps", disable=not progress)
    ]
    print(format_table(trials))
    success = next((t for t in trials if t.held), None)
    failure = next((t for t in trials if not t.held), None)
    plot_streams(success, failure, figure)
    print(f"held {sum(t.held for t in trials)}/{len(trials)}; IMU figure written to {figure}")
    return trials
