"""Slip vibration: the texture / stick-slip excitation that a sliding object puts into the hand.

When a grasped object slides over the compliant fingers, the asperities of its surface push
the pads apart and the friction force fluctuates (stick-slip). The phalanges, light and
elastically mounted, vibrate and the glove's IMUs record it. :class:`SlipVibration` adds
that excitation to a :class:`~softgrasp_gym.sim.GraspSimulation` as a
:class:`~softgrasp_gym.sim.Perturbation`: ``apply(sim)`` is called once per control
period (1/70 s), after the applied forces were cleared and before the period's substeps.

Model
-----
For every active contact ``i`` between an object geom and a hand geom, from the state of the
last physics substep (``data.contact``, ``efc_force``, ``efc_vel``, all of one forward pass),
with contact frame rows ``n_i`` (normal, from geom1 to geom2), ``t1_i``, ``t2_i`` and contact
point ``p_i``:

* normal force ``f_i``: the contact-frame normal component that ``mj_contactForce`` returns
  (for elliptic cones that is ``efc_force[efc_address]``, read vectorised),
* slip velocity ``u_i``: the velocity of geom2's body relative to geom1's body at ``p_i``,
  projected on the tangent plane, ``u_i = (u_t1, u_t2)`` in ``(t1_i, t2_i)``. For elliptic
  cones these are the contact's tangential rows of ``efc_vel = J qvel`` (the contact Jacobian
  is the difference of both bodies' point Jacobians, rotated into the contact frame);
  otherwise they are computed from ``cvel``: ``v_b(p) = v_b + w_b x (p - c_b)`` for both
  bodies (``c_b`` the subtree centre of mass ``cvel`` refers to), ``u = v_2(p) - v_1(p)``.
  Slip speed ``s_i = |u_i|``,
* slip factor, zero while the contact sticks, continuous at the threshold, saturating:
  ``phi_i = e_i / (e_i + v0)`` with ``e_i = max(s_i - v_stick, 0)``,
* rms amplitude ``A_i = G * R_surface * f_i * phi_i`` (N), ``R_surface`` the roughness factor
  of the touched object's surface (``OBJECTS[kind].surface``; the pads are one material),
* force on geom2's body at ``p_i``, and its opposite on geom1's body at the same point:

      F_i = A_i * xi_n[b_i](k) * n_i  -  k_t * A_i * xi_t[b_i](k) * (u_i / s_i)

  The normal term is the classic texture force (asperities push the surfaces apart when
  ``xi_n > 0``, press them together when ``< 0``); the tangential term is a stick-slip
  fluctuation of the friction force along the slip direction, ``k_t = tangential_ratio``
  (0 disables it). A contact that sticks (``s_i <= v_stick``) gets exactly zero.

``xi_n[b](k)``, ``xi_t[b](k)`` are two independent unit-variance band-limited Gaussian
processes per hand body ``b`` (the phalanx or palm of the contact; contacts on one body share
them), one sample per control period ``k`` held for the period (zero-order hold, the IMU
samples once per period). Each is white noise ``w(k) ~ N(0, 1)`` through a second-order
Butterworth band-pass designed at the control rate ``fs = 1 / control_dt`` by the bilinear
transform with pre-warped -3 dB edges ``band = (f_lo, f_hi)``:

      H(s) = B s / (s^2 + B s + w0^2),   w_lo,hi = 2 fs tan(pi f_lo,hi / fs),
      B = w_hi - w_lo,   w0^2 = w_lo w_hi,   s = 2 fs (1 - z^-1) / (1 + z^-1),

scaled to unit output variance and clipped to ``+-clip_sigma``. At 70 Hz the default band
(10, 32) Hz puts 92 % of the power above 10 Hz, peaking near 25 Hz; the bilinear zero at
Nyquist removes 35 Hz. The filter runs as its impulse response (truncated below 1e-9 of its
peak) on blocks of :data:`BLOCK` periods, for every hand body whether touching or not, with
white noise as past input, so the process is stationary from the first period of an episode
and smooth across periods.

The forces go into ``data.xfrc_applied`` as a wrench at each body's centre of mass (force
``F`` and torque ``(p - xipos_b) x F``), which is exactly what ``mj_applyFT(F, 0, p, b)`` adds
(MuJoCo converts ``xfrc_applied`` with ``mj_applyFT`` at every substep); the pair on the two
bodies sums to zero force and zero moment. This replaces one ``mj_applyFT`` call per contact
and body with a few vectorised operations (about 50 us per call with 7 contacts).

Defaults: ``G = 0.12`` (rms force per newton of normal force at full slip factor and
roughness 1), roughness ``{"rough": 1.0, "smooth": 0.25}`` (a rough surface excites 4 times
the force, 16 times the power), ``v_stick = 2 mm/s``, ``v0 = 10 mm/s`` (at 20 mm/s,
``phi = 0.64``), ``band = (10, 32) Hz``, ``k_t = 0.5``, ``clip_sigma = 3``.
:meth:`SlipVibrationSpec.randomize` draws per-episode variations: gain, saturation speed and
tangential ratio each times ``U(1 - r, 1 + r)`` with ``r = 0.3``, each roughness factor times
``U(0.8, 1.2)`` (:data:`RANDOMIZATION`); the stick speed and band stay.

All randomness comes from the generator given to :meth:`SlipVibration.reset` (the env's
``np_random``): one draw from it seeds a private generator, so the number of forces drawn in
an episode never shifts the env's own stream by more than that one draw.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Iterator, Mapping
from types import MappingProxyType
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from softgrasp_gym.models.objects import OBJECTS, SURFACE_FRICTION
from softgrasp_gym.models.scene import IMU_RATE_HZ

if TYPE_CHECKING:  # pragma: no cover
    from softgrasp_gym.sim import GraspSimulation

__all__ = [
    "BLOCK",
    "RANDOMIZATION",
    "FrozenMapping",
    "SlipVibration",
    "SlipVibrationSpec",
    "bandpass_coefficients",
    "bandpass_impulse_response",
]

#: Relative half-width of the uniform factor drawn by :meth:`SlipVibrationSpec.randomize`.
RANDOMIZATION: Mapping[str, float] = MappingProxyType(
    {"gain": 0.3, "saturation_speed": 0.3, "tangential_ratio": 0.3, "roughness": 0.2}
)


def _finite(name: str, value: float, *, positive: bool = False) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(value) or value < 0 or (positive and value == 0):
        kind = "positive" if positive else "non-negative"
        raise ValueError(f"{name} must be finite and {kind}, got {value!r}")
    return value


class FrozenMapping(Mapping):
    """A read-only, hashable, picklable ``str -> float`` mapping (the spec's roughness)."""

    __slots__ = ("_data",)

    def __init__(self, data: Mapping[str, float]) -> None:
        object.__setattr__(self, "_data", dict(data))

    def __getitem__(self, key: str) -> float:
        return self._data[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def __hash__(self) -> int:
        return hash(frozenset(self._data.items()))

    def __setattr__(self, name, value):
        raise AttributeError("FrozenMapping is read-only")

    def __getstate__(self):
        return self._data

    def __setstate__(self, state) -> None:
        object.__setattr__(self, "_data", dict(state))

    def __repr__(self) -> str:
        return repr(self._data)


@dataclasses.dataclass(frozen=True)
class SlipVibrationSpec:
    """Parameters of the slip vibration (SI units; see the module docstring for the model).

    Attributes:
        gain: ``G``, rms force per newton of contact normal force at full slip factor and
            roughness 1.
        roughness: surface name -> roughness factor ``R``; must cover every surface of
            :data:`softgrasp_gym.models.objects.SURFACE_FRICTION`.
        stick_speed: ``v_stick`` (m/s), slip speed below which a contact sticks: no force.
        saturation_speed: ``v0`` (m/s), speed above the threshold at which the slip factor
            reaches one half.
        band: ``(f_lo, f_hi)`` (Hz), -3 dB edges of the excitation's band-pass; ``f_hi``
            must stay below the control rate's Nyquist frequency (35 Hz at 70 Hz).
        tangential_ratio: ``k_t``, tangential (stick-slip) over normal (texture) amplitude.
        clip_sigma: the unit-variance processes are clipped to ``+-clip_sigma``.
    """

    gain: float = 0.12
    roughness: Mapping[str, float] = dataclasses.field(
        default_factory=lambda: {"rough": 1.0, "smooth": 0.25}
    )
    stick_speed: float = 0.002
    saturation_speed: float = 0.010
    band: tuple[float, float] = (10.0, 32.0)
    tangential_ratio: float = 0.5
    clip_sigma: float = 3.0

    def __post_init__(self) -> None:
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        set_("gain", _finite("gain", self.gain))
        if not isinstance(self.roughness, Mapping):
            raise ValueError(f"roughness must be a mapping surface -> factor, got {self.roughness!r}")
        missing = sorted(set(SURFACE_FRICTION) - set(self.roughness))
        if missing:
            raise ValueError(f"roughness lacks surface(s) {missing}; it needs {sorted(SURFACE_FRICTION)}")
        set_(
            "roughness",
            FrozenMapping({str(k): _finite(f"roughness[{k!r}]", v) for k, v in self.roughness.items()}),
        )
        set_("stick_speed", _finite("stick_speed", self.stick_speed))
        set_("saturation_speed", _finite("saturation_speed", self.saturation_speed, positive=True))
        try:
            lo, hi = (float(v) for v in self.band)
        except (TypeError, ValueError):
            raise ValueError(f"band must be a pair (f_lo, f_hi) in Hz, got {self.band!r}") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo < hi < 0.5 * IMU_RATE_HZ):
            raise ValueError(
                f"band must satisfy 0 < f_lo < f_hi < {0.5 * IMU_RATE_HZ:g} Hz (Nyquist of the "
                f"{IMU_RATE_HZ:g} Hz control rate), got {self.band!r}"
            )
        set_("band", (lo, hi))
        set_("tangential_ratio", _finite("tangential_ratio", self.tangential_ratio))
        set_("clip_sigma", _finite("clip_sigma", self.clip_sigma, positive=True))

    def randomize(self, rng: np.random.Generator) -> SlipVibrationSpec:
        """A per-episode variation within :data:`RANDOMIZATION` (always the same draws)."""
        r = RANDOMIZATION
        f = rng.uniform(-1.0, 1.0, size=3)
        surfaces = sorted(self.roughness)
        g = rng.uniform(-1.0, 1.0, size=len(surfaces))
        return dataclasses.replace(
            self,
            gain=self.gain * (1.0 + r["gain"] * f[0]),
            saturation_speed=self.saturation_speed * (1.0 + r["saturation_speed"] * f[1]),
            tangential_ratio=self.tangential_ratio * (1.0 + r["tangential_ratio"] * f[2]),
            roughness={
                s: self.roughness[s] * (1.0 + r["roughness"] * gs) for s, gs in zip(surfaces, g)
            },
        )

    def surface_roughness(self, surface: str) -> float:
        if surface not in self.roughness:
            raise ValueError(f"no roughness for surface {surface!r}; known {sorted(self.roughness)}")
        return self.roughness[surface]


def bandpass_coefficients(band: tuple[float, float], rate: float) -> tuple[np.ndarray, np.ndarray]:
    """2nd-order Butterworth band-pass ``(b, a)`` (``a[0] = 1``) at ``rate`` Hz, scaled to unit
    output variance for unit white noise. Raises ValueError (naming ``band``) if the upper edge
    is not below Nyquist."""
    lo, hi = band
    if not hi < 0.5 * rate:
        raise ValueError(
            f"band={band} Hz: f_hi must be below the Nyquist frequency {0.5 * rate:g} Hz "
            f"of the {rate:g} Hz control rate"
        )
    c = 2.0 * rate
    w_lo = c * math.tan(math.pi * lo / rate)
    w_hi = c * math.tan(math.pi * hi / rate)
    bw, w0sq = w_hi - w_lo, w_lo * w_hi
    a0 = c * c + bw * c + w0sq
    b = np.array([bw * c, 0.0, -bw * c]) / a0
    a = np.array([1.0, (2.0 * w0sq - 2.0 * c * c) / a0, (c * c - bw * c + w0sq) / a0])
    h = _impulse_response(b, a, 4096)
    return b / math.sqrt(float(h @ h)), a


def _impulse_response(b: np.ndarray, a: np.ndarray, n: int) -> np.ndarray:
    h = np.zeros(n)
    s1 = s2 = 0.0
    for k in range(n):
        x = 1.0 if k == 0 else 0.0
        y = b[0] * x + s1
        s1 = b[1] * x - a[1] * y + s2
        s2 = b[2] * x - a[2] * y
        h[k] = y
    return h


def bandpass_impulse_response(band: tuple[float, float], rate: float) -> np.ndarray:
    """The unit-variance band-pass's impulse response, truncated where it falls below
    ``1e-9`` of its peak (the FIR that :class:`SlipVibration` actually runs)."""
    return _cached_impulse_response(tuple(float(f) for f in band), float(rate)).copy()


@functools.lru_cache(maxsize=32)
def _cached_impulse_response(band: tuple[float, float], rate: float) -> np.ndarray:
    b, a = bandpass_coefficients(band, rate)
    h = _impulse_response(b, a, 4096)
    keep = np.flatnonzero(np.abs(h) > 1e-9 * np.abs(h).max())
    h = h[: keep[-1] + 1]
    h.flags.writeable = False
    return h


_LEVI_CIVITA = np.zeros((3, 3, 3))
_LEVI_CIVITA[0, 1, 2] = _LEVI_CIVITA[1, 2, 0] = _LEVI_CIVITA[2, 0, 1] = 1.0
_LEVI_CIVITA[0, 2, 1] = _LEVI_CIVITA[2, 1, 0] = _LEVI_CIVITA[1, 0, 2] = -1.0
_CROSS = _LEVI_CIVITA.reshape(3, 9).T.copy()  # (a outer b).ravel() @ _CROSS = a x b
BLOCK = 64  # control periods of excitation drawn at once
_TANGENT_ROWS = np.array([1, 2])  # a contact's two tangential efc rows, after its normal row


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of two ``(n, 3)`` arrays (``np.cross`` is slow on small ones)."""
    return (a[:, :, None] * b[:, None, :]).reshape(-1, 9) @ _CROSS


@dataclasses.dataclass
class _ModelTables:
    """Per compiled model lookup tables (rebuilt when the simulation's model changes)."""

    model: mujoco.MjModel
    pair_hand_body: list[list[int]]  # [geom1][geom2]: the hand geom's body of a hand-object pair, else -1
    geom_body: np.ndarray  # (ngeom,) int: body of each geom
    body_root: np.ndarray  # (nbody,) int
    elliptic: bool
    frame_rows: bool  # elliptic cones and every hand-object contact 3-D or more: read efc rows
    toeplitz: np.ndarray  # (BLOCK, len(h) - 1 + BLOCK): one block of the FIR as a matrix


class SlipVibration:
    """Perturbation adding the slip vibration of hand-object contacts (see module docstring).

    Args:
        spec: model parameters.
        randomize: draw a per-episode :meth:`SlipVibrationSpec.randomize` at every
            :meth:`reset` (the spec in use is :attr:`episode_spec`).

    Diagnostics, read-only, describing the last :meth:`apply`:
        ``slip_speed`` (m/s, max over hand-object contacts, 0 without contact),
        ``excitation`` (N, sum over contacts of the magnitude of the applied force pair,
        each pair counted once), ``contact_forces`` ``(n, 3)`` world-frame force on geom2's
        body (the opposite acts on geom1's body), ``contact_points`` ``(n, 3)``,
        ``contact_bodies`` ``(n, 2)`` (body of geom1, of geom2), ``normal_forces`` and
        ``slip_speeds`` ``(n,)``, ``contact_ids`` ``(n,)`` (indices into ``data.contact``).
    """

    def __init__(self, spec: SlipVibrationSpec | None = None, *, randomize: bool = False) -> None:
        if spec is not None and not isinstance(spec, SlipVibrationSpec):
            raise ValueError(f"spec must be a SlipVibrationSpec, got {type(spec).__name__}")
        self.spec = spec or SlipVibrationSpec()
        self.randomize = bool(randomize)
        self.episode_spec = self.spec
        self._rng: np.random.Generator | None = None
        self._tables: _ModelTables | None = None
        self._noise: np.ndarray | None = None  # last len(h) - 1 white samples, (.., nbody * 2)
        self._block: np.ndarray | None = None  # (BLOCK, nbody, 2) clipped excitation samples
        self._k = BLOCK
        self._pair_roughness: list[list[float]] = []  # [geom1][geom2]: the object's roughness factor
        self._clear_diagnostics()

    # -- episode ------------------------------------------------------------------------
    def reset(self, rng: np.random.Generator) -> None:
        """Start an episode: seed the private generator from ``rng``, drop filter states."""
        if not isinstance(rng, np.random.Generator):
            raise ValueError(f"rng must be a numpy Generator, got {type(rng).__name__}")
        self.episode_spec = self.spec.randomize(rng) if self.randomize else self.spec
        self._rng = np.random.default_rng(int(rng.integers(0, 2**63)))
        self._tables = self._noise = self._block = None
        self._k = BLOCK
        self._clear_diagnostics()

    def _clear_diagnostics(self) -> None:
        self._slip_speed = 0.0
        self._excitation = 0.0
        self._forces = self._points = _EMPTY3
        self._bodies = _EMPTY_PAIRS
        self._normal = self._speeds = _EMPTY
        self._ids = _EMPTY_IDS

    @property
    def slip_speed(self) -> float:
        return self._slip_speed

    @property
    def excitation(self) -> float:
        return self._excitation

    @property
    def contact_forces(self) -> np.ndarray:
        return self._forces.copy()

    @property
    def contact_points(self) -> np.ndarray:
        return self._points.copy()

    @property
    def contact_bodies(self) -> np.ndarray:
        return self._bodies.copy()

    @property
    def normal_forces(self) -> np.ndarray:
        return self._normal.copy()

    @property
    def slip_speeds(self) -> np.ndarray:
        return self._speeds.copy()

    @property
    def contact_ids(self) -> np.ndarray:
        return self._ids.copy()

    # -- per model setup and the random process -----------------------------------------
    def _setup(self, sim: GraspSimulation) -> None:
        m = sim.model
        h = _cached_impulse_response(self.episode_spec.band, 1.0 / sim.control_dt)
        taps = len(h)
        # row i of one block: y[i] = sum_j h[j] w[i - j]; the block's noise array holds the
        # taps - 1 previous samples first, so y[i] = toeplitz[i] @ noise
        lag = np.arange(BLOCK)[:, None] + (taps - 1) - np.arange(taps - 1 + BLOCK)[None, :]
        toeplitz = np.where((lag >= 0) & (lag < taps), h[np.clip(lag, 0, taps - 1)], 0.0)
        is_hand, is_object = sim.geom_masks()
        pair = np.outer(is_object, is_hand)
        geom_body = m.geom_bodyid.astype(np.int64)
        hand_body = np.where(is_hand, geom_body, -1)
        elliptic = m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
        # a contact's dimension is one of its two geoms' condim (the higher-priority geom's, or
        # the larger), so with no explicit pairs, hand and object geoms of condim >= 3 make
        # every hand-object contact's efc rows its normal and two tangents
        frame_rows = elliptic and m.npair == 0 and bool((m.geom_condim[is_hand | is_object] >= 3).all())
        # the per-contact pair lookup is a Python list (on a few contacts, faster than numpy indexing)
        self._tables = _ModelTables(
            model=m,
            pair_hand_body=np.where(pair | pair.T, np.maximum(hand_body[:, None], hand_body[None, :]), -1).tolist(),
            geom_body=geom_body,
            body_root=m.body_rootid.astype(np.int64),
            elliptic=elliptic,
            frame_rows=frame_rows,
            toeplitz=toeplitz,
        )
        roughness = np.zeros(m.ngeom)  # of each object's geoms, 0 elsewhere
        for obj in sim.object_names:
            surface = OBJECTS[sim.object_type(obj)].surface
            roughness[sim.object_geoms(obj)] = self.episode_spec.surface_roughness(surface)
        self._pair_roughness = np.maximum(roughness[:, None], roughness[None, :]).tolist()
        # a filter that has always been running: its past input is white noise too
        self._noise = self._rng.standard_normal((taps - 1, m.nbody * 2))
        self._k = BLOCK

    def _next_excitation(self) -> np.ndarray:
        """This period's clipped unit-variance samples of every body's two processes."""
        if self._k == BLOCK:
            nbody = self._tables.model.nbody
            noise = np.concatenate([self._noise, self._rng.standard_normal((BLOCK, nbody * 2))])
            self._noise = noise[BLOCK:]
            c = self.episode_spec.clip_sigma
            self._block = np.clip(self._tables.toeplitz @ noise, -c, c).reshape(BLOCK, nbody, 2)
            self._k = 0
        self._k += 1
        return self._block[self._k - 1]

    # -- the perturbation ---------------------------------------------------------------
    def apply(self, sim: GraspSimulation) -> None:
        """Add this control period's slip vibration forces to ``sim.data.xfrc_applied``."""
        if self._rng is None:
            raise RuntimeError("call reset(rng) before apply(sim)")
        if self._tables is None or self._tables.model is not sim.model:
            self._setup(sim)
        t = self._tables
        d = sim.data
        xi = self._next_excitation()
        contacts = self._hand_object_contacts(d)
        if not contacts:
            self._clear_diagnostics()
            return
        spec = self.episode_spec
        contact_ids, geom1, geom2, hand_body, rows = zip(*contacts)
        con = d.contact
        ids = np.array(contact_ids)
        point = con.pos[ids]
        bodies = t.geom_body[con.geom[ids]]  # (n, 2): of geom1, geom2
        if t.frame_rows or (t.elliptic and con.dim[ids].min() >= 3):
            # elliptic cones: efc rows are the contact frame's components. efc_force[row] is
            # the normal force (what mj_contactForce returns); efc_vel = J qvel of the same
            # forward pass, rows 1, 2 the tangential velocity of geom2's body relative to
            # geom1's at the contact point, in (t1, t2)
            normal_rows = np.array(rows)
            fn = d.efc_force[normal_rows]
            vt = d.efc_vel[normal_rows[:, None] + _TANGENT_ROWS]
        else:
            fn, vt = self._decode(sim, ids, con.frame[ids].reshape(-1, 3, 3), point, bodies)
        fn = np.maximum(fn, 0.0)
        speed = np.hypot(vt[:, 0], vt[:, 1])
        self._slip_speed = max(speed.tolist())
        self._points, self._bodies, self._normal, self._speeds, self._ids = point, bodies, fn, speed, ids
        if self._slip_speed <= spec.stick_speed:  # everything sticks: no force at all
            self._excitation = 0.0
            self._forces = np.zeros((ids.size, 3))
            return
        frame = con.frame[ids].reshape(-1, 3, 3)  # rows: normal (geom1 -> geom2), t1, t2
        excess = np.maximum(speed - spec.stick_speed, 0.0)
        roughness = np.array([self._pair_roughness[a][b] for a, b in zip(geom1, geom2)])
        amplitude = (spec.gain * roughness) * fn * excess / (excess + spec.saturation_speed)
        x = xi[np.array(hand_body)]  # (n, 2): the hand body's normal, tangential
        local = np.empty((ids.size, 3))  # force on geom2's body in the contact frame
        local[:, 0] = amplitude * x[:, 0]
        local[:, 1:] = (-spec.tangential_ratio * amplitude * x[:, 1] / np.maximum(speed, 1e-12))[:, None] * vt
        force = np.matmul(local[:, None, :], frame)[:, 0]
        # +force on geom2's body at the point, -force on geom1's body; as a wrench about each
        # body's centre of mass, which is exactly what mj_applyFT(f, 0, point, body) adds
        pair_force = np.concatenate([-force, force], axis=1).reshape(-1, 3)
        flat = bodies.reshape(-1)
        torque = _cross(np.repeat(point, 2, axis=0) - d.xipos[flat], pair_force)
        np.add.at(d.xfrc_applied, flat, np.concatenate([pair_force, torque], axis=1))
        self._excitation = float(np.sqrt(np.einsum("ij,ij->i", local, local)).sum())
        self._forces = force

    def _hand_object_contacts(self, d: mujoco.MjData) -> list[tuple[int, int, int, int, int]]:
        """``(index, geom1, geom2, hand body, first constraint row)`` of every hand-object contact
        that the solver handles, in contact order."""
        if d.ncon == 0:
            return []
        pairs = self._tables.pair_hand_body
        con = d.contact
        return [
            (i, geom1, geom2, pairs[geom1][geom2], row)
            for i, ((geom1, geom2), row) in enumerate(zip(con.geom.tolist(), con.efc_address.tolist()))
            if pairs[geom1][geom2] >= 0 and row >= 0
        ]

    def _decode(self, sim, ids, frame, point, bodies) -> tuple[np.ndarray, np.ndarray]:
        """Normal force and (t1, t2) slip velocity without the elliptic efc layout: normal force
        from ``mj_contactForce``, velocity from ``cvel`` ([angular, linear] about the tree's
        subtree centre of mass) of both bodies at the contact point."""
        d, t = sim.data, self._tables
        f6 = np.zeros(6)
        fn = np.empty(ids.size)
        for j, i in enumerate(ids):
            mujoco.mj_contactForce(sim.model, d, int(i), f6)
            fn[j] = f6[0]
        flat = bodies.reshape(-1)
        cvel = d.cvel[flat]
        lever = np.repeat(point, 2, axis=0) - d.subtree_com[t.body_root[flat]]
        vel = (cvel[:, 3:] + _cross(cvel[:, :3], lever)).reshape(-1, 2, 3)
        rel = vel[:, 1] - vel[:, 0]
        return fn, np.einsum("nj,nkj->nk", rel, frame[:, 1:])


_EMPTY = np.zeros(0)
_EMPTY3 = np.zeros((0, 3))
_EMPTY_PAIRS = np.zeros((0, 2), dtype=np.int64)
_EMPTY_IDS = np.zeros(0, dtype=np.int64)
