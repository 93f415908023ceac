"""Figure of one stored trial: labels, acceleration and gyro streams, events marked."""

from __future__ import annotations

import os
import pathlib

import numpy as np

from softgrasp_gym.datasets.storage import Dataset
from softgrasp_gym.io import atomic_path
from softgrasp_gym.physics.labels import PHASES


def plot_trial(dataset: Dataset, index: int, out: str | os.PathLike) -> pathlib.Path:
    """Write a PNG of trial ``index`` (its protocol index) of ``dataset`` to ``out``.

    Top: Arapi's per-sample ``Y``, the phase and the closure encoder. Middle: the
    accelerometer magnitude of every IMU (gravity included). Bottom: the gyroscope
    magnitude of every IMU. Lift start (green), slip onset (orange, dashed) and drop (red)
    are marked on every panel.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    trial = dataset.trial(index)
    meta = trial.meta
    t = trial.time
    fig = Figure(figsize=(10, 8), constrained_layout=True)
    FigureCanvasAgg(fig)
    axes = fig.subplots(3, 1, sharex=True, gridspec_kw={"height_ratios": [1, 2, 2]})

    ax = axes[0]
    ax.plot(t, trial.closure, color="tab:blue", label="closure")
    ax.step(t, trial.y, where="post", color="crimson", lw=2.0, ls="--", label="Y (slipping)", zorder=3)
    ax.set_ylim(-0.1, 1.15)
    ax.set_ylabel("label / closure")
    phase_ax = ax.twinx()
    phase_ax.step(t, trial.phase, where="post", color="0.5", lw=0.8, label="phase")
    phase_ax.set_yticks(range(len(PHASES)), PHASES, fontsize=7)
    phase_ax.set_ylim(-0.5, len(PHASES) - 0.5)
    handles = ax.get_legend_handles_labels()[0] + phase_ax.get_legend_handles_labels()[0]
    ax.legend(handles=handles, loc="upper left", fontsize=8, ncol=3)

    n_imu = trial.imu.shape[1]
    colours = [_colour(i, n_imu) for i in range(n_imu)]
    acc = np.linalg.norm(trial.imu[..., :3].astype(np.float64), axis=-1)
    gyro = np.linalg.norm(trial.imu[..., 3:].astype(np.float64), axis=-1)
    for i in range(n_imu):
        axes[1].plot(t, acc[:, i], color=colours[i], lw=0.8)
        axes[2].plot(t, gyro[:, i], color=colours[i], lw=0.8)
    axes[1].set_ylabel("|acceleration| (m/s$^2$)")
    axes[2].set_ylabel("|angular rate| (rad/s)")
    axes[2].set_xlabel("time (s)")

    events = [("lift start", meta["lift_time"], "tab:green", ":"),
              ("slip onset", meta["onset_time"], "tab:orange", "--"),
              ("drop", meta["drop_time"], "red", "-")]  # fmt: skip
    for k, ax in enumerate(axes):
        for name, when, colour, style in events:
            if when is not None:
                ax.axvline(when, color=colour, ls=style, lw=1.2, label=name if k == 1 else None)
    axes[1].legend(loc="upper left", fontsize=8)
    fig.suptitle(
        f"{dataset.attrs['protocol']} trial {trial.index}: {meta['object']}, {meta['grasp']} grasp, "
        f"scenario {meta['scenario']}, {meta['mass']:.2f} kg -> {meta['class3'] or meta['class2']} "
        f"({n_imu} IMUs, {dataset.attrs['imu_layout']})",
        fontsize=10,
    )
    out = pathlib.Path(out)
    with atomic_path(out) as tmp:
        fig.savefig(tmp, dpi=100)
    return out


def _colour(i: int, n: int):
    from matplotlib import colormaps

    return colormaps["viridis"](i / max(n - 1, 1))
