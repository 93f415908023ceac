"""``softgrasp/DualArmRecovery-v0`` and ``-v1``: a second arm catches an object slipping out
of the first hand (Averta et al. 2021), with no Gymnasium code.

:class:`DualArmRecovery` is one task with two agents: the ``holder`` (the hand that wears
the glove and holds the object) and the ``helper`` (the second arm). The Gymnasium env
(:mod:`softgrasp_gym.envs.dual_arm_recovery`) makes the helper the agent and runs the holder
by the protocol (nominal grip, wrist still); the PettingZoo env
(:mod:`softgrasp_gym.multiagent`) lets a policy drive each.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Mapping
from typing import Any

import mujoco
import numpy as np
from gymnasium import spaces

from softgrasp_gym.controllers.scripted import (
    APPROACH_DIRECTIONS,
    APPROACH_HEIGHT,
    ScriptedGrasp,
    ScriptedGraspConfig,
    grasp_for,
)
from softgrasp_gym.controllers.wrist import (
    MAX_WRIST_ROTATION_SPEED,
    MAX_WRIST_SPEED,
    WORKSPACE_HIGH,
    WORKSPACE_LOW,
    move_wrist,
)
from softgrasp_gym.models.mounts import ArmMount
from softgrasp_gym.models.scene import Manipulator, SceneBlueprint
from softgrasp_gym.physics.labels import GraspLabeler
from softgrasp_gym.physics.primitive_labels import PrimitiveLabeler
from softgrasp_gym.physics.scenarios import LiftOffClock, ScenarioSpec
from softgrasp_gym.sim import GraspSimulation, ObjectPlacement, PhysicsError
from softgrasp_gym.tasks import rewards
from softgrasp_gym.tasks.base import draw_episode, set_up_perturbations
from softgrasp_gym.tasks.grasp_lift import START_XY_NOISE, START_YAW_NOISE
from softgrasp_gym.tasks.options import TaskOptions
from softgrasp_gym.tasks.slip_hold import HangingLoad

HOLDER, HELPER = "holder", "helper"
AGENTS = (HOLDER, HELPER)
#: The holder's arm stands where the single-arm tasks put it; the helper faces it across the
#: table, its base 0.1 m below the table top. Palm up, a Panda on the wrist bracket has its
#: wrist links 0.2 m below its palm: measured, its palm must be 0.25 m above the table for
#: them to clear it, and from a base at the table's height it cannot hold its palm up there
#: above the table's centre.
HOLDER_MOUNT = ArmMount(base_pos=(-0.65, 0.0, 0.0))
HELPER_MOUNT = ArmMount(base_pos=(0.65, 0.0, -0.1), base_yaw=float(np.pi))
#: The helper's palm-up orientation (wxyz): palm normal up, fingers towards the holder (-x).
PALM_UP = np.array([0.0, 0.0, 1.0, 0.0])
HOME_PALM = np.array([0.28, 0.0, 0.28])  # m: the helper's palm centre while it waits
#: Default objects: the handles the protocol's grasp (top for the sphere, lateral for the
#: cylinder) lifts on the arm (measured: the smooth sphere slips out during the lift).
DEFAULT_OBJECTS = ("handle_sphere_rough", "handle_cylinder_rough", "handle_cylinder_smooth")
#: Default failures, drawn uniformly: none (a success trial), a sagging motor, a sagging motor
#: while the other arm pulls the object sideways (the handles carry the paper's 200-700 g).
DEFAULT_SCENARIOS = ("none", "weak_closure", "sag_pull")
#: Scenario ranges of this task, pinned here (ScenarioSpec's defaults may change), measured on
#: physics v1. Failures start once the holder has carried the object up (1.5 s after lift-off):
#: the motor sags to 0.5-20 % over 1.5-3 s from 1.5-2.5 s after lift-off (the depths at which
#: the rough sphere's top grasp and the cylinders' lateral grasps stop holding lie in it), the
#: other arm pulls with up to 40 N from 1.5-4 s after lift-off, its grip a 2 kN/m spring (an
#: arm's Cartesian impedance), or a 0.5-1 kg load hangs on (``mass``, LOAD_DELAY).
DEFAULT_SCENARIO_SPEC = ScenarioSpec(
    tether_length=(0.02, 0.06),
    added_mass=(0.5, 1.0),
    pull_delay=(1.5, 4.0),
    pull_force=(0.0, 40.0),
    pull_ramp=0.5,
    pull_angles=None,
    pull_stiffness=2000.0,
    weak_effort=(0.005, 0.2),
    weak_delay=(1.5, 2.5),
    weak_ramp=(1.5, 3.0),
)
EPISODE_STEPS = 770  # 11 s at 70 Hz after the hand-over: time for a slip, a regrasp and 3 s of holding
HANDOVER_RISE = 0.02  # m of object rise in the hand that ends the holder's pre-roll
PREROLL_TIME = 2.0  # s the scripted grasp gets to lift the object (it takes ~1.6 s)
#: The holder's scripted grasp: SlipHold's quick closure, approaching at 0.1 m/s (on the arm,
#: at 0.25 m/s the thumb strikes the table and the top grasp pushes the sphere away: measured,
#: 0 of 3 lifts, 3 of 3 at 0.1 m/s).
HOLDER_GRASP = ScriptedGraspConfig(approach_speed=0.1, close_duration=0.7)
MAX_DRAWS = 3  # episodes drawn until the holder lifts the object
MAX_DIVERGED_DRAWS = 10  # a draw whose pre-roll diverges is always redrawn, up to this many
#: m the holder keeps lifting after the hand-over (the helper's palm, up, fits under the
#: object 0.25 m above the table) ...
CARRY_HEIGHT = 0.30
CARRY_SPEED = 0.2  # m/s ... at this speed, then holds still
GRIP_SPAN = 0.5  # holder grip action +-1: the force limit at 1.5x / 0.5x nominal
MAX_TILT = 0.3  # rad, per world axis (x, y) from the hand-over orientation
TILT_SPEED = 0.5  # rad/s at |tilt action| = 1
LOAD_DELAY = (1.5, 3.0)  # s after the hand-over at which the ``mass`` load starts to hang
LEFT_TABLE = -0.05  # m: an object this far below the table top has fallen off it
REGRASP_HOLD = 3.0  # s the helper must have held the object at the end for a regrasp
AWAY_WEIGHT = 0.5  # reward per step lost with the helper's palm AWAY_SCALE or more from home
AWAY_SCALE = 0.3  # m
DROP_PENALTY = 100.0
SQUEEZE_WEIGHT = 0.3  # team reward per step per nominal force limit of squeeze above the protocol's
INTERVENTION_DISTANCE = 0.05  # m from home beyond which the helper counts as having intervened
#: The holder's action in the protocol: nominal grip, no tilt.
HOLDER_PROTOCOL = np.zeros(3)
#: The helper's action that keeps it waiting at home: no motion, hand open.
HELPER_HOME = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0])


@dataclasses.dataclass(frozen=True)
class _HolderFirst(SceneBlueprint):
    """A two-arm scene's names: a manipulator asked for by no name is the holder."""

    def manipulator(self, name: str | None = None):
        return super().manipulator(HOLDER if name is None else name)


