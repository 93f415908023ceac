"""Seeded noise model for the simulated IMU glove.

Each of the glove's ``n_imu`` IMUs reports six channels per sample,
``[ax, ay, az, gx, gy, gz]``: proper acceleration in m/s^2 and angular rate in rad/s.
Samples arrive at a fixed period ``dt``. :class:`IMUNoiseModel` turns a clean
``(n_imu, 6)`` sample into what a MEMS IMU would report by applying, in this order:

1. **Scale error**: ``x * (1 + s)`` with ``s ~ N(0, scale_std)`` per IMU and axis,
   drawn once per episode.
2. **Bias**: ``+ b`` where ``b`` starts at ``N(0, bias_std)`` per IMU and axis (drawn
   once per episode) and then follows a random walk whose increment per sample is
   ``N(0, bias_walk_std * sqrt(dt))``. The walk advances before the sample is biased,
   so each call to :meth:`IMUNoiseModel.apply` uses a freshly advanced bias.
3. **White noise**: ``+ N(0, white_std)`` per sample and channel.
4. **Saturation**: clip to ``[-range, range]``.
5. **Quantisation**: ``np.round(x / res) * res`` with ``res = 2 * range / 2**adc_bits``.

Accelerometer and gyroscope channels have separate parameters. Every effect has its own
switch in :class:`IMUNoiseSpec`; with all of them off the output equals the input
exactly. All randomness comes from the generator passed to :meth:`IMUNoiseModel.reset`
(the environment's ``np_random``), so equal seeds give bit-identical outputs.
"""

from __future__ import annotations

import dataclasses
import math
import numbers

import numpy as np

_STD_FIELDS = (
    "accel_white_std",
    "gyro_white_std",
    "accel_bias_std",
    "gyro_bias_std",
    "accel_bias_walk_std",
    "gyro_bias_walk_std",
    "accel_scale_std",
    "gyro_scale_std",
)
_RANGE_FIELDS = ("accel_range", "gyro_range")
_FLAG_FIELDS = ("white", "bias", "bias_walk", "scale", "saturation", "quantisation")
_ADC_BITS_LIMITS = (2, 32)


def _is_real(value: object) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


