"""``softgrasp/GraspLift-v0`` on MuJoCo Warp: ``num_envs`` worlds stepped as one batch."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from softgrasp_gym.batched.model import check_device, require_warp, warp_model
from softgrasp_gym.controllers.wrist import (
    MAX_TARGET_LEAD,
    MAX_WRIST_ROTATION_SPEED,
    MAX_WRIST_SPEED,
    WORKSPACE_HIGH,
    WORKSPACE_LOW,
)
from softgrasp_gym.models.objects import OBJECTS
from softgrasp_gym.sim.core import MAX_OBJECT_SPEED, MAX_OBJECT_SPIN
from softgrasp_gym.tasks.grasp_lift import HOLD_DURATION, LIFT_TARGET

ENV_ID = "softgrasp/GraspLift-v0"
#: options the batched variant fixes (see :class:`BatchedGraspLift`), with the values it needs
FIXED = {"imu_noise": False, "slip_vibration": False, "scenario": "none", "mount": "floating"}
#: GraspLift-v0 options the batched variant passes through to the task unchanged
PASSED = ("hand", "imu_layout", "grasp", "imu_window", "privileged", "scene")
#: MjData fields that make a world's state (written at a reset, the outputs are recomputed)
STATE = ("qpos", "qvel", "act", "ctrl", "mocap_pos", "mocap_quat", "qacc_warmstart", "xpos", "xquat")


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Batched Hamilton product of wxyz quaternions, ``(..., 4)``."""
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw], axis=-1)


def rotate_quats(quat: np.ndarray, rotvec: np.ndarray) -> np.ndarray:
    """:func:`softgrasp_gym.controllers.wrist.rotate_quat` for ``(n, 4)`` quaternions and ``(n, 3)`` rotation vectors."""
    angle = np.linalg.norm(rotvec, axis=1, keepdims=True)
    axis = np.divide(rotvec, angle, out=np.zeros_like(rotvec), where=angle >= 1e-12)
    delta = np.concatenate([np.cos(angle / 2), axis * np.sin(angle / 2)], axis=1)
    out = quat_mul(delta, quat)
    out /= np.linalg.norm(out, axis=1, keepdims=True)
    return np.where(angle >= 1e-12, out, quat)


def reward_terms(palm_to_object: np.ndarray, n_touching: np.ndarray, n_parts: int, gain: np.ndarray,
                 at_target: np.ndarray, done: np.ndarray, dropped: np.ndarray, actions: np.ndarray) -> dict[str, np.ndarray]:
    """GraspLift-v0's terms (:mod:`softgrasp_gym.tasks.rewards`, default weights) for a batch."""
    return {
        "reach": 0.1 * (1.0 - np.tanh(palm_to_object / 0.05)),
        "contact": 0.2 * n_touching / n_parts,
        "lift": np.clip(gain / LIFT_TARGET, 0.0, 1.0),
        "hold": at_target.astype(np.float64),
        "success": np.where(done, 50.0, 0.0),
        "drop": np.where(dropped, -20.0, 0.0),
        "control": -0.01 * np.einsum("ij,ij->i", actions, actions),
    }