class DualArmSimulation(GraspSimulation):
    """The two-arm scene's simulation core: an accessor given no hand means the holder (the
    hand that holds the object and whose glove the env observes), so single-hand code (the
    failure scenarios, the labeller, the contact models) acts on the holder's grasp; the
    helper is always named."""

    def compiled(self, object_types):
        compiled = super().compiled(object_types)
        if not isinstance(compiled.blueprint, _HolderFirst):
            fields = {f.name: getattr(compiled.blueprint, f.name) for f in dataclasses.fields(SceneBlueprint)}
            compiled.blueprint = _HolderFirst(**fields)
        return compiled

    def _hand(self, name: str | None):
        return super()._hand(HOLDER if name is None else name)

    @property
    def glove(self):
        return self.gloves[HOLDER]


class HolderGrip:
    """The holder's grip action: scales its force limit after any sag of the scenario."""

    def __init__(self) -> None:
        self.fraction = 1.0

    def apply(self, sim) -> None:
        sim.set_effort_limit(sim.effort_limit(HOLDER) * self.fraction, HOLDER)


def _rotation(quat: np.ndarray) -> np.ndarray:
    matrix = np.empty(9)
    mujoco.mju_quat2Mat(matrix, np.asarray(quat, dtype=float))
    return matrix.reshape(3, 3)


