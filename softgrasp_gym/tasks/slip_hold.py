"""``softgrasp/SlipHold-v0``: keep a lifted object in the hand by regulating the grip."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from softgrasp_gym.controllers.scripted import ScriptedGrasp, ScriptedGraspConfig
from softgrasp_gym.controllers.wrist import MAX_WRIST_ROTATION_SPEED, MAX_WRIST_SPEED, move_wrist
from softgrasp_gym.physics.scenarios import LiftOffClock, ScenarioSpec
from softgrasp_gym.sim import PhysicsError
from softgrasp_gym.sim.scalar import clip, norm
from softgrasp_gym.tasks import rewards
from softgrasp_gym.tasks.base import Task
from softgrasp_gym.tasks.grasp_lift import GraspLift

#: Objects the scripted top grasp lifts and holds at the nominal grip with 200-700 g
#: (measured: the smooth surfaces, pyramids and L-shapes are never lifted by it).
DEFAULT_OBJECTS = ("cylinder_rough", "handle_sphere_rough", "handle_cylinder_rough")
#: Default scenario mix, drawn uniformly per episode (``none`` twice: half the episodes
#: need no reaction at all, so squeezing always has a price).
DEFAULT_SCENARIOS = ("none", "none", "mass", "pull", "weak_closure")
DEFAULT_MASS_RANGE = (0.2, 0.7)  # kg, total mass of the object at the grasp
#: Scenario ranges of this task: the motor sags to 30-50 % (the nominal grip then drops most
#: objects, a full squeeze, 1.4x, brings the limit back to 42-70 %, which mostly holds), pulls
#: of 10-35 N and a load of 0.5-1 kg hung on the object (``mass``). Every range is pinned
#: here, so that SlipHold-v0 never follows a change of ScenarioSpec's defaults.
DEFAULT_SCENARIO_SPEC = ScenarioSpec(
    tether_length=(0.02, 0.06),
    added_mass=(0.5, 1.0),
    pull_delay=(0.5, 2.0),
    pull_force=(10.0, 35.0),
    pull_ramp=0.5,
    pull_angles=None,
    weak_effort=(0.3, 0.5),
    weak_delay=(0.5, 2.0),
    weak_ramp=(0.5, 1.5),
)

EPISODE_STEPS = 350  # 5 s at 70 Hz after the hand-over
GRIP_NOMINAL = 0.8  # grip action 0: 0.8x the hand's nominal force limit (holds every object)
GRIP_SPAN = 0.6  # grip action +-1: force limit 1.4x / 0.2x nominal
MAX_TILT = 0.3  # rad, per world axis (x, y) from the hand-over orientation
TILT_SPEED = 0.5  # rad/s at |action| = 1
CARRY_SPEED = 0.02  # m/s: the arm keeps lifting after the hand-over ...
CARRY_HEIGHT = 0.04  # m: ... by this much, then holds still
HANDOVER_RISE = 0.02  # m of object rise (centre of mass, in the hand) that ends the pre-roll
PREROLL_TIME = 1.6  # s: the scripted grasp gets this long to lift the object (it takes ~1.3 s)
MAX_DRAWS = 3  # episodes drawn until one is lifted by the scripted grasp
MAX_DIVERGED_DRAWS = 10  # a draw whose pre-roll diverges is always redrawn, up to this many
LOST_DISTANCE = 0.03  # m the object may move in the palm frame before it counts as dropped
FRAGILE_PROBABILITY = 0.5
CRUSH_FORCE = 105.0  # N: total hand normal force that crushes a fragile object
LOAD_DELAY = (0.3, 1.5)  # s after the hand-over at which the ``mass`` load starts to hang
LOAD_RAMP = 0.3  # s over which the load builds up


class GripLimit:
    """The policy's grip: scales the motor's force limit (after any sag of the scenario)."""

    def __init__(self) -> None:
        self.fraction = GRIP_NOMINAL

    def command(self, fraction: float) -> None:
        """Set the force limit's factor for the next control period (at once)."""
        self.fraction = fraction

    def apply(self, sim) -> None:
        sim.set_effort_limit(sim.effort_limit() * self.fraction)


class HangingLoad:
    """A scenario's payload in SlipHold: a load hangs from the object from ``delay`` after
    the hand-over."""

    def __init__(self, mass: float, delay: float, ramp: float = LOAD_RAMP) -> None:
        self.mass = mass
        self.delay = delay
        self.ramp = ramp
        self.start: float | None = None  # sim time of the hand-over

    def start_time(self) -> float | None:
        """Sim time at which the load begins to hang (None before the hand-over)."""
        return None if self.start is None else self.start + self.delay

    def apply(self, sim) -> None:
        if self.start is None:
            return
        progress = clip((sim.time - self.start - self.delay) / self.ramp, 0.0, 1.0)
        sim.apply_object_force(np.array([0.0, 0.0, -9.81 * self.mass * progress]))