class BatchedGraspLift(gym.vector.VectorEnv):
    """GraspLift-v0 for ``num_envs`` copies of one object, stepped together on MuJoCo Warp.

    The same actions, observation keys and spaces, reward terms (``info["reward_terms"]``),
    termination and 700-step truncation as ``gym.make("softgrasp/GraspLift-v0")``; Gymnasium's
    ``NEXT_STEP`` autoreset. Episodes start exactly as the CPU env's: each world's reset runs
    GraspLift-v0's own reset (the draw, the placement, the 0.3 s settle) on MuJoCo's C engine
    and copies the settled state into the world, so a reset costs what it costs on the CPU.

    What the batched variant changes (all fixed for the whole batch):

    * one object, with one mass (default: its base mass) and one friction (default: its
      surface's): MuJoCo Warp shares a model between worlds;
    * no IMU noise: observations are the clean accelerometer and gyroscope readings of
      MuJoCo's sensors (``info["imu_clean"]`` of the CPU env);
    * no slip vibration (its per-contact Python forces) and no failure scenario (``"none"``);
    * the floating wrist only (the arm's IK runs in Python per world);
    * ``info`` holds ``reward_terms``, ``lift_height``, ``held_time``, ``is_success``,
      ``dropped`` and ``physics_error``, not the labels, ``max_slip`` or the episode draw.

    Physics runs in float32 with MuJoCo Warp's collision routines: a contact-free step and a
    step holding a sphere match ``mj_step`` to float32 rounding, but MuJoCo Warp's
    cylinder-box routine places some of its contact points differently from MuJoCo's, so
    held cylinders drift apart from the CPU trajectory (see the README's Performance
    section and ``tests/test_batched.py``). A world whose state turns non-finite, whose
    object moves faster than the CPU env allows, or whose contacts overflow ``nconmax`` /
    ``njmax`` is truncated with ``info["physics_error"]``.

    Args:
        num_envs: number of worlds.
        object: the object of every world (a name of :data:`softgrasp_gym.models.objects.OBJECTS`).
        mass, friction: the object's mass (kg) and sliding friction.
        device: Warp device (``"cpu"``, ``"cuda:0"``; default: Warp's preferred one).
        nconmax, njmax: contacts and constraint rows allocated per world.
        options: the GraspLift-v0 options ``hand``, ``imu_layout``, ``grasp``,
            ``imu_window``, ``privileged``, ``scene``; the fixed ones (``imu_noise=False``,
            ``slip_vibration=False``, ``scenario="none"``, ``mount="floating"``) may be given
            with those values only.

    Raises:
        ValueError: an option the batched variant does not support, or a bad value.
        ImportError: MuJoCo Warp is not installed.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int, *, object: str = "cylinder_rough", mass: float | None = None,
                 friction: float | None = None, device: str | None = None, nconmax: int = 64, njmax: int = 512,
                 **options: Any) -> None:
        import softgrasp_gym  # noqa: F401  (registers the tasks)

        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        if object not in OBJECTS:
            raise ValueError(f"unknown object {object!r}; expected one of {sorted(OBJECTS)}")
        for key, value in options.items():
            if key in FIXED and value != FIXED[key]:
                raise ValueError(f"the batched backend needs {key}={FIXED[key]!r}, got {value!r}")
            if key not in FIXED and key not in PASSED:
                raise ValueError(f"option {key!r} is not supported by the batched backend; "
                                 f"it takes {sorted(PASSED)} (and {sorted(FIXED)} at their fixed values)")
        spec = OBJECTS[object]
        mass = spec.base_mass if mass is None else float(mass)
        friction = spec.friction if friction is None else float(friction)
        self.warp, self.mjw = require_warp()
        self.device = check_device(device)
        self.num_envs = num_envs
        self.object_height = spec.height
        # MuJoCo's C engine resets every world (GraspLift-v0's own reset and settle)
        self.template = gym.make(ENV_ID, **{**options, **FIXED, "objects": object,
                                            "mass_range": (mass, mass), "friction_range": (friction, friction)})
        self.max_episode_steps = self.template.spec.max_episode_steps
        env = self.template.unwrapped
        env.reset(seed=0)
        self.dt = float(env.dt)
        self.n_substeps = round(self.dt / env.model.opt.timestep)
        self._bind(env)
        with self.warp.ScopedDevice(self.device):
            self.model, self.host_model = warp_model(env.model, self.device)
            self.data = self.mjw.put_data(self.host_model, env.data, nworld=num_envs, nconmax=nconmax, njmax=njmax)
        self.single_observation_space = env.observation_space
        self.single_action_space = env.action_space
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        n, w = num_envs, env.observation_space["imu"].shape[0]
        self.window = w
        self._imu = np.zeros((n, 2 * w, self.n_imu, 6), dtype=np.float32)  # each sample at head and head + w
        self._head = 0
        self._steps = np.zeros(n, dtype=np.int64)
        self._rest = np.zeros(n)
        self._held = np.zeros(n, dtype=np.int64)
        self._lifted = np.zeros(n, dtype=bool)
        self._success = np.zeros(n, dtype=bool)
        self._restart = np.zeros(n, dtype=bool)
        self._obs: dict[str, np.ndarray] | None = None
        self._seeds = np.random.SeedSequence()

    def _bind(self, env) -> None:
        """Ids of the scene's entities, from the blueprint's names (as the CPU sim binds them)."""
        m, blueprint = env.model, env.sim.blueprint
        manipulator = blueprint.manipulator()
        self.handles = manipulator.hand.bind(m)
        self.n_parts = len(self.handles.contact_parts)
        self.wrist_body = m.body(manipulator.mount.wrist_body).id
        self.mocap = int(m.body_mocapid[m.body(manipulator.mount.target_body).id])
        obj = blueprint.object()
        self.object_body = m.body(obj.body).id
        self.object_dof = int(m.jnt_dofadr[m.body_jntadr[self.object_body]])
        self.is_object_geom = np.isin(np.arange(m.ngeom), [m.geom(g).id for g in obj.geoms])
        self.table_geom = m.geom(blueprint.table_geom).id
        start = int(m.sensor(f"{manipulator.imu_sites[0]}_acc").adr[0])
        self.n_imu = len(manipulator.imu_sites)
        self.imu = slice(start, start + 6 * self.n_imu)  # acc and gyro of each IMU, contiguous (IMUGlove checks)
        self.max_force = float(m.actuator_forcerange[self.handles.actuator_id, 1])

    # -- state transfer ---------------------------------------------------------------------
    def _arrays(self, *names: str) -> list[np.ndarray]:
        return [getattr(self.data, name).numpy() for name in names]

    def _reset_worlds(self, worlds: np.ndarray, seeds: list[int]) -> dict[str, np.ndarray]:
        """Reset ``worlds`` through the CPU env with these seeds; returns their observations."""
        env = self.template.unwrapped
        state = dict(zip(STATE, self._arrays(*STATE)))
        time = self.data.time.numpy()
        observations = []
        for world, seed in zip(worlds, seeds):
            obs, _ = env.reset(seed=int(seed))
            for name in STATE:
                state[name][world] = getattr(env.data, name).reshape(state[name][world].shape)
            time[world] = env.data.time
            self._rest[world] = env.sim.object_pose()[0][2]
            self._imu[world] = obs["imu"][-1]
            observations.append(obs)
        for name in STATE:
            getattr(self.data, name).assign(state[name])
        self.data.time.assign(time)
        self._steps[worlds] = 0
        self._held[worlds] = 0
        self._lifted[worlds] = False
        self._success[worlds] = False
        return {key: np.stack([o[key] for o in observations]) for key in observations[0]}

    def _next_seeds(self, n: int) -> list[int]:
        return [int(s.generate_state(1)[0]) for s in self._seeds.spawn(n)]

    # -- Gymnasium VectorEnv API --------------------------------------------------------------
    def reset(self, *, seed: int | list[int] | None = None, options: dict | None = None):
        """Reset every world: ``seed`` an int (world ``i`` gets a seed spawned from it) or one per world."""
        if options:
            raise ValueError(f"reset options are not supported, got {sorted(options)}")
        if isinstance(seed, (list, tuple)):
            if len(seed) != self.num_envs:
                raise ValueError(f"expected {self.num_envs} seeds, got {len(seed)}")
            seeds = [int(s) for s in seed]
            self._seeds = np.random.SeedSequence(seeds)
        else:
            self._seeds = np.random.SeedSequence(seed)
            seeds = self._next_seeds(self.num_envs)
        worlds = np.arange(self.num_envs)
        self._obs = self._reset_worlds(worlds, seeds)
        self._restart[:] = False
        return {k: v.copy() for k, v in self._obs.items()}, {}

    def step(self, actions):
        if self._obs is None:
            raise RuntimeError("call reset() before step()")
        actions = np.asarray(actions, dtype=np.float64)
        if actions.shape != self.action_space.shape:
            raise ValueError(f"actions have shape {actions.shape}, expected {self.action_space.shape}")
        if not np.isfinite(actions).all():
            bad = sorted({int(i) for i in np.argwhere(~np.isfinite(actions))[:, 0]})
            raise ValueError(f"actions contain NaN or inf for envs {bad}")
        actions = np.clip(actions, -1.0, 1.0)
        self._command(actions)
        with self.warp.ScopedDevice(self.device):
            for _ in range(self.n_substeps):
                self.mjw.step(self.model, self.data)
        return self._outcome(actions)

    def _command(self, actions: np.ndarray) -> None:
        """The wrist targets (:func:`~softgrasp_gym.controllers.wrist.move_wrist`) and closure references."""
        mocap_pos, mocap_quat, xpos, ctrl = self._arrays("mocap_pos", "mocap_quat", "xpos", "ctrl")
        pos, quat, wrist = mocap_pos[:, self.mocap], mocap_quat[:, self.mocap], xpos[:, self.wrist_body]
        pos = pos + actions[:, :3] * MAX_WRIST_SPEED * self.dt
        pos = np.clip(np.clip(pos, wrist - MAX_TARGET_LEAD, wrist + MAX_TARGET_LEAD), WORKSPACE_LOW, WORKSPACE_HIGH)
        quat = rotate_quats(quat.astype(np.float64), actions[:, 3:6] * MAX_WRIST_ROTATION_SPEED * self.dt)
        mocap_pos[:, self.mocap], mocap_quat[:, self.mocap] = pos, quat
        ctrl[:, self.handles.actuator_id] = 0.5 * (actions[:, 6] + 1.0)
        self.data.mocap_pos.assign(mocap_pos)
        self.data.mocap_quat.assign(mocap_quat)
        self.data.ctrl.assign(ctrl)

    def _contacts(self) -> tuple[np.ndarray, np.ndarray]:
        """Per world: which hand parts touch the object, and does the object touch the table."""
        n = int(self.data.nacon.numpy()[0])
        touching = np.zeros((self.num_envs, self.n_parts), dtype=bool)
        on_table = np.zeros(self.num_envs, dtype=bool)
        geom = self.data.contact.geom.numpy()[:n].reshape(n, 2)
        world = self.data.contact.worldid.numpy()[:n]
        is_obj = self.is_object_geom[geom]
        part = self.handles.geom_to_part[geom]
        other = np.where(is_obj[:, 0], geom[:, 1], geom[:, 0])
        other_part = np.where(is_obj[:, 0], part[:, 1], part[:, 0])
        involved = is_obj.any(axis=1)
        hand = involved & (other_part >= 0)
        touching[world[hand], other_part[hand]] = True
        on_table[world[involved & (other == self.table_geom)]] = True
        return touching, on_table

    def _outcome(self, actions: np.ndarray):
        qpos, qvel, sensordata, xpos, xquat, site_xpos, ten_length, force, overflow = self._arrays(
            "qpos", "qvel", "sensordata", "xpos", "xquat", "site_xpos", "ten_length", "actuator_force", "overflow")
        live = ~self._restart  # NEXT_STEP: worlds that ended last step restart now, their step discarded
        self._steps += 1
        self._head = (self._head + 1) % self.window
        sample = sensordata[:, self.imu].reshape(self.num_envs, self.n_imu, 6)
        self._imu[:, self._head - 1] = sample
        self._imu[:, self._head - 1 + self.window] = sample
        velocity = qvel[:, self.object_dof : self.object_dof + 6]
        diverged = (~np.isfinite(qpos).all(axis=1) | ~np.isfinite(qvel).all(axis=1)
                    | (np.linalg.norm(velocity[:, :3], axis=1) > MAX_OBJECT_SPEED)
                    | (np.linalg.norm(velocity[:, 3:], axis=1) > MAX_OBJECT_SPIN) | (overflow != 0)) & live
        touching, on_table = self._contacts()
        obj_pos = xpos[:, self.object_body]
        gain = obj_pos[:, 2] - self._rest
        grasped = touching.any(axis=1) & ~on_table
        at_target = grasped & (gain >= LIFT_TARGET)
        self._held = np.where(at_target, self._held + 1, 0)
        dropped = self._lifted & (on_table | ~touching.any(axis=1))
        self._lifted |= at_target
        done = self._held * self.dt >= HOLD_DURATION - 1e-9
        self._success |= done
        centre = obj_pos + np.array([0.0, 0.0, 0.5 * self.object_height])
        palm = site_xpos[:, self.handles.palm_site_id]
        terms = reward_terms(np.linalg.norm(palm - centre, axis=1), touching.sum(axis=1), self.n_parts, gain,
                             at_target, done, dropped, actions)
        terminated = (done | dropped | (obj_pos[:, 2] < -0.05)) & ~diverged
        truncated = diverged | (self._steps >= self.max_episode_steps)
        rewards = np.where(diverged, 0.0, sum(terms.values()))
        lo, hi = self.handles.closure_range
        obs = {
            "imu": self._imu[:, self._head : self._head + self.window].copy(),
            "closure": np.clip((ten_length[:, [self.handles.tendon_id]] - lo) / (hi - lo), 0.0, 1.0).astype(np.float32),
            "effort": np.clip(force[:, [self.handles.actuator_id]] / self.max_force, 0.0, 1.0).astype(np.float32),
            "wrist_pos": np.clip(xpos[:, self.wrist_body], WORKSPACE_LOW - 0.1, WORKSPACE_HIGH + 0.1).astype(np.float32),
            "wrist_quat": xquat[:, self.wrist_body].astype(np.float32),
        }
        if "object_pos" in self.single_observation_space.spaces:
            obs["object_pos"] = obj_pos.astype(np.float32)
            obs["object_quat"] = xquat[:, self.object_body].astype(np.float32)
        for key, value in obs.items():
            value[diverged] = self._obs[key][diverged]  # the last good observation, as the CPU env
        infos = {
            "reward_terms": {**{k: np.where(diverged, 0.0, v) for k, v in terms.items()},
                             **{f"_{k}": live for k in terms}},
            "lift_height": gain, "held_time": self._held * self.dt, "is_success": self._success.copy(),
            "dropped": dropped, "physics_error": np.where(diverged, "MuJoCo Warp world diverged or overflowed", None),
            "_reward_terms": live, "_lift_height": live, "_held_time": live, "_is_success": live,
            "_dropped": live, "_physics_error": diverged,
        }
        restart = np.flatnonzero(~live)
        if restart.size:
            fresh = self._reset_worlds(restart, self._next_seeds(restart.size))
            for key, value in fresh.items():
                obs[key][restart] = value
            rewards[restart] = 0.0
            terminated[restart] = truncated[restart] = False
        self._restart = terminated | truncated
        self._obs = obs
        return {k: v.copy() for k, v in obs.items()}, rewards, terminated, truncated, infos

    def close_extras(self, **kwargs: Any) -> None:
        self.template.close()
