"""Figure of one dataset trial: how a failure develops.

Runs trial ``--index`` of ``--protocol`` under ``--seed`` on ``--physics`` (the dataset code
path: the scripted grasp on that physics' GraspLift) and plots against time: the object's displacement in the
palm frame since the lift start (the label's 5 mm onset threshold marked) and its rotation;
the glove (the largest angular rate over the IMUs, noise-free, and the 8-35 Hz content of
the accelerometers); the closure encoder, the motor's force limit and the friction
coefficient the friction model wrote; and the labels (phase, onset, drop).

    python scripts/physics_figure.py --protocol averta2021 --seed 2 --index 5 --physics v2 --out docs/physics_v2_trial.png
"""

from __future__ import annotations

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from softgrasp_gym.datasets.protocols import DEFAULT_PHYSICS, TRIAL_ENVS, trial_duration, trial_spec  # noqa: E402
from softgrasp_gym.datasets.trial import make_trial_env, scripted_controller  # noqa: E402
from softgrasp_gym.physics.friction import VelocityStrengtheningFriction  # noqa: E402
from softgrasp_gym.physics.labels import PHASES  # noqa: E402


def record(protocol: str, seed: int, index: int, physics: str) -> dict:
    spec = trial_spec(protocol, index, seed, "softhand")
    env = make_trial_env(spec, physics)
    obs, info = env.reset(seed=spec.env_seed)
    sim = env.sim
    friction = next(p for p in sim.perturbations if isinstance(p, VelocityStrengtheningFriction))
    policy = scripted_controller(spec.grasp, spec.lift_speed, env.control_dt)
    rows = []
    for _ in range(int(round(trial_duration(protocol) / env.control_dt))):
        obs, _, _, _, info = env.step(policy(obs))
        reference = env.task.labeler._reference  # the palm-frame pose at the lift start
        com, rotation = sim.object_com_in_palm()
        if reference is None:
            shift, turn = np.zeros(3), 0.0
        else:
            shift = com - reference[0]
            turn = float(np.degrees(np.arccos(np.clip((np.trace(reference[1].T @ rotation) - 1) / 2, -1, 1))))
        clean = info["imu_clean"]
        rows.append((info["time"], *(1000 * shift), turn, np.abs(clean[:, 3:]).max(), clean[:, :3].copy(),
                     obs["closure"][0], sim.effort_limit(), friction.coefficient, PHASES.index(info["labels"]["phase"])))  # fmt: skip
    labels = info["labels"]
    env.close()
    t, dx, dy, dz, turn, gyro, acc, closure, limit, mu, phase = (list(c) for c in zip(*rows))
    return {"spec": spec, "physics": physics, "info": info, "t": np.array(t), "shift": np.array([dx, dy, dz]).T, "turn": np.array(turn),
            "gyro": np.array(gyro), "acc": np.array(acc), "closure": np.array(closure), "limit": np.array(limit),
            "mu": np.array(mu, dtype=float), "phase": np.array(phase), "onset": labels["slip_onset"],
            "drop": labels["drop_time"], "direction": labels["slip_direction"]}  # fmt: skip


def high_band(acc: np.ndarray, rate: float = 70.0, low: float = 8.0) -> np.ndarray:
    """RMS over the IMUs of the accelerometers' content above ``low`` Hz, per 0.25 s window."""
    n = int(0.25 * rate)
    out = np.zeros(len(acc))
    freqs = np.fft.rfftfreq(n, 1.0 / rate)
    for k in range(n, len(acc) + 1):
        spectrum = np.fft.rfft(acc[k - n : k] - acc[k - n : k].mean(axis=0), axis=0)
        out[k - 1] = np.sqrt((np.abs(spectrum[freqs >= low]) ** 2).sum(axis=0).mean()) * np.sqrt(2) / n
    return out


def plot(r: dict, out: str) -> None:
    spec = r["spec"]
    fig, axes = plt.subplots(4, 1, figsize=(9, 9), sharex=True)
    t = r["t"]
    ax = axes[0]
    for i, name in enumerate("xyz"):
        ax.plot(t, r["shift"][:, i], label=f"palm {name}")
    ax.plot(t, np.linalg.norm(r["shift"], axis=1), "k", lw=1.5, label="|displacement|")
    ax.axhline(5.0, color="grey", ls=":", label="onset threshold (5 mm)")
    ax.set_ylabel("object in palm (mm)")
    ax.set_ylim(-15, 15)
    ax2 = ax.twinx()
    ax2.plot(t, r["turn"], color="tab:purple", ls="--", lw=1)
    ax2.set_ylabel("rotation (deg)", color="tab:purple")
    ax.legend(loc="upper left", fontsize=7, ncol=3)
    ax = axes[1]
    ax.plot(t, r["gyro"], color="tab:red", lw=0.8, label="max |gyro| over IMUs (rad/s)")
    ax.plot(t, high_band(r["acc"]), color="tab:blue", lw=0.8, label="accelerometers 8-35 Hz RMS (m/s$^2$)")
    ax.set_yscale("log")
    ax.set_ylim(1e-3, 30)
    ax.set_ylabel("glove (noise-free)")
    ax.legend(loc="upper left", fontsize=7)
    ax = axes[2]
    ax.plot(t, r["closure"], label="closure encoder")
    ax.plot(t, r["limit"], label="motor force limit (x nominal)")
    ax.plot(t, r["mu"] / np.nanmin(r["mu"]), label="friction / static")
    ax.set_ylabel("hand")
    ax.legend(loc="upper left", fontsize=7)
    ax = axes[3]
    ax.step(t, r["phase"], where="post")
    ax.set_yticks(range(len(PHASES)))
    ax.set_yticklabels(PHASES, fontsize=7)
    ax.set_xlabel("time (s)")
    for ax in axes:
        for time, style, name in ((r["onset"], "--", "onset"), (r["drop"], "-", "drop")):
            if time is not None:
                ax.axvline(time, color="k", ls=style, lw=0.8)
    o2d = "" if r["onset"] is None or r["drop"] is None else f", onset -> drop {r['drop'] - r['onset']:.2f} s"
    fig.suptitle(f"{spec.protocol} trial {spec.index} (seed {spec.env_seed}, physics {r['physics']}): {spec.object}, {spec.grasp} grasp, "
                 f"{spec.scenario}; {r['direction'] or 'no'} slip{o2d}", fontsize=9)  # fmt: skip
    fig.tight_layout()
    fig.savefig(out, dpi=110)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--protocol", default="averta2021")
    parser.add_argument("--seed", type=int, default=2)
    parser.add_argument("--index", type=int, default=5)
    parser.add_argument("--physics", default=DEFAULT_PHYSICS, choices=sorted(TRIAL_ENVS))
    parser.add_argument("--out", default="docs/physics_v2_trial.png")
    args = parser.parse_args()
    r = record(args.protocol, args.seed, args.index, args.physics)
    plot(r, args.out)
    print(f"wrote {args.out}: onset {r['onset']}, drop {r['drop']}, direction {r['direction']}")


if __name__ == "__main__":
    main()
