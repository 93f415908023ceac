"""``dual_arm_recovery_v0``: the two-arm recovery of Averta et al. 2021 with both arms as agents.

The task is :class:`softgrasp_gym.tasks.dual_arm_recovery.DualArmRecovery` (its docstring
gives the scene, the spaces of each agent, the reward terms and the termination); this module
only exposes it through PettingZoo's two APIs::

    from softgrasp_gym.multiagent import dual_arm_recovery_v0

    env = dual_arm_recovery_v0.parallel_env(objects="handles", max_cycles=None)   # ParallelEnv
    observations, infos = env.reset(seed=0)
    actions = {agent: env.action_space(agent).sample() for agent in env.agents}
    observations, rewards, terminations, truncations, infos = env.step(actions)

    aec = dual_arm_recovery_v0.env()    # AECEnv: holder, then helper, then the physics steps

Agents: ``holder`` (grip and wrist tilt; observes its glove) and ``helper`` (the second arm's
wrist velocities and closure; observes its proprioception, palm force and wrist wrench, the
holder's glove and end effector). Both receive the team reward (the task's
``team_reward_terms``: ``hold``, ``drop``, ``away``, ``squeeze``; the terms are in
``infos[agent]["reward_terms"]``). With the holder's action ``HOLDER_PROTOCOL`` the episode is
the Gymnasium env's (``softgrasp/DualArmRecovery-v0``) for the same seed, step for step.

Options are the Gymnasium env's (``gym.make`` keyword arguments, the task's defaults); beside
them ``render_mode`` (``"rgb_array"``: the front camera, 320 x 240; PettingZoo's ``human``
would need a display) and ``max_cycles`` (truncate after this many steps; ``None``: the task's
770). ``reset(options=...)`` takes PettingZoo's argument but the env has no reset options: a
non-empty mapping is accepted and not used. An action that is not finite or has the wrong
shape raises ``ValueError`` before anything is stepped; actions are clipped to the boxes. A
physics error truncates every agent (``infos[agent]["physics_error"]``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.utils import seeding
from pettingzoo import AECEnv, ParallelEnv
from pettingzoo.utils import AgentSelector, wrappers

from softgrasp_gym.envs.adapter import RENDER_SIZE, check_action
from softgrasp_gym.sim import PhysicsError
from softgrasp_gym.sim.rendering import ModelRenderer
from softgrasp_gym.tasks.dual_arm_recovery import AGENTS, DualArmRecovery
from softgrasp_gym.tasks.options import TaskOptions

NAME = "dual_arm_recovery_v0"
METADATA = {"render_modes": ["rgb_array"], "name": NAME, "is_parallelizable": True, "render_fps": 70}


def _check_render_mode(render_mode: str | None) -> str | None:
    if render_mode is not None and render_mode not in METADATA["render_modes"]:
        raise ValueError(f"unknown render_mode {render_mode!r}; expected one of {METADATA['render_modes']} or None")
    return render_mode


def _check_max_cycles(max_cycles: int | None) -> int | None:
    if max_cycles is not None and (isinstance(max_cycles, bool) or not isinstance(max_cycles, int) or max_cycles < 1):
        raise ValueError(f"max_cycles must be None or an int >= 1, got {max_cycles!r}")
    return max_cycles


class DualArmRecoveryParallelEnv(ParallelEnv):
    """The parallel API: both agents act at every step (see the module doc)."""

    metadata = METADATA
    possible_agents = list(AGENTS)

    def __init__(self, render_mode: str | None = None, max_cycles: int | None = None, **options: Any) -> None:
        self.render_mode = _check_render_mode(render_mode)
        self.max_cycles = _check_max_cycles(max_cycles)
        self.options = TaskOptions.from_kwargs({**DualArmRecovery.option_defaults, **options})
        self.task = DualArmRecovery(self.options)
        self.sim = self.task.sim
        self._action_spaces = self.task.agent_action_spaces()
        self._observation_spaces = self.task.agent_observation_spaces()
        self.agents: list[str] = []
        self.np_random, self.np_random_seed = seeding.np_random()
        self._last: dict[str, dict[str, np.ndarray]] | None = None
        self._cycles = 0
        self._renderer = ModelRenderer(*RENDER_SIZE)

    @property
    def dt(self) -> float:
        """Control period (s): one step, one IMU sample, 1/70 s."""
        return self.task.control_dt

    def observation_space(self, agent: str):
        return self._observation_spaces[agent]

    def action_space(self, agent: str):
        return self._action_spaces[agent]

    def reset(self, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            self.np_random, self.np_random_seed = seeding.np_random(seed)
        self.task.initialize_episode(self.np_random)
        self.agents = list(self.possible_agents)
        self._cycles = 0
        self._last = self.task.agent_observations()
        info = self.task.info({})
        return dict(self._last), {agent: dict(info) for agent in self.agents}

    def step(self, actions: dict[str, Any]):
        if self._last is None or not self.agents:
            raise RuntimeError("call reset() before step() (and after the episode ended)")
        missing = sorted(set(self.agents) - set(actions))
        if missing:
            raise ValueError(f"actions are missing for agents {missing}; expected one per agent of {self.agents}")
        checked = {agent: check_action(actions[agent], self._action_spaces[agent]) for agent in self.agents}
        closures = self.task.before_agents_step(checked)
        agents = list(self.agents)
        try:
            self.sim.step(closures)
        except PhysicsError as error:
            terms = {name: 0.0 for name in self.task.team_reward_terms}
            info = self.task.info({**self.task.failure_info(), "physics_error": str(error), "reward_terms": terms})
            self.agents = []
            last, self._last = self._last, None
            return (dict(last), dict.fromkeys(agents, 0.0), dict.fromkeys(agents, False), dict.fromkeys(agents, True),
                    {agent: dict(info) for agent in agents})
        self.task.after_step()
        terms, terminated, task_info = self.task.evaluate_agents()
        reward = float(sum(terms.values()))
        self._cycles += 1
        truncated = not terminated and self.max_cycles is not None and self._cycles >= self.max_cycles
        self._last = self.task.agent_observations()
        info = self.task.info({"reward_terms": terms, **task_info})
        if terminated or truncated:
            self.agents = []
        return (dict(self._last), dict.fromkeys(agents, reward), dict.fromkeys(agents, bool(terminated)),
                dict.fromkeys(agents, bool(truncated)), {agent: dict(info) for agent in agents})

    def render(self):
        if self.render_mode is None:
            return None
        renderer = self._renderer.get(self.sim.model)
        renderer.update_scene(self.sim.data, camera="front")
        return renderer.render()

    def close(self) -> None:
        self._renderer.close()


class DualArmRecoveryAECEnv(AECEnv):
    """The AEC API: the holder acts, then the helper; the physics steps after the helper
    (one cycle = one parallel step), so the rewards of a cycle arrive after its last action."""

    metadata = METADATA
    possible_agents = list(AGENTS)

    def __init__(self, render_mode: str | None = None, max_cycles: int | None = None, **options: Any) -> None:
        super().__init__()
        self.parallel = DualArmRecoveryParallelEnv(render_mode=render_mode, max_cycles=max_cycles, **options)
        self.render_mode = render_mode
        self.agents: list[str] = []
        self._selector = AgentSelector(self.possible_agents)

    def observation_space(self, agent: str):
        return self.parallel.observation_space(agent)

    def action_space(self, agent: str):
        return self.parallel.action_space(agent)

    def reset(self, seed: int | None = None, options: dict | None = None) -> None:
        self._observations, infos = self.parallel.reset(seed=seed, options=options)
        self.agents = list(self.parallel.agents)
        self.rewards = dict.fromkeys(self.agents, 0.0)
        self._cumulative_rewards = dict.fromkeys(self.agents, 0.0)
        self.terminations = dict.fromkeys(self.agents, False)
        self.truncations = dict.fromkeys(self.agents, False)
        self.infos = infos
        self._actions: dict[str, Any] = {}
        self._selector.reinit(self.agents)
        self.agent_selection = self._selector.reset()

    def observe(self, agent: str):
        return self._observations[agent]

    def step(self, action) -> None:
        agent = self.agent_selection
        if self.terminations[agent] or self.truncations[agent]:
            self._was_dead_step(action)
            return
        self._actions[agent] = check_action(action, self.action_space(agent))  # refused before it is stored
        self._cumulative_rewards[agent] = 0.0
        if self._selector.is_last():
            observations, rewards, terminations, truncations, infos = self.parallel.step(self._actions)
            self._observations = observations
            self.rewards, self.terminations, self.truncations, self.infos = rewards, terminations, truncations, infos
            self._actions = {}
        else:
            self._clear_rewards()
        self.agent_selection = self._selector.next()
        self._accumulate_rewards()

    def render(self):
        return self.parallel.render()

    def close(self) -> None:
        self.parallel.close()


def parallel_env(render_mode: str | None = None, max_cycles: int | None = None, **options: Any) -> DualArmRecoveryParallelEnv:
    """The parallel env (options: the Gymnasium env's ``gym.make`` keyword arguments)."""
    return DualArmRecoveryParallelEnv(render_mode=render_mode, max_cycles=max_cycles, **options)


def raw_env(render_mode: str | None = None, max_cycles: int | None = None, **options: Any) -> DualArmRecoveryAECEnv:
    """The AEC env without PettingZoo's order-enforcing wrapper."""
    return DualArmRecoveryAECEnv(render_mode=render_mode, max_cycles=max_cycles, **options)


def env(render_mode: str | None = None, max_cycles: int | None = None, **options: Any):
    """The AEC env, wrapped in PettingZoo's ``OrderEnforcingWrapper`` (reset before step)."""
    return wrappers.OrderEnforcingWrapper(raw_env(render_mode=render_mode, max_cycles=max_cycles, **options))
