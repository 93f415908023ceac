"""Gymnasium wrappers for softgrasp-gym tasks (installed as ``softgrasp_gym.wrappers``).

The package is mapped into ``softgrasp_gym`` so that no generic top-level name reaches
site-packages. Every wrapper is an ordinary :class:`gymnasium.Wrapper`: it composes with
``gym.make``, ``gymnasium.make_vec(..., wrappers=[...])`` and SB3 vector envs, and draws any
randomness from the wrapped env's ``np_random`` after its reset (deterministic under
``reset(seed=...)``).

Sensor degradation (act on the observation's ``"imu"`` window, ``(window, n_imu, 6)``):

* :class:`IMUWindow` ``(env, k)``: observe the last ``k`` samples (``"imu"`` becomes
  ``(k, n_imu, 6)``).
* :class:`SensorNoise` ``(env, spec=IMUNoiseSpec())``: extra MEMS noise per sample.
* :class:`SensorLatency` ``(env, delay_steps)``: the window is ``delay_steps`` samples old.
* :class:`SensorDropout` ``(env, rate, value=0.0)``: IMUs dead for a whole episode with
  probability ``rate``; adds ``"imu_dropped"`` (float32 0/1, ``(n_imu,)``).

Domain randomisation:

* :class:`DomainRandomization` ``(env, mass_scale, friction_scale, stiffness_scale,
  damping_scale)``: per-episode factors on the object's mass/inertia and friction and the
  hand's joint stiffness and damping, reported in ``info["randomization"]``.

Training reward:

* :class:`RewardWeights` ``(env, weights)``: the reward as the task's terms
  (``info["reward_terms"]``) reweighted, e.g. ``{"effort": 0.1}``; the task is unchanged.

Failure predictor (needs the ``train`` extra; imported on first use, see ``wrappers/predictor.py``):

* :class:`FailurePredictorObservation` ``(env, predictor=DEFAULT_PREDICTOR)``: adds the online
  predictor's ``failure_probs``, ``failure_trigger`` and ``time_since_trigger``.
* :class:`FailurePredictorReward` ``(env, predictor=None, weight=1.0, potential=True,
  gamma=0.99)``: the ``"predictor"`` shaping term from the predicted failure risk.
* :class:`VecFailurePredictor` ``(venv, predictor, observation=True, reward=False)``: both for
  an SB3 ``VecEnv``, one batched forward pass per vector step.
* :class:`VectorFailurePredictor` ``(env, predictor, observation=True, reward=False)``: the same
  for a Gymnasium ``VectorEnv`` (``gym.make_vec``, sync or async, any autoreset mode).

Recognised action primitive (DeepDynamicHand's; the recogniser needs torch, see
``wrappers/recognised_primitive.py``):

* :class:`RecognisedPrimitive` ``(env, recogniser=DEFAULT_RECOGNISER)``: adds the online
  primitive recogniser's ``primitive_probs`` and ``primitive_time``.
* :class:`PhaseGate` ``(primitives=("close",), dwell=1.0)``: passed as
  ``FailurePredictorObservation(..., gate=PhaseGate())`` over a :class:`RecognisedPrimitive`,
  the predictor's decisions count towards its trigger only in those recognised phases.

Example::

    import gymnasium as gym
    import softgrasp_gym
    from softgrasp_gym.wrappers import DomainRandomization, SensorLatency, SensorNoise

    env = gym.make("softgrasp/GraspLift-v0", objects="cylinder_rough", grasp="lateral")
    env = DomainRandomization(env, mass_scale=(0.8, 1.2), friction_scale=(0.7, 1.3))
    env = SensorLatency(SensorNoise(env), delay_steps=2)
"""

from softgrasp_gym.wrappers.randomization import DomainRandomization
from softgrasp_gym.wrappers.recognised_primitive import DEFAULT_RECOGNISER, PhaseGate, RecognisedPrimitive
from softgrasp_gym.wrappers.reward_weights import RewardWeights
from softgrasp_gym.wrappers.sensors import IMUWindow, SensorDropout, SensorLatency, SensorNoise

_PREDICTOR_NAMES = (
    "DEFAULT_PREDICTOR",
    "FailurePredictorObservation",
    "FailurePredictorReward",
    "VecFailurePredictor",
    "VectorFailurePredictor",
)

__all__ = ["DEFAULT_RECOGNISER", "DomainRandomization", "IMUWindow", "PhaseGate", "RecognisedPrimitive", "RewardWeights", "SensorDropout", "SensorLatency", "SensorNoise", *_PREDICTOR_NAMES]


def __getattr__(name: str):
    if name in _PREDICTOR_NAMES:  # torch and SB3 only when asked for
        from softgrasp_gym.wrappers import predictor

        return getattr(predictor, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
