"""Damped-least-squares differential inverse kinematics on ``mj_jacBody``.

Written here rather than taken from ``mink``: one 6 x 7 SVD per control step (about 30 us in
numpy) against a QP per step and two more dependencies (``mink`` builds its own ``MjData``
copy and solves with ``qpsolvers``); the arm must cost the env less than a fifth of its
speed (``benchmarks/step_throughput.py`` measures it).

Singularities: the damping grows as the smallest singular value ``s_min`` of the Jacobian
falls below ``singular_threshold`` (``lambda^2 = lambda0^2 + (1 - (s_min / eps)^2)
lambda_max^2``, Chiaverini's rule), so joint speeds stay bounded through a singular
configuration. Redundancy: the remaining motion pulls the joints towards a home posture in
the Jacobian's null space. Joint limits: references are kept ``limit_margin`` inside the
range.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np


@dataclasses.dataclass(frozen=True)
class IKSettings:
    """Gains of the differential IK (dimensionless unless stated)."""

    damping: float = 1e-3  # lambda0: always-on damping (m, rad)
    singular_damping: float = 0.05  # lambda_max: added near a singularity
    singular_threshold: float = 0.05  # eps: s_min below which damping grows
    null_gain: float = 0.05  # fraction of the home-posture error corrected per step
    limit_margin: float = 0.03  # rad kept clear of every joint limit
    max_correction: float = 0.3  # rad: largest reference offset from the measured angle


def pose_error(pos: np.ndarray, quat: np.ndarray, target_pos: np.ndarray, target_quat: np.ndarray) -> np.ndarray:
    """World-frame ``[dp, dtheta]`` that takes ``(pos, quat)`` to the target (m, rad)."""
    error = np.empty(6)
    error[:3] = target_pos - pos
    conj, delta = np.empty(4), np.empty(4)
    mujoco.mju_negQuat(conj, quat)
    mujoco.mju_mulQuat(delta, target_quat, conj)
    mujoco.mju_quat2Vel(error[3:], delta, 1.0)
    return error


def quat_rate(new: np.ndarray, old: np.ndarray, dt: float) -> np.ndarray:
    """World-frame angular velocity that turns ``old`` into ``new`` in ``dt`` seconds."""
    conj, delta, omega = np.empty(4), np.empty(4), np.empty(3)
    mujoco.mju_negQuat(conj, old)
    mujoco.mju_mulQuat(delta, new, conj)
    mujoco.mju_quat2Vel(omega, delta, dt)
    return omega


class DifferentialIK:
    """Maps wrist-pose errors and twists of one body to joint motions of one serial chain.

    Args:
        model: the compiled model.
        body: id of the controlled body (the hand's wrist).
        dofs: dof addresses of the chain's joints (base to tip).
        ranges: ``(n, 2)`` joint ranges (rad).
        home: null-space attractor (rad).
        settings: gains.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        body: int,
        dofs: np.ndarray,
        ranges: np.ndarray,
        home: np.ndarray,
        settings: IKSettings | None = None,
    ) -> None:
        self.model = model
        self.body = body
        self.dofs = np.asarray(dofs, dtype=np.int64)
        self.settings = settings or IKSettings()
        margin = self.settings.limit_margin
        self.low = ranges[:, 0] + margin
        self.high = ranges[:, 1] - margin
        self.home = np.asarray(home, dtype=np.float64)
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))
        self._jac = np.empty((6, len(self.dofs)))

    def jacobian(self, data: mujoco.MjData) -> np.ndarray:
        """``(6, n)`` world-frame Jacobian of the body's origin (kinematics must be current)."""
        mujoco.mj_jacBody(self.model, data, self._jacp, self._jacr, self.body)
        self._jac[:3] = self._jacp[:, self.dofs]
        self._jac[3:] = self._jacr[:, self.dofs]
        return self._jac

    def pseudo_inverse(self, jac: np.ndarray) -> np.ndarray:
        """Damped pseudo-inverse ``(n, 6)`` with singularity-dependent damping."""
        s = self.settings
        u, sigma, vt = np.linalg.svd(jac, full_matrices=False)
        damping = s.damping**2
        smallest = sigma[-1]
        if smallest < s.singular_threshold:
            damping += (1.0 - (smallest / s.singular_threshold) ** 2) * s.singular_damping**2
        return (vt.T * (sigma / (sigma**2 + damping))) @ u.T

    def step(self, q: np.ndarray, jac: np.ndarray, error: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Joint correction that removes a pose ``error`` and the pseudo-inverse used.

        Returns ``(dq, pinv)``: ``dq = J^+ e`` plus the null-space pull towards home,
        clipped to ``max_correction``; ``pinv`` is ``(n, 6)``.
        """
        pinv = self.pseudo_inverse(jac)
        return self.limit(pinv @ error + self.null_motion(q, jac, pinv)), pinv

    def null_motion(self, q: np.ndarray, jac: np.ndarray, pinv: np.ndarray) -> np.ndarray:
        """The pull towards the home posture, projected into the Jacobian's null space."""
        return (np.eye(len(q)) - pinv @ jac) @ (self.settings.null_gain * (self.home - q))

    def limit(self, dq: np.ndarray) -> np.ndarray:
        limit = self.settings.max_correction
        return np.clip(dq, -limit, limit)

    def clip(self, q: np.ndarray) -> np.ndarray:
        """Joint angles kept inside the ranges, ``limit_margin`` clear of each limit."""
        return np.clip(q, self.low, self.high)