@dataclasses.dataclass(frozen=True)
class IMUNoiseSpec:
    """Noise parameters of one glove IMU; defaults match an MPU-9250 / ICM-20948 at 70 Hz.

    Attributes:
        accel_white_std: accelerometer white noise per sample, m/s^2.
        gyro_white_std: gyroscope white noise per sample, rad/s.
        accel_bias_std: accelerometer bias drawn per episode, m/s^2.
        gyro_bias_std: gyroscope bias drawn per episode, rad/s.
        accel_bias_walk_std: accelerometer bias random walk, m/s^2 per sqrt(s).
        gyro_bias_walk_std: gyroscope bias random walk, rad/s per sqrt(s).
        accel_scale_std: relative accelerometer scale error drawn per episode.
        gyro_scale_std: relative gyroscope scale error drawn per episode.
        accel_range: accelerometer full scale (+-), m/s^2.
        gyro_range: gyroscope full scale (+-), rad/s.
        adc_bits: ADC word length; sets the quantisation resolution.
        white: enable white noise.
        bias: enable the per-episode constant bias.
        bias_walk: enable the bias random walk.
        scale: enable the scale error.
        saturation: enable clipping to the full scale.
        quantisation: enable rounding to the ADC resolution.
    """

    accel_white_std: float = 0.02
    gyro_white_std: float = 1.0e-3
    accel_bias_std: float = 0.05
    gyro_bias_std: float = 2.0e-3
    accel_bias_walk_std: float = 1.0e-3
    gyro_bias_walk_std: float = 5.0e-5
    accel_scale_std: float = 0.01
    gyro_scale_std: float = 0.01
    accel_range: float = 16 * 9.80665
    gyro_range: float = float(np.deg2rad(2000.0))
    adc_bits: int = 16
    white: bool = True
    bias: bool = True
    bias_walk: bool = True
    scale: bool = True
    saturation: bool = True
    quantisation: bool = True

    def __post_init__(self) -> None:
        for name in _STD_FIELDS:
            value = getattr(self, name)
            if not _is_real(value) or not math.isfinite(value) or value < 0:
                raise ValueError(f"IMUNoiseSpec.{name} must be finite and >= 0, got {value!r}")
        for name in _RANGE_FIELDS:
            value = getattr(self, name)
            if not _is_real(value) or not math.isfinite(value) or value <= 0:
                raise ValueError(f"IMUNoiseSpec.{name} must be finite and > 0, got {value!r}")
        low, high = _ADC_BITS_LIMITS
        bits = self.adc_bits
        if (
            not isinstance(bits, numbers.Integral)
            or isinstance(bits, (bool, np.bool_))
            or not low <= bits <= high
        ):
            raise ValueError(
                f"IMUNoiseSpec.adc_bits must be an integer in [{low}, {high}], got {bits!r}"
            )
        for name in _FLAG_FIELDS:
            value = getattr(self, name)
            if not isinstance(value, (bool, np.bool_)):
                raise ValueError(f"IMUNoiseSpec.{name} must be a bool, got {value!r}")

    def replace(self, **changes: object) -> IMUNoiseSpec:
        """Returns a copy with some fields changed (validated like the constructor).

        Raises:
            ValueError: a name in ``changes`` is not a field, or a new value is invalid.
        """
        valid = [field.name for field in dataclasses.fields(self)]
        unknown = sorted(set(changes) - set(valid))
        if unknown:
            raise ValueError(f"unknown IMUNoiseSpec field(s) {unknown}; valid fields: {valid}")
        return dataclasses.replace(self, **changes)

    @classmethod
    def off(cls) -> IMUNoiseSpec:
        """Returns a spec with every effect disabled: the model becomes the identity."""
        return cls(**{name: False for name in _FLAG_FIELDS})

    @property
    def accel_resolution(self) -> float:
        """Accelerometer quantisation step, m/s^2."""
        return 2.0 * self.accel_range / 2**self.adc_bits

    @property
    def gyro_resolution(self) -> float:
        """Gyroscope quantisation step, rad/s."""
        return 2.0 * self.gyro_range / 2**self.adc_bits


def _per_channel(accel: float, gyro: float) -> np.ndarray:
    """A (6,) array holding ``accel`` for the three accel and ``gyro`` for the gyro channels."""
    return np.array([accel] * 3 + [gyro] * 3, dtype=np.float64)


