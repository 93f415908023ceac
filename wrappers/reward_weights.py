"""Reweight a task's reward terms: a training reward for a metric the task's reward trades off.

A softgrasp task's reward is the sum of its named terms (``info["reward_terms"]``). SlipHold's,
for instance, pays 1 per held step, charges 0.3 x the motor force per step and -100 for a drop
or a crush; its leaderboard ranks by success. With those weights the fragile-flag rule's 18.5
points of success over the nominal grip are worth only 3.8 of return (SlipHold-v2's spec, the
README), so a learner that maximises the reward has little reason to grip harder.
:class:`RewardWeights` lets a training run weigh the terms otherwise (``reward_weights`` in
``agents/hyperparams``); the task, its ``info`` and every evaluation are unchanged.

Written by hand: Gymnasium's ``TransformReward`` sees only the summed reward, not its terms.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import gymnasium as gym


def check_reward_weights(weights: Any, terms: tuple[str, ...] | None = None) -> dict[str, float]:
    """``weights`` as a ``{term: float}`` dict of finite numbers (keys among ``terms`` when
    given); a ``ValueError`` naming the bad entry otherwise."""
    if not isinstance(weights, Mapping) or not weights:
        raise ValueError(f"reward_weights must be a non-empty mapping of reward term to weight, got {weights!r}")
    checked = {}
    for name, value in weights.items():
        if terms is not None and name not in terms:
            raise ValueError(f"reward_weights: unknown reward term {name!r}; this task's terms are {terms}")
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ValueError(f"reward_weights[{name!r}] must be a finite number, got {value!r}")
        checked[str(name)] = float(value)
    return checked


class RewardWeights(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Reward ``sum_k w_k term_k``: each named term of ``info["reward_terms"]`` scaled by its
    weight (terms not named keep weight 1).

    Args:
        env: a softgrasp env (its unwrapped env names its ``reward_terms``).
        weights: ``{term: weight}``, e.g. ``{"effort": 0.1}``.

    Anything the wrapped env adds to the reward outside its terms is kept; ``info`` is
    passed through unchanged (its terms are the task's, unweighted).
    """

    def __init__(self, env: gym.Env, weights: Mapping[str, float]) -> None:
        terms = getattr(env.unwrapped, "reward_terms", None)
        if not terms:
            raise ValueError(f"RewardWeights needs an env with named reward terms; {env.unwrapped!r} has none")
        checked = check_reward_weights(weights, tuple(terms))
        gym.utils.RecordConstructorArgs.__init__(self, weights=checked)
        gym.Wrapper.__init__(self, env)
        self.weights = checked

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        terms = info["reward_terms"]
        reward = float(reward) + sum((weight - 1.0) * terms[name] for name, weight in self.weights.items())
        return obs, reward, terminated, truncated, info
