"""``softgrasp/SlipHold-v2``: SlipHold redesigned so that anticipating a failure could pay (measured on
the leaderboard: a reaction 0.5 s late or at the slip onset still does as well; README).
``softgrasp/SlipHold-v3`` is the same task on physics v2 (the compliant pads);
``softgrasp/SlipHold-v4`` is SlipHold-v3 with disturbances that some grip can hold through
(:data:`V4_SCENARIO_SPEC`, :class:`SlipHoldV4`).

What changes from SlipHold-v1 (same physics v1, same spaces but a 1 s IMU window):

- **the grip slews**: the motor's force limit moves towards the commanded one at
  ``GRIP_SLEW`` (nominal force limits per second), instead of within one step;
- **disturbances build over time** and start after a quiet hold: the sag, the pull and the
  hung load start ``DISTURBANCE_DELAY`` after lift-off / the hand-over and ramp in over
  the ranges of :data:`V2_SCENARIO_SPEC` and ``LOAD_RAMP_V2``;
- **crush is damage**: a fragile object breaks once the hand's normal force above
  ``CRUSH_FORCE`` integrated over time exceeds ``CRUSH_DAMAGE`` (N s), not at one instant;
- a longer hold (``EPISODE_STEPS_V2``) and a 70-sample (1 s) IMU window, so the pre-roll
  fills a predictor's window before the first disturbance;
- ``prime_predictors = True``: the predictor wrappers and ``PredictorTrigger`` load that
  pre-roll window as their predictor's past at reset, instead of a zero FIFO;
- with ``privileged=True`` the observation also carries ``disturbance`` (started flag, s
  since it started) and ``slipping`` (the labeller's slip onset flag): what the privileged
  reference policies of the leaderboard react to.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from gymnasium import spaces

from softgrasp_gym.physics.scenarios import ScenarioSpec
from softgrasp_gym.sim.scalar import clip
from softgrasp_gym.tasks.slip_hold import CRUSH_FORCE, GripLimit, SlipHold

#: Force-limit slew of the tendon motor, nominal limits per second: from no force to the
#: full squeeze (1.4x) in 0.7 s, the closing time of the suite's scripted grasp. No
#: datasheet figure of the SoftHand's force rise was at hand: this is a modelling choice.
GRIP_SLEW = 2.0
EPISODE_STEPS_V2 = 490  # 7 s at 70 Hz after the hand-over
DISTURBANCE_DELAY = (1.5, 3.0)  # s after lift-off (sag, pull) or the hand-over (load)
LOAD_RAMP_V2 = 0.5  # s over which a hung load builds up
#: One quiet episode in four (v0/v1: two in five).
V2_SCENARIOS = ("none", "mass", "pull", "weak_closure")
CRUSH_DAMAGE = 5.0  # N s of normal force above CRUSH_FORCE that break a fragile object
MAX_DISTURBANCE_TIME = 10.0  # s, the clip of the privileged ``disturbance`` clock
V2_SCENARIO_SPEC = ScenarioSpec(
    tether_length=(0.02, 0.06),
    added_mass=(1.0, 1.6),
    pull_delay=DISTURBANCE_DELAY,
    pull_force=(15.0, 30.0),
    pull_ramp=0.5,
    pull_angles=None,
    weak_effort=(0.3, 0.45),
    weak_delay=DISTURBANCE_DELAY,
    weak_ramp=(0.5, 2.0),
)

#: SlipHold-v4's ranges: v3's with the second arm's pull capped at 7.5-15 N (v3: 15-30 N) and
#: the motor's sag ending at 40-55 % of nominal (v3: 30-45 %). Of SlipHold-v3's 200 leaderboard
#: episodes, 9 were lost at every fixed grip from 0.1 to 0.9 and by every reference policy, all
#: on the rough cylinder handle: 8 pulls of 18.9-29.2 N and one sag to 38 % of nominal, where
#: even the full squeeze leaves the motor about half its nominal force (README, SlipHold-v4).
V4_SCENARIO_SPEC = dataclasses.replace(V2_SCENARIO_SPEC, pull_force=(7.5, 15.0), weak_effort=(0.4, 0.55))


class SlewedGrip(GripLimit):
    """The grip's force-limit factor follows its command at ``slew`` per second."""

    def __init__(self, slew: float) -> None:
        super().__init__()
        self.slew = slew
        self.target = self.fraction

    def command(self, fraction: float) -> None:
        self.target = fraction

    def apply(self, sim) -> None:
        step = self.slew * sim.control_dt
        self.fraction += float(clip(self.target - self.fraction, -step, step))
        super().apply(sim)


