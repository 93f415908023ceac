"""IMU glove: layouts, sampling at 70 Hz and the observation window.

Each IMU is a MuJoCo accelerometer + gyroscope pair on a site rigidly attached to one
phalanx (or the palm). MuJoCo's accelerometer reports proper acceleration (gravity
included) in the site frame and its gyroscope the angular velocity in the site frame, both
in SI units. The glove reads them once per control step, i.e. every ``1/70`` s exactly: the
physics timestep is ``1 / (70 * n_substeps)``, so sample ``k`` describes the state at
``k / 70 - timestep`` seconds (sensors are evaluated before the last integration of
``mj_step``); the timestamps are exact whatever ``n_substeps``.

Noise (``IMUNoiseModel``) is applied on top of the noise-free readings, which stay
available for labels and debugging.
"""

from __future__ import annotations

import mujoco
import numpy as np

from softgrasp_gym.sensors.noise import IMUNoiseModel, IMUNoiseSpec

#: Glove layouts of the papers -> number of IMUs (each IMU gives 6 signals).
LAYOUTS: dict[str, int] = {
    "arapi16": 16,  # back of the palm + 3 per finger (Arapi et al. 2020)
    "averta17": 17,  # dorsum + 4 thumb + 3 per long finger (Averta et al. 2021)
    "arapi13": 13,  # Arapi's rule on a four-finger hand: back of the palm + 3 per finger (choi4)
}
CHANNELS = ("ax", "ay", "az", "gx", "gy", "gz")


def check_layout(name: str) -> int:
    """Number of IMUs of a layout; ValueError for an unknown name."""
    if name not in LAYOUTS:
        raise ValueError(f"unknown imu_layout {name!r}; expected one of {sorted(LAYOUTS)}")
    return LAYOUTS[name]


class IMUGlove:
    """Reads a glove's IMUs from ``MjData`` and keeps the recent window of samples.

    Args:
        model: compiled model whose sensors are, in order, accelerometer and gyroscope of
            each site in ``sites``.
        sites: IMU site names of the layout.
        noise: noise configuration, or ``None`` for noise-free readings.
        window: number of samples in the observation window.
        dt: sampling period (s).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        sites: tuple[str, ...],
        noise: IMUNoiseSpec | None,
        window: int,
        dt: float,
    ) -> None:
        if window < 1:
            raise ValueError(f"imu_window must be >= 1, got {window}")
        self.n_imu = len(sites)
        first = model.sensor(f"{sites[0]}_acc")
        self._start = int(first.adr[0])
        self._stop = self._start + 6 * self.n_imu
        for i, site in enumerate(sites):
            for j, kind in enumerate(("acc", "gyro")):
                adr = int(model.sensor(f"{site}_{kind}").adr[0])
                if adr != self._start + 6 * i + 3 * j:
                    raise ValueError(f"IMU sensors of {site!r} are not laid out contiguously")
        self.window = window
        self.dt = dt
        self._noise = IMUNoiseModel(noise, self.n_imu, dt) if noise is not None else None
        # every sample is written twice, at head and head + window, so that the window in
        # chronological order is always the contiguous slice [head, head + window)
        self._buffer = np.zeros((2 * window, self.n_imu, 6), dtype=np.float32)
        self._head = 0
        self.clean = np.zeros((self.n_imu, 6))
        self.reading = np.zeros((self.n_imu, 6))

    def reset(self, data: mujoco.MjData, rng: np.random.Generator) -> None:
        """Start an episode: draw per-episode noise, fill the window with the first sample."""
        if self._noise is not None:
            self._noise.reset(rng)
        self.sample(data)
        self._buffer[:] = self._buffer[self._head - 1]
        self._head = 0

    def sample(self, data: mujoco.MjData) -> None:
        """Record one sample from the sensors evaluated by the last ``mj_step``."""
        self.clean = data.sensordata[self._start : self._stop].reshape(self.n_imu, 6).copy()
        self.reading = self._noise.apply(self.clean) if self._noise is not None else self.clean
        self._buffer[self._head] = self.reading
        self._buffer[self._head + self.window] = self.reading
        self._head = (self._head + 1) % self.window

    def observation(self) -> np.ndarray:
        """The window, oldest sample first: float32 ``(window, n_imu, 6)``."""
        return self._buffer[self._head : self._head + self.window].copy()
