"""A task's compiled MuJoCo model on MuJoCo Warp (the ``warp`` extra).

MuJoCo Warp 4.0 accepts everything the suite's scenes use (elliptic cones with
``impratio``, ``condim`` 6, the noslip solver, the Newton solver, the implicitfast
integrator, fixed and spatial tendons, the wrist weld, contact exclusions, accelerometers
and gyroscopes) except one flag: ``mjDSBL_AUTORESET``, which the suite sets so that a
diverging episode is reported instead of silently reset. MuJoCo Warp never auto-resets, so
:func:`warp_model` clears the flag on a copy of the model; divergence is detected per world
by the batched env instead (non-finite state, object speed, solver overflow).
"""

from __future__ import annotations

import copy
from typing import Any

import mujoco


class UnsupportedModelError(ValueError):
    """MuJoCo Warp cannot simulate a feature of the model (the message names it)."""


def require_warp() -> tuple[Any, Any]:
    """``(warp, mujoco_warp)``, initialised quietly; an ImportError saying how to install them."""
    try:
        import mujoco_warp
        import warp
    except ImportError as error:
        raise ImportError("the batched backend needs MuJoCo Warp: pip install 'softgrasp-gym[warp]'") from error
    warp.config.quiet = True  # no banner, and no line per compiled or loaded kernel module
    warp.config.log_level = warp.LOG_WARNING
    warp.init()
    return warp, mujoco_warp


def check_device(device: str | None) -> str:
    """The Warp device to use: ``device`` if Warp has it, else its default (a GPU if present)."""
    warp, _ = require_warp()
    names = [str(d) for d in warp.get_devices()]
    if device is None:
        return str(warp.get_preferred_device())
    if device not in names:
        raise ValueError(f"unknown Warp device {device!r}; this machine has {names}")
    return device


def warp_model(model: mujoco.MjModel, device: str | None = None) -> tuple[Any, mujoco.MjModel]:
    """The model on MuJoCo Warp and the host copy it was made from (auto-reset flag cleared).

    Raises:
        UnsupportedModelError: MuJoCo Warp rejects a feature of the model.
    """
    warp, mjw = require_warp()
    host = copy.copy(model)
    host.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
    with warp.ScopedDevice(check_device(device)):
        try:
            return mjw.put_model(host), host
        except NotImplementedError as error:
            raise UnsupportedModelError(f"MuJoCo Warp {_version()} cannot simulate this model: {error}") from error


def _version() -> str:
    from importlib.metadata import version

    return version("mujoco-warp")
