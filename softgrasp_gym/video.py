"""Videos of one episode (``softgrasp render --video``), the glove signals optionally beside them.

The env renders its ``front`` camera (320 x 240) every ``70 / fps`` steps, the reset state
included, so an episode of ``S`` steps gives ``1 + S // (70 / fps)`` frames. With
``imu_panel`` a 320 x 240 panel is drawn to the right of each frame: the magnitude of
every IMU's acceleration and angular rate over the last 3 s, as the policy observed them
(noise included), with the time and label phase. MP4 (and the other ``ffmpeg``
containers) are written by ``imageio-ffmpeg`` (the ``video`` extra: H.264, yuv420p, 35 fps by
default), GIF by Pillow (frames of whole 1/100 s: 10 fps by default). The file is written
atomically (:mod:`softgrasp_gym.io`).
"""

from __future__ import annotations

import dataclasses
import os
import pathlib
import time
from typing import Any

import gymnasium as gym
import numpy as np

from softgrasp_gym.io import atomic_path, check_writable

GRASP_LIFT = "softgrasp/GraspLift-v0"
#: env steps per second (one IMU sample per step)
RATE = 70
#: frame rates that sample the 70 Hz steps evenly
FPS_CHOICES = tuple(f for f in range(1, RATE + 1) if RATE % f == 0)
#: GIF frames last whole 1/100 s, and viewers slow down frames under 2/100 s
GIF_FPS_CHOICES = tuple(f for f in FPS_CHOICES if 100 % f == 0 and f <= 50)
DEFAULT_FPS = {"gif": 10, "ffmpeg": 35}
FFMPEG_SUFFIXES = frozenset({".mp4", ".mkv", ".webm", ".mov", ".avi"})
VIDEO_SUFFIXES = FFMPEG_SUFFIXES | {".gif"}
PANEL_SECONDS = 3.0


@dataclasses.dataclass
class VideoReport:
    """What :func:`record_episode` wrote."""

    path: pathlib.Path
    frames: int
    steps: int
    width: int
    height: int
    fps: int
    wall_s: float
    success: bool


def check_video_path(path: str | os.PathLike) -> pathlib.Path:
    """``path`` if a video can be written there (suffix, folder, writer installed)."""
    path = check_writable(path, suffixes=VIDEO_SUFFIXES)
    if path.suffix.lower() in FFMPEG_SUFFIXES:
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError:
            raise ValueError(
                f"writing {path.suffix} needs the video extra (pip install 'softgrasp-gym[video]'); "
                ".gif needs nothing more"
            ) from None
    return path


class IMUPanel:
    """The glove's signals as an image: |acceleration| and |angular rate| of every IMU over
    the last :data:`PANEL_SECONDS`, redrawn on demand."""

    def __init__(self, n_imu: int, height: int, width: int, rate: float = RATE, dpi: int = 80) -> None:
        from matplotlib import colormaps
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.n = int(round(PANEL_SECONDS * rate))
        self.rate = rate
        self.fig = Figure(figsize=(width / dpi, height / dpi), dpi=dpi)
        self.canvas = FigureCanvasAgg(self.fig)
        self.axes = self.fig.subplots(2, 1, sharex=True)
        self.fig.subplots_adjust(left=0.17, right=0.97, top=0.9, bottom=0.14, hspace=0.15)
        self.data = np.full((2, self.n, n_imu), np.nan)
        x = (np.arange(self.n) - self.n + 1) / rate
        colours = [colormaps["viridis"](i / max(n_imu - 1, 1)) for i in range(n_imu)]
        self.lines = [[ax.plot(x, self.data[k], lw=0.7)[i] for i in range(n_imu)] for k, ax in enumerate(self.axes)]
        for k, ax in enumerate(self.axes):
            for line, colour in zip(self.lines[k], colours):
                line.set_color(colour)
            ax.set_xlim(x[0], 0.0)
            ax.tick_params(labelsize=6)
        self.floors = (20.0, 2.0)  # smallest y ranges; they grow with the window's peaks
        self.axes[0].set_ylabel("|acc| m/s$^2$", fontsize=7)
        self.axes[1].set_ylabel("|gyro| rad/s", fontsize=7)
        self.axes[1].set_xlabel("s before now", fontsize=7)
        self.title = self.fig.suptitle("", fontsize=8)

    def push(self, sample: np.ndarray) -> None:
        """Append one ``(n_imu, 6)`` sample."""
        self.data = np.roll(self.data, -1, axis=1)
        self.data[0, -1] = np.linalg.norm(sample[:, :3], axis=1)
        self.data[1, -1] = np.linalg.norm(sample[:, 3:], axis=1)

    def draw(self, title: str) -> np.ndarray:
        """The panel as an ``(height, width, 3)`` uint8 image."""
        for k, ax in enumerate(self.axes):
            peak = np.nanmax(self.data[k]) if np.isfinite(self.data[k]).any() else 0.0
            ax.set_ylim(0.0, max(self.floors[k], 1.1 * float(peak)))
            for i, line in enumerate(self.lines[k]):
                line.set_ydata(self.data[k, :, i])
        self.title.set_text(title)
        self.canvas.draw()
        return np.asarray(self.canvas.buffer_rgba())[..., :3].copy()