class DualArmRecovery:
    """Catch an object slipping from one hand with a second arm (Averta et al. 2021).

    Two Panda-like arms with a hand each face each other across the table (``mount="panda"``,
    the default: the holder's base 0.65 m behind the object, as in the single-arm tasks; the
    helper's 0.65 m in front, 0.1 m below the table top so that it can hold its palm up; an
    ``ArmMount`` gives the arms' model, control and impedance, the task their bases;
    ``mount="floating"``: two floating wrists). Both hands wear the glove (``imu_layout``,
    default ``averta17``); the holder's is observed. Each episode starts from a settled,
    lifted grasp: after the 0.3 s settle, the holder's scripted grasp (the grasp the papers
    use for the object: lateral if it is 75 mm tall or more, top otherwise; ``grasp`` is not
    used) approaches at 0.1 m/s, closes on the object at the nominal grip and lifts it until it
    rose 2 cm in the hand (about 110 steps), while the helper waits at its home pose, palm up,
    0.28 m in front of the object and 0.28 m above the table. If the object is not lifted
    within 2 s the episode is redrawn (object, mass,
    friction, scenario), at most 3 draws (``info["draws"]``; a third failure hands over anyway,
    ``info["lifted_at_start"]`` False); a pre-roll that diverges is always redrawn
    (``RuntimeError`` after 10 in a row). After the hand-over the holder keeps lifting 30 cm at
    20 cm/s (the helper's palm, up, fits under the object only 0.25 m above the table) and holds
    still, while a failure develops (``scenario``): ``weak_closure`` (its motor sags to 0.5-20 %
    over 1.5-3 s, from 1.5-2.5 s after lift-off), ``sag_pull`` (the same sag while the other arm
    pulls the object sideways with up to 40 N from 1.5-4 s after lift-off, its grip a 2 kN/m
    spring), or ``none``; ``mass`` (a 0.5-1 kg load hung on 1.5-3 s after the hand-over) and
    ``pull`` alone are available. The episode lasts 770 steps (11 s) unless the object drops:
    time for a slip to develop, a regrasp and 3 s of holding.

    Defaults (any ``gym.make`` option overrides them): ``physics="v1"`` (v0's; v1 pins ``"v2"``),
    ``mount="panda"``,
    ``imu_layout="averta17"``, ``objects=DEFAULT_OBJECTS`` (the rough sphere, top grasp; the
    rough and smooth cylinders, lateral grasp: the handles the holder lifts; the smooth sphere
    slips out during the lift), handles' mass plus 200-700 g (``mass_range`` overrides it),
    ``scenario=DEFAULT_SCENARIOS``, ``scenario_spec=DEFAULT_SCENARIO_SPEC``. The everyday
    variant of the paper: ``objects="everyday", scenario="weak_closure", mass_range=(0.2, 0.7)``.

    Agents and action spaces (all ``float32`` in ``[-1, 1]``, clipped; NaN, inf or a wrong
    shape raise ``ValueError``):
        ``helper``: ``Box(-1, 1, (7,))``: wrist linear velocity (3, world frame, 1 = 0.25 m/s),
        angular velocity (3, 1 = 1.5 rad/s), closure reference (-1 open, +1 closed), as in
        GraspLift-v0. ``holder``: ``Box(-1, 1, (3,))``: ``[grip, tilt_x, tilt_y]``; ``grip``
        sets its motor's force limit to ``1 + 0.5 grip`` times nominal (after the scenario's
        sag), the tilts are wrist angular velocities about world x and y (1 = 0.5 rad/s),
        within +-0.3 rad of the hand-over orientation. ``HOLDER_PROTOCOL`` (zeros) is the
        protocol's holder, ``HELPER_HOME`` keeps the helper waiting.

    Observation spaces (``Dict``, ``float32``):
        ``helper``: ``imu`` ``(imu_window, n_imu, 6)`` (the holder's glove window, as
        GraspLift-v0's), ``closure``, ``effort`` (its motor force / maximum), ``wrist_pos``
        (m, world), ``wrist_quat`` (wxyz), ``palm_pos`` (its palm centre, m), ``palm_force``
        (N, the touch sensor ``helper/palm_touch`` on its palm's inner face), ``wrist_wrench``
        (its wrist force/torque sensor, N and N m, palm frame), ``holder_ee_pos`` (the holder's
        palm centre, m) and ``holder_ee_quat`` (the holder's wrist orientation).
        ``holder``: ``imu``, ``closure``, ``effort`` (motor force / 1.5x nominal), ``grip``
        (commanded limit / 1.5x nominal), ``tilt`` (rad, (2,)). With ``privileged=True`` both
        add ``object_pos`` and ``object_quat``.

    Reward (the helper's in the Gymnasium env, the team's in the PettingZoo env; the sum of
    ``info["reward_terms"]``): ``hold`` (+1 per step the object is off the table in a hand),
    ``drop`` (-100 once), ``away`` (-0.5 x the helper palm's distance from home / 0.3 m,
    capped at -0.5 per step: helping has a price) and, in the team reward only, ``squeeze``
    (-0.3 per step per nominal force limit the holder squeezes above the protocol's grip).

    Termination: ``terminated`` on a drop (the object touches the table after the hand-over,
    or falls off it) and after 770 steps (``info["is_success"]``: the object is held, off the
    table, in either hand or both, and never touched the table); ``truncated`` on a physics
    error (``info["physics_error"]``) or by the registry's time limit (800 steps).

    Info: ``object``, ``mass``, ``friction``, ``scenario``, ``scenario_params``, ``grasp``,
    ``draws``, ``lifted_at_start``, ``time`` (s since the reset's settle, as every task),
    ``imu_clean`` (the holder's noise-free sample), ``labels`` (the holder's ground truth:
    ``phase``, ``slipping``, ``slip_onset``, ``drop_time``, ``slip_direction``,
    ``action_primitive``; and the helper's ``helper_action_primitive``: DeepDynamicHand
    primitives, :mod:`softgrasp_gym.physics.primitive_labels`),
    ``reward_terms``, ``held_by`` (``"holder"``, ``"helper"``, ``"both"`` or ``None``),
    ``palm_force`` (N), ``away`` (m), ``intervened`` (the helper's palm went 5 cm from
    home), ``helper_contact_time`` (s, the helper's first touch of the object, ``None``
    before), ``helper_hold_time`` (s the helper has held the object without a break, up to
    now), ``dropped``, ``regrasped`` (a success with the helper holding for the last 3 s),
    ``is_success``; at the end ``trial`` (the holder's whole-trial labels: ``class3``,
    ``failed``, ``onset_time``, ``drop_time``, ``direction``).

    Version history:
        v0: first release, on physics v1 (``physics="v1"`` by default,
            :mod:`softgrasp_gym.physics.versions`: the SoftHand's drive resists being
            backdriven, the pads' friction rises with the sliding speed and is set from the
            holder's contacts, 4 substeps without a noslip pass, the implicit integrator;
            MuJoCo 4.0, 70 Hz control). ``physics="v0"`` runs the first physics.
        v1: v0's task on physics v2 (``physics="v2"``): v1's with compliant pads, contacts a
            third as stiff, so that a grasp that loses its hold lets go over seconds and the
            helper has time to catch the object. v0 stays on physics v1, unchanged.
    """

    reward_terms = ("hold", "drop", "away")
    team_reward_terms = ("hold", "drop", "away", "squeeze")
    option_defaults = {
        "physics": "v1",
        "mount": "panda",
        "imu_layout": "averta17",
        "objects": DEFAULT_OBJECTS,
        "scenario": DEFAULT_SCENARIOS,
        "scenario_spec": DEFAULT_SCENARIO_SPEC,
    }

    def __init__(self, options: TaskOptions) -> None:
        self.options = options
        hand = options.hand_builder()
        mounts = {HOLDER: options.mount, HELPER: options.mount}
        if isinstance(options.mount, ArmMount):  # the arms stand on either side of the table
            mounts = {HOLDER: _placed(options.mount, HOLDER_MOUNT), HELPER: _placed(options.mount, HELPER_MOUNT)}
        self.sim = DualArmSimulation(
            manipulators=[
                Manipulator(HOLDER, hand, mounts[HOLDER]),
                Manipulator(HELPER, hand, mounts[HELPER], palm_touch=True),
            ],
            imu_layout=options.imu_layout,
            scene=options.scene,
            noise=options.noise_spec,
            imu_window=options.imu_window,
        )
        self.control_dt = self.sim.control_dt
        compiled = self.sim.compiled(options.objects[0])
        self.n_imu = len(compiled.blueprint.manipulator(HOLDER).imu_sites)
        self.palm_offset = _palm_offset(compiled.model, compiled.blueprint.manipulator(HELPER))
        self.labeler = GraspLabeler(options.labels)
        self.primitive_labelers = {hand: PrimitiveLabeler(hand=hand) for hand in AGENTS}
        self.labels: dict[str, Any] = {}
        self.episode: dict[str, Any] = {}
        self.scenario = None

    # -- spaces -------------------------------------------------------------------------
    def action_space(self) -> spaces.Box:
        """The Gymnasium env's agent: the helper."""
        return self.agent_action_spaces()[HELPER]

    def observation_space(self) -> spaces.Dict:
        return self.agent_observation_spaces()[HELPER]

    def agent_action_spaces(self) -> dict[str, spaces.Box]:
        return {
            HOLDER: spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32),
            HELPER: spaces.Box(-1.0, 1.0, shape=(7,), dtype=np.float32),
        }

    def agent_observation_spaces(self) -> dict[str, spaces.Dict]:
        box = functools.partial(spaces.Box, dtype=np.float32)
        unit = box(0.0, 1.0, shape=(1,))
        position = box((WORKSPACE_LOW - 0.1).astype(np.float32), (WORKSPACE_HIGH + 0.1).astype(np.float32))
        shared = {"imu": box(-np.inf, np.inf, shape=(self.options.imu_window, self.n_imu, 6))}
        if self.options.privileged:
            shared["object_pos"] = box(-np.inf, np.inf, shape=(3,))
            shared["object_quat"] = box(-1.0, 1.0, shape=(4,))
        helper = {
            "closure": unit,
            "effort": unit,
            "wrist_pos": position,
            "wrist_quat": box(-1.0, 1.0, shape=(4,)),
            "palm_pos": position,
            "palm_force": box(0.0, np.inf, shape=(1,)),
            "wrist_wrench": box(-np.inf, np.inf, shape=(6,)),
            "holder_ee_pos": position,
            "holder_ee_quat": box(-1.0, 1.0, shape=(4,)),
        }
        holder = {"closure": unit, "effort": unit, "grip": unit, "tilt": box(-MAX_TILT, MAX_TILT, shape=(2,))}
        return {HOLDER: spaces.Dict({**shared, **holder}), HELPER: spaces.Dict({**shared, **helper})}

    # -- episode ------------------------------------------------------------------------
    def initialize_episode(self, rng: np.random.Generator) -> None:
        """Draw episodes until the holder lifts the object (see the class doc)."""
        draws = diverged = 0
        while True:
            self._draw(rng)
            draws += 1
            if self._preroll_error:
                diverged += 1
                if diverged == MAX_DIVERGED_DRAWS:
                    raise RuntimeError(f"the holder's grasp diverged in {diverged} draws in a row: {self._preroll_error}")
                continue
            diverged = 0
            if self._lifted_at_start or draws >= MAX_DRAWS:
                break
        self.episode["draws"] = draws
        self.episode["lifted_at_start"] = self._lifted_at_start

    def _draw(self, rng: np.random.Generator) -> None:
        options = self.options
        object_name, mass, friction, scenario = draw_episode(options, rng)
        grasp = grasp_for(object_name)
        wrist, yaw = self._holder_start(object_name, grasp, rng)
        home = (HOME_PALM - _rotation(PALM_UP) @ self.palm_offset, PALM_UP)
        self.sim.reset(rng, [ObjectPlacement(object_name, mass, friction, yaw=yaw)], {HOLDER: wrist, HELPER: home})
        set_up_perturbations(self.sim, scenario, options, rng)  # on the holder's grasp (DualArmSimulation)
        self.labeler.reset()
        for labeler in self.primitive_labelers.values():
            labeler.reset()
        self.labels = self.labeler.update(self.sim)
        self.scenario = scenario
        self.episode = {
            "object": object_name,
            "mass": mass,
            "friction": friction,
            "scenario": scenario.name,
            "scenario_params": scenario.as_dict(),
            "grasp": grasp,
        }
        self._start(rng, grasp)

    def _holder_start(self, object_name: str, grasp: str, rng: np.random.Generator):
        """The holder's wrist pose at the start of its approach and the object's yaw (as GraspLift-v0)."""
        blueprint = self.sim.compiled(object_name).blueprint
        offset, quat = blueprint.manipulator(HOLDER).hand.approach_offsets[grasp]
        point = np.asarray(blueprint.obj.grasp_point if grasp == "top" else blueprint.obj.lateral_point)
        yaw = float(rng.uniform(-START_YAW_NOISE, START_YAW_NOISE))
        jitter = rng.uniform(-START_XY_NOISE, START_XY_NOISE, size=3)
        jitter -= APPROACH_DIRECTIONS[grasp] * (jitter @ APPROACH_DIRECTIONS[grasp])
        pos = point + np.asarray(offset) - APPROACH_HEIGHT * APPROACH_DIRECTIONS[grasp] + jitter
        return (pos, np.asarray(quat, dtype=float)), yaw

    def _start(self, rng: np.random.Generator, grasp: str) -> None:
        """The holder's pre-roll: the scripted grasp until the object rose 2 cm in the hand."""
        sim = self.sim
        load = None
        if self.scenario.added_mass is not None:
            delay = float(rng.uniform(*LOAD_DELAY))
            load = HangingLoad(self.scenario.added_mass, delay)
            self.episode["scenario_params"]["load_delay"] = delay
            sim.perturbations.append(load)
        self._grip = HolderGrip()
        sim.perturbations.append(self._grip)  # last: scales whatever limit the scenario set
        script = ScriptedGrasp(grasp, self.control_dt, HOLDER_GRASP)
        clock = LiftOffClock()
        clock.since_lift_off(self.sim)
        self._lifted_at_start = False
        self._preroll_error = ""
        steps = 0
        while steps * self.control_dt < PREROLL_TIME:
            action = script(None)
            move_wrist(sim, action[:6], HOLDER)
            sim.set_effort_limit(1.0, HOLDER)
            try:
                sim.step({HOLDER: 0.5 * (action[6] + 1.0), HELPER: 0.0})
            except PhysicsError as error:
                self._preroll_error = str(error)
                return
            steps += 1
            self.labels = self.labeler.update(self.sim)
            touched, on_table = sim.touch(HOLDER)
            if touched and not on_table and sim.object_com_height() - clock.rest_height >= HANDOVER_RISE:
                self._lifted_at_start = True
                break
        if load is not None:
            load.start = sim.time
        self.episode["reset_steps"] = steps
        self._carry_left = CARRY_HEIGHT if self._lifted_at_start else 0.0
        self._tilt = np.zeros(2)
        self._home = sim.wrist_target(HELPER)
        self._steps = 0
        self._dropped = not self._lifted_at_start
        self._helper_contact: float | None = None
        self._helper_hold_steps = 0
        self._intervened = False
        self._away = 0.0
        self._success = self._regrasped = False
        self._held_by: str | None = HOLDER if self._lifted_at_start else None

    # -- steps --------------------------------------------------------------------------
    def before_step(self, action: np.ndarray) -> dict[str, float]:
        """The Gymnasium env's step: the helper acts, the holder follows the protocol."""
        return self.before_agents_step({HOLDER: HOLDER_PROTOCOL, HELPER: action})

    def before_agents_step(self, actions: Mapping[str, np.ndarray]) -> dict[str, float]:
        """Act on both wrists and grips; return each hand's closure command in [0, 1]."""
        holder, helper = actions[HOLDER], actions[HELPER]
        self._grip.fraction = 1.0 + GRIP_SPAN * float(holder[0])
        rate = np.asarray(holder[1:3], dtype=float) * TILT_SPEED * self.control_dt
        new_tilt = np.clip(self._tilt + rate, -MAX_TILT, MAX_TILT)
        rate, self._tilt = new_tilt - self._tilt, new_tilt
        rise = min(self._carry_left, CARRY_SPEED * self.control_dt)
        self._carry_left -= rise
        velocity = np.zeros(6)
        velocity[2] = rise / (MAX_WRIST_SPEED * self.control_dt)
        velocity[3:5] = rate / (MAX_WRIST_ROTATION_SPEED * self.control_dt)
        move_wrist(self.sim, velocity, HOLDER)
        self.sim.set_effort_limit(1.0, HOLDER)  # the scenario's sag and the grip act on the nominal limit
        move_wrist(self.sim, np.asarray(helper[:6], dtype=float), HELPER)
        return {HOLDER: 1.0, HELPER: 0.5 * (float(helper[6]) + 1.0)}

    def after_step(self) -> None:
        """Label the new sample (the holder's grasp)."""
        self.labels = self.labeler.update(self.sim)

    def evaluate(self, action: np.ndarray) -> tuple[dict[str, float], bool, dict[str, Any]]:
        """The helper's reward terms, termination and task info after a step."""
        terms, done, info = self.evaluate_agents()
        return {name: terms[name] for name in self.reward_terms}, done, info

    def evaluate_agents(self) -> tuple[dict[str, float], bool, dict[str, Any]]:
        """The team's reward terms (``team_reward_terms``), termination and task info."""
        sim = self.sim
        self._steps += 1
        holder_touch, on_table = sim.touch(HOLDER)
        helper_touch, _ = sim.touch(HELPER)
        dropped = on_table or sim.object_com_height() < LEFT_TABLE
        self._dropped = self._dropped or dropped
        in_holder, in_helper = holder_touch and not on_table, helper_touch and not on_table
        self._held_by = {(True, True): "both", (True, False): HOLDER, (False, True): HELPER}.get((in_holder, in_helper))
        if in_helper and self._helper_contact is None:
            self._helper_contact = sim.time
        self._helper_hold_steps = self._helper_hold_steps + 1 if in_helper else 0
        palm, _ = sim.palm_frame(HELPER)
        home_palm = self._home[0] + _rotation(self._home[1]) @ self.palm_offset
        self._away = float(np.linalg.norm(palm - home_palm))
        self._intervened = self._intervened or self._away > INTERVENTION_DISTANCE
        done = self._dropped or self._steps >= EPISODE_STEPS
        held = self._held_by is not None
        self._success = done and held and not self._dropped
        self._regrasped = self._success and self._helper_hold_steps * self.control_dt >= REGRASP_HOLD - 1e-9
        squeeze = max(0.0, self._grip.fraction - 1.0)
        terms = {
            "hold": rewards.hold(held and not self._dropped),
            "drop": rewards.drop(dropped, penalty=DROP_PENALTY),
            "away": -AWAY_WEIGHT * min(1.0, self._away / AWAY_SCALE),
            "squeeze": -SQUEEZE_WEIGHT * squeeze,
        }
        info = self._task_info()
        if done:
            info["trial"] = self._trial(in_holder)
        return terms, bool(done), info

    def _trial(self, in_holder: bool) -> dict[str, Any]:
        labels = self.labeler.finish(held_at_end=in_holder)
        return {"class3": labels.class3, "failed": labels.failed, "onset_time": labels.onset_time,
                "drop_time": labels.drop_time, "direction": labels.direction}

    def _task_info(self) -> dict[str, Any]:
        return {
            "draws": self.episode["draws"],
            "lifted_at_start": self._lifted_at_start,
            "held_by": self._held_by,
            "palm_force": self.palm_force(),
            "away": self._away,
            "intervened": self._intervened,
            "helper_contact_time": self._helper_contact,
            "helper_hold_time": self._helper_hold_steps * self.control_dt,
            "dropped": self._dropped,
            "regrasped": self._regrasped,
            "is_success": self._success,
        }

    def failure_info(self) -> dict[str, Any]:
        """Task info when an episode ends on a physics error."""
        return {**self._task_info(), "is_success": False, "regrasped": False}

    # -- readings -----------------------------------------------------------------------
    def palm_force(self) -> float:
        """The helper's palm touch sensor (N)."""
        sensor = self.sim.model.sensor(self.sim.blueprint.manipulator(HELPER).touch_sensor)
        return float(self.sim.data.sensordata[sensor.adr[0]])

    def observation(self) -> dict[str, np.ndarray]:
        """The Gymnasium env's observation: the helper's."""
        return self.agent_observations()[HELPER]

    def agent_observations(self) -> dict[str, dict[str, np.ndarray]]:
        sim = self.sim
        f32 = functools.partial(np.asarray, dtype=np.float32)
        low, high = WORKSPACE_LOW - 0.1, WORKSPACE_HIGH + 0.1
        shared = {"imu": sim.gloves[HOLDER].observation()}
        if self.options.privileged:
            obj_pos, obj_quat = sim.object_pose()
            shared["object_pos"], shared["object_quat"] = f32(obj_pos), f32(obj_quat)
        wrist_pos, wrist_quat = sim.wrist_pose(HELPER)
        palm_pos, _ = sim.palm_frame(HELPER)
        holder_palm, _ = sim.palm_frame(HOLDER)
        helper = {
            "closure": f32([sim.closure(HELPER)]),
            "effort": f32([np.clip(sim.effort(HELPER) / sim.max_force(HELPER), 0.0, 1.0)]),
            "wrist_pos": f32(np.clip(wrist_pos, low, high)),
            "wrist_quat": f32(wrist_quat),
            "palm_pos": f32(np.clip(palm_pos, low, high)),
            "palm_force": f32([self.palm_force()]),
            "wrist_wrench": f32(sim.wrist_wrench(HELPER)),
            "holder_ee_pos": f32(np.clip(holder_palm, low, high)),
            "holder_ee_quat": f32(sim.wrist_pose(HOLDER)[1]),
        }
        full = sim.max_force(HOLDER) * (1.0 + GRIP_SPAN)
        holder = {
            "closure": f32([sim.closure(HOLDER)]),
            "effort": f32([np.clip(sim.effort(HOLDER) / full, 0.0, 1.0)]),
            "grip": f32([self._grip.fraction / (1.0 + GRIP_SPAN)]),
            "tilt": f32(self._tilt),
        }
        copies = {key: value.copy() for key, value in shared.items()}  # the agents share no array
        return {HOLDER: {**copies, **holder}, HELPER: {**shared, **helper}}

    def info(self, extra: dict[str, Any]) -> dict[str, Any]:
        return {
            **self.episode,
            "scenario_params": dict(self.episode["scenario_params"]),  # infos share nothing
            "time": self.sim.time,
            "imu_clean": self.sim.gloves[HOLDER].clean.copy(),
            "labels": {
                **self.labels,
                "action_primitive": self.primitive_labelers[HOLDER].update(self.sim),
                "helper_action_primitive": self.primitive_labelers[HELPER].update(self.sim),
            },
            **extra,
        }


def _placed(mount: ArmMount, where: ArmMount) -> ArmMount:
    """``mount`` (the arm, its control and impedance) with ``where``'s base pose."""
    return dataclasses.replace(mount, base_pos=where.base_pos, base_yaw=where.base_yaw)


def _palm_offset(model: mujoco.MjModel, manipulator) -> np.ndarray:
    """The palm centre in the wrist frame (m): fixed, the palm is rigid on the wrist."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    wrist = model.body(manipulator.mount.wrist_body).id
    site = model.site(manipulator.hand.palm_site).id
    rotation = data.xmat[wrist].reshape(3, 3)
    return rotation.T @ (data.site_xpos[site] - data.xpos[wrist])