class SlipHold(Task):
    """Hold a lifted object for 5 s under a failure scenario, squeezing only when needed.

    Each episode starts from a settled, lifted grasp: after the 0.3 s settle, the scripted
    top grasp (:class:`~softgrasp_gym.controllers.ScriptedGrasp`, approaching at 0.25 m/s,
    closing for 0.7 s) closes on the object at the nominal grip and lifts it until its
    centre of mass has risen 2 cm in the hand (about 90 steps, 0.2 s of CPU); then the policy takes over while the arm keeps lifting at 2 cm/s for 4 cm more
    and holds still. If the scripted grasp does not lift the object within 1.6 s, the
    episode is redrawn (object, mass, friction, scenario) from the same generator, at most
    3 draws (``info["draws"]``); a third failure hands over anyway
    (``info["lifted_at_start"]`` False) and the episode ends at once as a drop. A pre-roll
    that diverges is always redrawn (``RuntimeError`` after 10 in a row). The pre-roll's IMU samples fill the
    observation window and the labeller, and lift-off starts the scenario clocks.

    Defaults (any ``gym.make`` option overrides them): ``imu_layout="averta17"``,
    ``objects=DEFAULT_OBJECTS`` (rough cylinder, rough handle sphere, rough handle cylinder:
    the objects the top grasp holds; smooth ones, pyramids and L-shapes are not lifted by
    it), ``mass_range=(0.2, 0.7)`` kg total, ``scenario=DEFAULT_SCENARIOS`` (``none`` x2,
    ``mass``, ``pull``, ``weak_closure``), ``scenario_spec=DEFAULT_SCENARIO_SPEC`` (motor
    sag to 30-50 %, pulls of 10-35 N). Scenarios after the hand-over: ``mass`` hangs a load
    of ``added_mass`` (0.5-1 kg) on the object 0.3-1.5 s after the hand-over (not at
    reset); ``pull`` and ``weak_closure`` start 0.5-2 s after lift-off; ``tether`` ties the
    object before the grasp (the carry stretches wires shorter than about 6 cm).
    Half the episodes (drawn per episode) have a fragile object. ``mount="panda"`` carries
    the wrist on the Panda-like arm (the tilt then moves the arm's joints through the IK).

    Action space:
        ``Box(-1, 1, (3,), float32)``: ``[grip, tilt_x, tilt_y]``. ``grip`` sets the motor's
        force limit to ``1 + 0.6 grip`` times nominal (0.4x-1.6x; 0 = nominal; a scenario's
        sag multiplies it); the closure reference stays fully closed, so against the object
        the motor pushes at that limit. ``tilt_x``, ``tilt_y``: wrist angular velocity
        about the world x and y axes (1 = 0.5 rad/s), the tilt kept within +-0.3 rad per
        axis of the hand-over orientation. Clipped to [-1, 1]; NaN, inf or a wrong shape
        raise ``ValueError``.

    Observation space (``Dict``):
        ``imu`` ``(imu_window, n_imu, 6)`` float32 (as in GraspLift-v0), ``closure`` [0, 1],
        ``effort`` (motor force / 1.6x nominal, [0, 1]), ``grip`` (the commanded force
        limit / 1.6x nominal, [0, 1]), ``tilt`` (rad, (2,), [-0.3, 0.3]), ``fragile``
        (0 or 1). With ``privileged=True`` also ``object_pos`` and ``object_quat``.

    Reward (sum of ``info["reward_terms"]``, ``envs/rewards.py``):
        ``hold`` (1 per step with the object in the hand), ``effort`` (-0.3 x motor force /
        nominal limit, per step), ``drop`` (-100 once), ``crush`` (-100 once).

    Termination:
        ``terminated`` on success (held 350 steps, 5 s), on a drop (object no longer
        touched by the hand, back on the table, or 3 cm from where the hand held it at the
        hand-over) and on a crush (a fragile object under a total hand normal force above
        105 N, ``mj_contactForce``). ``truncated`` at 400 steps (``TimeLimit``, never
        reached) or on a physics error (``info["physics_error"]``).

    Info: as GraspLift-v0 (``object``, ``mass``, ``friction``, ``scenario``,
    ``scenario_params``, ``time``, ``imu_clean``, ``labels``, ``reward_terms``) plus
    ``fragile``, ``draws``, ``lifted_at_start``, ``reset_steps`` (pre-roll steps),
    ``normal_force`` (N), ``max_normal_force`` (N), ``effort`` (motor force / nominal),
    ``mean_effort`` (over the episode so far), ``max_slip`` (mm in the palm frame since
    the hand-over), ``dropped``, ``crushed``, ``is_success``.

    Version history:
        v0: first release (MuJoCo 4.0, 70 Hz control, 7 substeps). The ``mount`` option
            (arms) came later without changing ``mount="floating"`` trajectories.
        v1: physics v1 (``physics="v1"``, :mod:`softgrasp_gym.physics.versions`): the
            SoftHand's drive resists being backdriven, the pads' friction rises with the
            sliding speed, 4 substeps without a noslip pass, the implicit integrator.
            Failures develop over time instead of letting go at once; same spaces and rewards.
        v2: physics v1, a grip that slews, disturbances ramped in after a quiet hold, crush as
            accumulated damage, a 7 s hold and a 1 s IMU window
            (:mod:`softgrasp_gym.tasks.slip_hold_v2`).
        v3: v2's task on physics v2 (``physics="v2"``): the compliant pads (a 35 ms
            contact time constant instead of 20 ms); same spaces and rewards.
        v4: v3 with pulls of 7.5-15 N instead of 15-30 N and sags to 40-55 % of nominal
            instead of 30-45 % (``V4_SCENARIO_SPEC``), so that a baseline or reference wins every
            leaderboard episode; same physics, spaces and rewards.
    """

    reward_terms = ("hold", "effort", "drop", "crush")
    option_defaults = {
        "imu_layout": "averta17",
        "objects": DEFAULT_OBJECTS,
        "mass_range": DEFAULT_MASS_RANGE,
        "scenario": DEFAULT_SCENARIOS,
        "scenario_spec": DEFAULT_SCENARIO_SPEC,
    }
    payload_at_reset = False  # a scenario's added mass hangs on after the hand-over instead
    episode_steps = EPISODE_STEPS
    load_delay = LOAD_DELAY
    load_ramp = LOAD_RAMP

    # -- spaces -------------------------------------------------------------------------
    def action_space(self) -> spaces.Box:
        return spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)

    def observation_space(self) -> spaces.Dict:
        entries = dict(super().observation_space().spaces)
        del entries["wrist_pos"], entries["wrist_quat"]
        entries["grip"] = spaces.Box(0.0, 1.0, shape=(1,), dtype=np.float32)
        entries["tilt"] = spaces.Box(-MAX_TILT, MAX_TILT, shape=(2,), dtype=np.float32)
        entries["fragile"] = spaces.Box(0.0, 1.0, shape=(1,), dtype=np.float32)
        return spaces.Dict(entries)

    def observation(self) -> dict[str, np.ndarray]:
        obs = self.hand_observation(self.sim.effort() / (self.sim.max_force() * (GRIP_NOMINAL + GRIP_SPAN)))
        self.add_object_observation(obs)
        grip = self._grip.fraction / (GRIP_NOMINAL + GRIP_SPAN)
        obs["grip"] = np.array([grip], dtype=np.float32)
        obs["tilt"] = self._tilt.astype(np.float32)
        obs["fragile"] = np.array([float(self._fragile)], dtype=np.float32)
        return obs

    # -- episode ------------------------------------------------------------------------
    def initialize_episode(self, rng: np.random.Generator) -> None:
        """Draw episodes until the scripted grasp lifts the object (see the class doc)."""
        super().initialize_episode(rng)
        draws = 1
        while self._preroll_error or (not self._lifted_at_start and draws < MAX_DRAWS):
            if draws == MAX_DIVERGED_DRAWS:
                raise RuntimeError(f"the scripted grasp diverged in {draws} draws in a row: {self._preroll_error}")
            super().initialize_episode(rng)
            draws += 1
        self._draws = draws
        self.episode["draws"] = draws
        self.episode["lifted_at_start"] = self._lifted_at_start

    def initial_wrist(self, object_name: str, rng: np.random.Generator) -> dict[str, Any]:
        return GraspLift.initial_wrist(self, object_name, rng)  # the same start as GraspLift-v0

    def start(self, rng: np.random.Generator) -> None:
        self._fragile = bool(rng.random() < FRAGILE_PROBABILITY)
        self._grip = self.make_grip()
        self._tilt = np.zeros(2)
        load = None
        if self.scenario.added_mass is not None:
            delay = float(rng.uniform(*self.load_delay))
            load = HangingLoad(self.scenario.added_mass, delay, self.load_ramp)
            self.episode["scenario_params"]["load_delay"] = delay
            self.sim.perturbations.append(load)
        self.sim.perturbations.append(self._grip)  # last: scales whatever limit is set
        script = ScriptedGrasp(self.options.grasp, self.control_dt, ScriptedGraspConfig(approach_speed=0.25, close_duration=0.7))
        clock = LiftOffClock()
        clock.since_lift_off(self.sim)
        rest = clock.rest_height
        self._lifted_at_start = False
        self._reset_steps = 0
        self._preroll_error = ""
        while self._reset_steps * self.control_dt < PREROLL_TIME:
            action = script(None)
            move_wrist(self.sim, action[:6])
            self.sim.set_effort_limit(1.0)
            try:
                self.sim.step(0.5 * (action[6] + 1.0))
            except PhysicsError as error:
                self._preroll_error = str(error)
                return
            self._reset_steps += 1
            self.labels = self.labeler.update(self.sim)
            touched, on_table = self.sim.touch()
            if touched and not on_table and self.sim.object_com_height() - rest >= HANDOVER_RISE:
                self._lifted_at_start = True
                break
        if load is not None:
            load.start = self.sim.time
        self._carry_left = CARRY_HEIGHT
        self._handover_quat = self.sim.wrist_target()[1]
        self._reference = self.sim.object_in_palm()
        self._steps = 0
        self._max_slip = 0.0
        self._max_force = 0.0
        self._effort_sum = 0.0
        self._dropped = self._crushed = self._success = False

    def before_step(self, action: np.ndarray) -> float:
        self._grip.command(GRIP_NOMINAL + GRIP_SPAN * float(action[0]))
        rate = action[1:3] * TILT_SPEED * self.control_dt
        new_tilt = np.clip(self._tilt + rate, -MAX_TILT, MAX_TILT)
        rate, self._tilt = new_tilt - self._tilt, new_tilt
        rise = min(self._carry_left, CARRY_SPEED * self.control_dt)
        self._carry_left -= rise
        velocity = np.zeros(6)
        velocity[2] = rise / (MAX_WRIST_SPEED * self.control_dt)
        velocity[3:5] = rate / (MAX_WRIST_ROTATION_SPEED * self.control_dt)
        move_wrist(self.sim, velocity)
        self.sim.set_effort_limit(1.0)  # the scenario's sag and the grip act on the nominal limit
        return 1.0

    def evaluate(self, action: np.ndarray) -> tuple[dict[str, float], bool, dict[str, Any]]:
        self._steps += 1
        touched, on_table = self.sim.touch()
        slip = norm(self.sim.object_in_palm() - self._reference)
        self._max_slip = max(self._max_slip, slip)
        dropped = not touched or on_table or slip > LOST_DISTANCE
        force = self.sim.hand_normal_force()
        self._max_force = max(self._max_force, force)
        crushed = self._fragile and self.crushes(force) and not dropped
        effort = self.sim.effort() / self.sim.max_force()
        self._effort_sum += effort
        success = not (dropped or crushed) and self._steps >= self.episode_steps
        self._dropped, self._crushed, self._success = dropped, crushed, success
        terms = {
            "hold": rewards.hold(not dropped),
            "effort": rewards.effort_cost(effort),
            "drop": rewards.drop(dropped, penalty=100.0),
            "crush": rewards.crush(crushed),
        }
        return terms, bool(dropped or crushed or success), self._task_info(force, effort)

    def make_grip(self) -> GripLimit:
        """The episode's grip perturbation."""
        return GripLimit()

    def crushes(self, force: float) -> bool:
        """Whether a fragile object breaks under this step's total hand normal force (N)."""
        return force > CRUSH_FORCE

    def _task_info(self, force: float, effort: float) -> dict[str, Any]:
        return {
            "fragile": self._fragile,
            "draws": self._draws,
            "lifted_at_start": self._lifted_at_start,
            "reset_steps": self._reset_steps,
            "normal_force": force,
            "max_normal_force": self._max_force,
            "effort": effort,
            "mean_effort": self._effort_sum / max(self._steps, 1),
            "max_slip": 1000.0 * self._max_slip,
            "dropped": self._dropped,
            "crushed": self._crushed,
            "is_success": self._success,
        }

    def failure_info(self) -> dict[str, Any]:
        return {**self._task_info(0.0, 0.0), "is_success": False}