class IMUNoiseModel:
    """Applies :class:`IMUNoiseSpec` noise to the samples of ``n_imu`` IMUs.

    Call :meth:`reset` at the start of every episode, then :meth:`apply` once per sample.

    Attributes:
        spec: the noise parameters.
        n_imu: number of IMUs in a sample.
        dt: sample period in seconds.
    """

    def __init__(self, spec: IMUNoiseSpec, n_imu: int, dt: float = 1.0 / 70.0):
        """Builds the model.

        Args:
            spec: noise parameters.
            n_imu: number of IMUs, >= 1.
            dt: sample period in seconds, > 0.

        Raises:
            TypeError: ``spec`` is not an :class:`IMUNoiseSpec`.
            ValueError: ``n_imu`` or ``dt`` is invalid.
        """
        if not isinstance(spec, IMUNoiseSpec):
            raise TypeError(f"spec must be an IMUNoiseSpec, got {type(spec).__name__}")
        if not isinstance(n_imu, numbers.Integral) or isinstance(n_imu, bool) or n_imu < 1:
            raise ValueError(f"n_imu must be an integer >= 1, got {n_imu!r}")
        if not _is_real(dt) or not math.isfinite(dt) or dt <= 0:
            raise ValueError(f"dt must be finite and > 0, got {dt!r}")
        self.spec = spec
        self.n_imu = int(n_imu)
        self.dt = float(dt)
        self._shape = (self.n_imu, 6)
        self._scale_std = _per_channel(spec.accel_scale_std, spec.gyro_scale_std)
        self._bias_std = _per_channel(spec.accel_bias_std, spec.gyro_bias_std)
        # the per-sample constants at the sample's shape (same values, no broadcasting per call)
        full = lambda row: np.tile(row, (self.n_imu, 1))  # noqa: E731
        self._walk_step_std = full(
            _per_channel(spec.accel_bias_walk_std, spec.gyro_bias_walk_std) * math.sqrt(self.dt)
        )
        self._white_std = full(_per_channel(spec.accel_white_std, spec.gyro_white_std))
        self._upper = full(_per_channel(spec.accel_range, spec.gyro_range))
        self._lower = -self._upper
        self._resolution = full(_per_channel(spec.accel_resolution, spec.gyro_resolution))
        self._draws_shape = (int(spec.bias_walk) + int(spec.white), *self._shape)
        self._rng: np.random.Generator | None = None
        self._gain = np.ones(self._shape)
        self._bias = np.zeros(self._shape)

    def reset(self, rng: np.random.Generator) -> None:
        """Draws the per-episode scale error and bias from ``rng`` and restarts the walk.

        Args:
            rng: the environment's ``np_random``; kept and used by :meth:`apply`.

        Raises:
            TypeError: ``rng`` is not a ``np.random.Generator``.
        """
        if not isinstance(rng, np.random.Generator):
            raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
        self._rng = rng
        self._gain = np.ones(self._shape)
        if self.spec.scale:
            self._gain += self._scale_std * rng.standard_normal(self._shape)
        self._bias = np.zeros(self._shape)
        if self.spec.bias:
            self._bias += self._bias_std * rng.standard_normal(self._shape)

    def apply(self, clean: np.ndarray) -> np.ndarray:
        """Returns the noisy version of one sample and advances the bias random walk.

        Args:
            clean: ``(n_imu, 6)`` true readings ``[ax, ay, az, gx, gy, gz]`` per IMU.

        Returns:
            A new ``(n_imu, 6)`` float64 array.

        Raises:
            ValueError: ``clean`` has the wrong shape, or :meth:`reset` was never called.
        """
        clean = np.asarray(clean, dtype=np.float64)
        if clean.shape != self._shape:
            raise ValueError(
                f"clean must have shape {self._shape} ([ax, ay, az, gx, gy, gz] per IMU), "
                f"got {clean.shape}"
            )
        rng = self._require_rng()
        spec = self.spec
        x = clean * self._gain if spec.scale else clean.copy()
        # the walk's and the white noise's draws in one call: the same numbers, in the same
        # order, as one call each
        draws = rng.standard_normal(self._draws_shape) if self._draws_shape[0] else None
        if spec.bias_walk:
            self._bias += self._walk_step_std * draws[0]
        if spec.bias or spec.bias_walk:
            x += self._bias
        if spec.white:
            x += self._white_std * draws[-1]
        if spec.saturation:
            np.minimum(x, self._upper, out=x)
            np.maximum(x, self._lower, out=x)
        if spec.quantisation:
            np.divide(x, self._resolution, out=x)
            np.rint(x, out=x)  # same as np.round(x), without its dispatch overhead
            x *= self._resolution
        return x

    @property
    def bias(self) -> np.ndarray:
        """Copy of the ``(n_imu, 6)`` bias used by the latest :meth:`apply` (after reset: the
        drawn per-episode bias).

        Raises:
            ValueError: :meth:`reset` was never called.
        """
        self._require_rng()
        return self._bias.copy()

    def _require_rng(self) -> np.random.Generator:
        if self._rng is None:
            raise ValueError("IMUNoiseModel.reset(rng) must be called before apply() or bias")
        return self._rng