def disturbance_start(perturbations) -> float | None:
    """Sim time at which the episode's first disturbance starts (the earliest ``start_time()``
    of the sag, pull and hung-load perturbations), or None (none, or not yet known)."""
    starts = [p.start_time() for p in perturbations if hasattr(p, "start_time")]
    return min((t for t in starts if t is not None), default=None)


class SlipHoldV2(SlipHold):
    """SlipHold-v1 with a slewed grip, disturbances ramped in after a quiet hold and crush as
    damage (see the module doc for every change and its figure).

    Spaces, rewards and the episode start are SlipHold-v0's
    (:class:`~softgrasp_gym.tasks.slip_hold.SlipHold`), except: the IMU window is 70
    samples; an episode succeeds after 490 steps (7 s); ``info["damage"]`` (N s above the
    crush force so far) is added; with ``privileged=True`` the observation also has
    ``disturbance`` ``(2,)`` (1 once the first disturbance started, seconds since it, clipped
    to 10) and ``slipping`` ``(1,)`` (the labeller's slip onset flag).
    """

    option_defaults = {
        **SlipHold.option_defaults, "imu_window": 70, "scenario": V2_SCENARIOS, "scenario_spec": V2_SCENARIO_SPEC,
    }
    episode_steps = EPISODE_STEPS_V2
    prime_predictors = True
    load_delay = DISTURBANCE_DELAY
    load_ramp = LOAD_RAMP_V2

    def start(self, rng: np.random.Generator) -> None:
        self._damage = 0.0
        super().start(rng)

    def make_grip(self) -> GripLimit:
        return SlewedGrip(GRIP_SLEW)

    def crushes(self, force: float) -> bool:
        self._damage += max(force - CRUSH_FORCE, 0.0) * self.control_dt
        return self._damage > CRUSH_DAMAGE

    def observation_space(self) -> spaces.Dict:
        entries = dict(super().observation_space().spaces)
        if self.options.privileged:
            entries["disturbance"] = spaces.Box(0.0, MAX_DISTURBANCE_TIME, shape=(2,), dtype=np.float32)
            entries["slipping"] = spaces.Box(0.0, 1.0, shape=(1,), dtype=np.float32)
        return spaces.Dict(entries)

    def observation(self) -> dict[str, np.ndarray]:
        obs = super().observation()
        if self.options.privileged:
            start = disturbance_start(self.sim.perturbations)
            started = start is not None and self.sim.time >= start
            since = min(self.sim.time - start, MAX_DISTURBANCE_TIME) if started else 0.0
            obs["disturbance"] = np.array([float(started), since], dtype=np.float32)
            obs["slipping"] = np.array([float(self.labels["slipping"])], dtype=np.float32)
        return obs

    def _task_info(self, force: float, effort: float):
        return {**super()._task_info(force, effort), "damage": self._damage}


class SlipHoldV4(SlipHoldV2):
    """SlipHold-v2's task (:class:`SlipHoldV2`) with :data:`V4_SCENARIO_SPEC`'s ranges: pulls
    of 7.5-15 N and sags to 40-55 % of nominal, which some grip holds through (registered on
    physics v2 as ``softgrasp/SlipHold-v4``)."""

    option_defaults = {**SlipHoldV2.option_defaults, "scenario_spec": V4_SCENARIO_SPEC}