class _Writer:
    """Frames to an ffmpeg container (imageio-ffmpeg) or a GIF (Pillow)."""

    def __init__(self, path: pathlib.Path, width: int, height: int, fps: int) -> None:
        self.path, self.width, self.height, self.fps, self.frames = path, width, height, fps, 0
        if path.suffix.lower() == ".gif":
            self._images: list = []
            self._ffmpeg = None
        else:
            import imageio_ffmpeg

            self._ffmpeg = imageio_ffmpeg.write_frames(
                str(path), (width, height), fps=fps, codec="libx264", quality=7,
                macro_block_size=2, ffmpeg_log_level="error",
            )  # fmt: skip
            self._ffmpeg.send(None)

    def write(self, frame: np.ndarray) -> None:
        if self._ffmpeg is not None:
            self._ffmpeg.send(np.ascontiguousarray(frame))
        else:
            from PIL import Image

            self._images.append(Image.fromarray(frame))
        self.frames += 1

    def close(self) -> None:
        if self._ffmpeg is not None:
            self._ffmpeg.close()
        elif self._images:
            first, *rest = self._images
            first.save(self.path, format="GIF", save_all=True, append_images=rest,
                       duration=round(1000 / self.fps), loop=0)  # fmt: skip


def record_episode(
    path: str | os.PathLike,
    policy: str = "scripted",
    env_id: str = GRASP_LIFT,
    *,
    env_options: dict[str, Any] | None = None,
    seed: int = 0,
    fps: int | None = None,
    imu_panel: bool = False,
    max_steps: int | None = None,
    predictor: str | None = None,
    trust_pickle: bool = False,
) -> VideoReport:
    """Play one seeded episode and write it as a video.

    Args:
        path: ``.mp4`` (or ``.mkv``, ``.webm``, ``.mov``, ``.avi``; the ``video`` extra) or ``.gif``.
        policy: ``"scripted"`` (the papers' grasp, GraspLift-v0 only: the ``grasp``
            option, by default the grasp the papers use for the ``objects`` option, which
            is then one object) or anything ``softgrasp evaluate --policy`` takes.
        env_id, env_options: the env and its ``gym.make`` options.
        seed: the episode's reset seed.
        fps: one of :data:`FPS_CHOICES` (a frame every ``70 / fps`` steps), of
            :data:`GIF_FPS_CHOICES` for a GIF; default 35, 10 for a GIF.
        imu_panel: draw the glove signals beside each frame.
        max_steps: stop after this many steps (default: the episode's end).
        predictor: the predictor of ``predictor_trigger``.
        trust_pickle: allow an SB3 ``.zip`` policy (loading it unpickles code; refused otherwise).

    Raises:
        ValueError: a bad argument or an output that cannot be written (checked before
            the episode runs).
    """
    path = check_video_path(path)
    gif = path.suffix.lower() == ".gif"
    fps = DEFAULT_FPS["gif" if gif else "ffmpeg"] if fps is None else fps
    if fps not in FPS_CHOICES:
        raise ValueError(f"fps must divide the 70 Hz step rate, one of {FPS_CHOICES}; got {fps!r}")
    if gif and fps not in GIF_FPS_CHOICES:
        raise ValueError(f"a GIF frame lasts a whole number of 1/100 s, 2 at least: fps must be one of "
                         f"{GIF_FPS_CHOICES}, got {fps}")
    if max_steps is not None and max_steps < 1:
        raise ValueError(f"max_steps must be a positive integer, got {max_steps!r}")
    options = dict(env_options or {})
    loaded = None
    if policy == "scripted":
        if env_id != GRASP_LIFT:
            raise ValueError(f"the scripted policy plays {GRASP_LIFT} only, not {env_id!r}")
        if "grasp" not in options:
            from softgrasp_gym.controllers.scripted import grasp_for
            from softgrasp_gym.models.objects import OBJECTS

            if options.get("objects") not in OBJECTS:
                raise ValueError("the scripted policy needs the grasp option, or one object (objects=NAME) "
                                 f"whose grasp it takes; got objects={options.get('objects')!r}")
            options["grasp"] = grasp_for(options["objects"])
    else:
        from softgrasp_gym.agents.evaluation import load_policy

        loaded = load_policy(policy, env_id, options, seed, predictor, trust_pickle=trust_pickle)
    env = gym.make(env_id, render_mode="rgb_array", **options)
    if loaded is not None:
        env = loaded.setup.wrap(env)
    start = time.perf_counter()
    try:
        obs, info = env.reset(seed=seed)
        if loaded is None:
            from softgrasp_gym.controllers.scripted import ScriptedGrasp

            act = ScriptedGrasp(options["grasp"], env.unwrapped.dt)
        else:
            act = _Predictor(loaded.policy)
        report = _play(path, env, act, obs, info, fps, imu_panel, max_steps)
    finally:
        env.close()
    report.wall_s = time.perf_counter() - start
    return report


