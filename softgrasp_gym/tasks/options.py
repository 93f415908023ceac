"""Typed, validated task options shared by every task (the ``gym.make`` keyword arguments)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence

from softgrasp_gym.models.hands import make_hand
from softgrasp_gym.models.mounts import resolve_mount
from softgrasp_gym.models.objects import OBJECTS, resolve_objects
from softgrasp_gym.models.scene import SceneSpec
from softgrasp_gym.physics.labels import LabelSpec
from softgrasp_gym.physics.scenarios import ScenarioSpec, check_scenarios
from softgrasp_gym.physics.slip import SlipVibrationSpec
from softgrasp_gym.physics.versions import PhysicsSpec, resolve_physics
from softgrasp_gym.sensors.imu import check_layout
from softgrasp_gym.sensors.noise import IMUNoiseSpec

GRASPS = ("top", "lateral")
#: Added mass drawn for a handle when no ``mass_range`` is given (Averta et al. 2021).
HANDLE_ADDED_MASS = (0.2, 0.7)
#: Object masses (kg) an episode may draw: the hands hold a few kilograms at most; heavier
#: objects (test rigs pin one with 50 kg) still settle, while 1e9 kg diverges while settling.
MASS_LIMITS = (0.005, 100.0)
FRICTION_LIMITS = (1e-3, 5.0)
MAX_IMU_WINDOW = 70 * 60  # one minute of samples


def _check_range(name: str, value, limits: tuple[float, float]) -> tuple[float, float] | None:
    if value is None:
        return None
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a pair (lo, hi) of numbers, got {value!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi:
        raise ValueError(f"{name} must satisfy lo <= hi with finite values, got {value!r}")
    if lo < limits[0] or hi > limits[1]:
        raise ValueError(f"{name}={value!r} must lie within [{limits[0]}, {limits[1]}]")
    return lo, hi


def _check_bool(name: str, value) -> bool:
    if not isinstance(value, bool):
        raise ValueError(f"{name} must be True or False, got {value!r}")
    return value


@dataclasses.dataclass(frozen=True)
class TaskOptions:
    """Options every task accepts.

    Attributes:
        hand: a registered hand (``"softhand"``, ``"rbo"``) or a hand spec
            (``SoftHandSpec(...)``, ``RBOHandSpec(...)``) to build it from.
        mount: ``"floating"`` (a wrist welded to a mocap target), an arm name
            (``"panda"``), or a :class:`FloatingMount` / :class:`ArmMount` (arm spec, base pose).
        imu_layout: glove layout, ``"arapi16"`` or ``"averta17"``.
        imu_noise: ``True`` for the default noise model, ``False`` for noise-free readings,
            or an :class:`IMUNoiseSpec`.
        objects: a group (``"eigen"``, ``"handles"``, ``"all"``), an object name or a list.
        grasp: ``"top"`` or ``"lateral"`` approach.
        mass_range: total object mass drawn uniformly per episode (kg, within
            ``MASS_LIMITS``); ``None`` keeps an eigen-object's own mass and adds 200-700 g to
            a handle.
        friction_range: sliding friction drawn per episode; ``None`` uses the surface's.
        imu_window: IMU samples in the observation window (70 per second, at most one minute).
        privileged: add the object's pose to observations.
        scenario: failure scenario(s) drawn uniformly per episode: ``"none"``, ``"tether"``,
            ``"mass"``, ``"pull"``, ``"weak_closure"`` (any registered name) or a list.
        scenario_spec: ranges of the scenarios' parameters.
        labels: thresholds of the ground-truth labeller.
        slip_vibration: ``True`` for the default texture / stick-slip excitation of sliding
            contacts (randomised per episode), ``False`` for none, or a
            :class:`SlipVibrationSpec`.
        scene: simulation settings (substeps, impedance, solver); ``None`` takes the
            physics version's.
        physics: the physics version, ``"v0"`` to ``"v3"`` (registered envs pin theirs), or a
            :class:`PhysicsSpec`: scene settings, the parameters of hands given by name, the
            friction model (:mod:`softgrasp_gym.physics.versions`).
    """

    hand: object = "softhand"
    mount: object = "floating"
    imu_layout: str = "arapi16"
    imu_noise: bool | IMUNoiseSpec = True
    objects: str | Sequence[str] = "eigen"
    grasp: str = "top"
    mass_range: tuple[float, float] | None = None
    friction_range: tuple[float, float] | None = None
    imu_window: int = 35
    privileged: bool = False
    scenario: str | Sequence[str] = "none"
    scenario_spec: ScenarioSpec = dataclasses.field(default_factory=ScenarioSpec)
    labels: LabelSpec = dataclasses.field(default_factory=LabelSpec)
    slip_vibration: bool | SlipVibrationSpec = True
    scene: SceneSpec | None = None
    physics: str | PhysicsSpec = "v0"

    def __post_init__(self) -> None:
        object.__setattr__(self, "physics", resolve_physics(self.physics))
        make_hand(self.hand)  # a clear error for an unknown name or a foreign spec
        object.__setattr__(self, "mount", resolve_mount(self.mount))
        check_layout(self.imu_layout)
        if not isinstance(self.imu_noise, (bool, IMUNoiseSpec)):
            raise ValueError(
                f"imu_noise must be True, False or an IMUNoiseSpec, got {self.imu_noise!r}"
            )
        object.__setattr__(self, "objects", resolve_objects(self.objects))
        if self.grasp not in GRASPS:
            raise ValueError(f"unknown grasp {self.grasp!r}; expected one of {GRASPS}")
        object.__setattr__(self, "mass_range", _check_range("mass_range", self.mass_range, MASS_LIMITS))
        object.__setattr__(
            self, "friction_range", _check_range("friction_range", self.friction_range, FRICTION_LIMITS)
        )
        if isinstance(self.imu_window, bool) or not isinstance(self.imu_window, int) or not (
            1 <= self.imu_window <= MAX_IMU_WINDOW
        ):
            raise ValueError(f"imu_window must be an int in [1, {MAX_IMU_WINDOW}], got {self.imu_window!r}")
        _check_bool("privileged", self.privileged)
        object.__setattr__(self, "scenario", check_scenarios(self.scenario))
        if not isinstance(self.scenario_spec, ScenarioSpec):
            raise ValueError(f"scenario_spec must be a ScenarioSpec, got {self.scenario_spec!r}")
        if not isinstance(self.slip_vibration, (bool, SlipVibrationSpec)):
            raise ValueError(
                f"slip_vibration must be True, False or a SlipVibrationSpec, got {self.slip_vibration!r}"
            )
        if not isinstance(self.labels, LabelSpec):
            raise ValueError(f"labels must be a LabelSpec, got {self.labels!r}")
        if self.scene is None:
            object.__setattr__(self, "scene", self.physics.scene)
        if not isinstance(self.scene, SceneSpec):
            raise ValueError(f"scene must be a SceneSpec or None, got {self.scene!r}")

    @classmethod
    def from_kwargs(cls, kwargs: Mapping) -> TaskOptions:
        """Build from ``gym.make`` keyword arguments; an unknown key is a ValueError."""
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(kwargs) - known)
        if unknown:
            raise ValueError(f"unknown task option(s) {unknown}; expected any of {sorted(known)}")
        return cls(**kwargs)

    @property
    def hand_name(self) -> str:
        return make_hand(self.hand).name

    def hand_builder(self):
        """The hand to build: a spec as given, a name with the physics version's parameters."""
        return make_hand(self.physics.hand(self.hand))

    @property
    def noise_spec(self) -> IMUNoiseSpec | None:
        if self.imu_noise is True:
            return IMUNoiseSpec()
        if self.imu_noise is False:
            return None
        return self.imu_noise

    def default_mass(self, object_name: str) -> tuple[float, float]:
        """Range of the total mass of an object when ``mass_range`` is not given."""
        obj = OBJECTS[object_name]
        if obj.family == "handle":
            return obj.base_mass + HANDLE_ADDED_MASS[0], obj.base_mass + HANDLE_ADDED_MASS[1]
        return obj.base_mass, obj.base_mass
