"""Contact detection from the fingertip IMUs of the glove (never from MuJoCo's contact list).

The chapter's robot approaches at constant velocity and constant orientation until the
fingertip IMUs feel the contact. In free motion a fingertip accelerometer reads a slowly
varying vector (gravity and the sensor's bias in its frame, drifting while the compliant
fingers settle) plus noise; a touch jolts it within a sample or two.
:class:`FingertipContactDetector` is a constant-false-alarm change detector on that:

1. **Guard** (``guard`` s): the samples right after the approach starts are skipped (the
   wrist accelerates to the approach speed and the compliant fingers swing).
2. **Baseline**: per fingertip, the mean ``m_k(t)`` of its previous ``baseline`` seconds of
   accelerometer samples; the deviation ``e_k(t) = |a_k(t) - m_k(t)|`` ignores the slow drift.
3. **Calibration** (``calibration`` s): the RMS ``s_k`` of ``e_k`` in free motion.
4. **Detection**: the first sample at which any fingertip's deviation exceeds
   ``max(k_sigma * s_k, floor)``. ``k_sigma = 6`` puts white noise's false alarms below
   1e-8 per sample (``e^2 / s^2`` is about chi-square with 3 degrees of freedom scaled to
   mean 1); ``floor`` (0.25 m/s^2, 2.5 % of g, 12 times the default accelerometer white
   noise) is the smallest jolt reported, for noise-free readings.

The baseline at the detection is kept (:attr:`FingertipContactDetector.mean`): the
contact profile is measured against it. The detector sees only what the glove reports (the
noisy ``sim.glove.reading``); its detection delay and false-detection rate against MuJoCo's
first hand contact are measured on the benchmark rollouts (``scripts/primitive_rollouts.py``
records both, ``scripts/primitive_results.py`` tabulates them in docs/primitives/RESULTS.md).

:func:`fingertip_imus` finds each finger's most distal IMU of a glove layout from the
hand's blueprint (no hand is named), and :func:`contact_profile` turns a window of
fingertip samples into the chapter's ``a(t) in R^5`` profile: signed, along each sensor's
``z`` axis, so that the chapter's covariation ``integral a^T alpha_i`` compares shapes (of
non-negative magnitudes it would rank the recorded profiles by their energy alone).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence

import mujoco
import numpy as np

DEFAULT_K_SIGMA = 6.0
DEFAULT_FLOOR = 0.25  # m/s^2


@dataclasses.dataclass(frozen=True)
class ContactDetectorSpec:
    """Timing (s) and thresholds of :class:`FingertipContactDetector`."""

    guard: float = 0.15
    baseline: float = 0.1
    calibration: float = 0.15
    k_sigma: float = DEFAULT_K_SIGMA
    floor: float = DEFAULT_FLOOR  # m/s^2

    def __post_init__(self) -> None:
        for name in ("guard", "baseline", "calibration", "k_sigma", "floor"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value) or value < 0:
                raise ValueError(f"ContactDetectorSpec.{name} must be a finite number >= 0, got {value!r}")
        for name in ("baseline", "calibration"):
            if getattr(self, name) <= 0:
                raise ValueError(f"ContactDetectorSpec.{name} must be > 0, got {getattr(self, name)!r}")

    @property
    def arming_time(self) -> float:
        """Seconds from the start of an approach until the detector can fire."""
        return self.guard + self.baseline + self.calibration


class FingertipContactDetector:
    """Online contact detector on the fingertip accelerometers (see the module doc).

    Args:
        n_tips: number of fingertips (rows of every sample).
        dt: sampling period (s).
        spec: guard, baseline and calibration windows, thresholds.
    """

    def __init__(self, n_tips: int, dt: float, spec: ContactDetectorSpec | None = None) -> None:
        self.spec = spec or ContactDetectorSpec()
        self.n_tips = n_tips
        self.guard_samples = round(self.spec.guard / dt)
        self.baseline_samples = max(1, round(self.spec.baseline / dt))
        self.calibration_samples = max(2, round(self.spec.calibration / dt))
        self.reset()

    def reset(self) -> None:
        """Start a new approach (the next sample is its first)."""
        self._count = 0
        self._recent: list[np.ndarray] = []
        self._calibration: list[np.ndarray] = []
        self.mean: np.ndarray | None = None  # the baseline (n_tips, 3) at the latest sample
        self.threshold: np.ndarray | None = None
        self.detected_at: int | None = None  # index of the detecting sample since reset
        self.deviation = np.zeros(self.n_tips)

    @property
    def armed(self) -> bool:
        return self.threshold is not None

    def update(self, accel: np.ndarray) -> bool:
        """Feed one sample (``(n_tips, 3)`` accelerations, m/s^2); True once contact is detected."""
        accel = np.asarray(accel, dtype=float)
        if accel.shape != (self.n_tips, 3):
            raise ValueError(f"expected fingertip accelerations of shape {(self.n_tips, 3)}, got {accel.shape}")
        index = self._count
        self._count += 1
        if self.detected_at is not None:
            return True
        if index < self.guard_samples:
            return False
        if len(self._recent) < self.baseline_samples:
            self._recent.append(accel)
            return False
        self.mean = np.mean(self._recent, axis=0)
        self.deviation = np.linalg.norm(accel - self.mean, axis=1)
        self._recent = self._recent[1:] + [accel]
        if self.threshold is None:
            self._calibration.append(self.deviation)
            if len(self._calibration) == self.calibration_samples:
                rms = np.sqrt(np.mean(np.square(self._calibration), axis=0))
                self.threshold = np.maximum(self.spec.k_sigma * rms, self.spec.floor)
            return False
        if (self.deviation > self.threshold).any():
            self.detected_at = index
            return True
        return False


def fingertip_imus(
    model: mujoco.MjModel, imu_sites: Sequence[str], finger_geoms: Mapping[str, Sequence[str]]
) -> tuple[int, ...]:
    """Index in the glove of each finger's most distal IMU, in ``finger_geoms`` order.

    A finger's IMUs are those on the bodies of its geoms (proximal to distal); the most
    distal one is on the body of the latest geom that carries one.

    Raises:
        ValueError: a finger carries no IMU of this layout.
    """
    site_body = [int(model.site(name).bodyid[0]) for name in imu_sites]
    tips = []
    for finger, geoms in finger_geoms.items():
        bodies = [int(model.geom(g).bodyid[0]) for g in geoms]
        carrying = [i for i, body in enumerate(site_body) if body in bodies]
        if not carrying:
            raise ValueError(f"finger {finger!r} carries no IMU of this glove layout")
        tips.append(max(carrying, key=lambda i: bodies.index(site_body[i])))
    return tuple(tips)


def contact_profile(window: np.ndarray, baseline: np.ndarray) -> np.ndarray:
    """The chapter's profile ``a(t) in R^5``: per sample and fingertip, the accelerometer's
    deviation from its free-motion baseline along the sensor's ``z`` axis (the phalanx's
    dorsal normal, along which a touch on the pad pushes): ``(T, n_tips, 3)`` samples and a
    ``(n_tips, 3)`` baseline -> ``(T, n_tips)``, m/s^2, signed."""
    return np.asarray(window, dtype=float)[:, :, 2] - np.asarray(baseline, dtype=float)[None, :, 2]