class _Predictor:
    """An SB3-style ``predict`` policy as a function of one observation (a recurrent
    policy's state carried from step to step)."""

    def __init__(self, policy) -> None:
        self.policy, self.first, self.state = policy, True, None

    def __call__(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        batch = {key: value[None] for key, value in obs.items()}
        action, self.state = self.policy.predict(batch, self.state, np.array([self.first]), deterministic=True)
        self.first = False
        return action[0]


def _play(path, env, act, obs, info, fps, imu_panel, max_steps) -> VideoReport:
    stride = RATE // fps
    steps, done, writer, panel = 0, False, None, None
    with atomic_path(path) as tmp:
        try:
            while True:
                if imu_panel and panel is None:
                    height, width = env.render().shape[:2]
                    panel = IMUPanel(obs["imu"].shape[-2], height, width)
                if panel is not None:
                    panel.push(obs["imu"][-1])
                if steps % stride == 0:
                    frame = env.render()
                    if panel is not None:
                        phase = info.get("labels", {}).get("phase", "")
                        frame = np.concatenate([frame, panel.draw(f"t = {info['time']:.2f} s  {phase}")], axis=1)
                    if writer is None:
                        writer = _Writer(tmp, frame.shape[1], frame.shape[0], fps)
                    writer.write(frame)
                if done or steps == max_steps:
                    break
                obs, _, terminated, truncated, info = env.step(act(obs))
                steps += 1
                done = terminated or truncated
        finally:
            if writer is not None:
                writer.close()
    return VideoReport(path, writer.frames, steps, writer.width, writer.height, fps, 0.0,
                       bool(info.get("is_success", False)))  # fmt: skip


__all__ = ["DEFAULT_FPS", "FPS_CHOICES", "GIF_FPS_CHOICES", "IMUPanel", "VIDEO_SUFFIXES", "VideoReport", "check_video_path", "record_episode"]
