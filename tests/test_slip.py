"""Tests of the slip vibration model (:mod:`softgrasp_gym.physics.slip`).

The IMU tests need a controlled slip: one grasp, first holding still, then sliding at a known,
steady speed, with nothing else shaking the hand. The rig, per seed:

1. Steps ``[0, FIX)``: the scripted lateral grasp approaches a cylinder standing on the table
   and closes on it, with the scene's own physics (the cylinder weighs 50 kg so the closing
   hand cannot push it around; ``FIX`` comes after the closing and the motor lag, before the
   script would start lifting at step 130). The state at ``FIX`` is saved, and the rough,
   the smooth and the model-off trial of the seed all continue from that same closed grasp,
   bit for bit, each with its own :class:`SlipVibration` seeded alike: rough and smooth
   differ only by their roughness factor, and all three share the very same ``HOLD``.
2. From ``FIX`` the cylinder is a fixture driven kinematically: it no longer touches the
   table, its weight is compensated, its mass is ``FIXTURE_MASS`` and its velocity is imposed
   at every control period (with a slow correction of its position, which drifts < 0.01 mm).
   At 2 t the hand's net force changes its velocity by ~0.2 mm/s within a period (at 0.5 t
   that creep reached 0.5 mm/s and some holds touched the 2 mm/s stick speed; at 10 t the
   solver is badly conditioned and the hold rattles). The wrist target never moves again.
3. ``HOLD``: the cylinder is still; every contact sticks (slip speeds at most 0.6 mm/s,
   the model's stick speed is 2 mm/s).
4. From ``DRIVE_START`` the cylinder turns about its own (vertical) axis, ramped over
   ``RAMP`` periods to ``OMEGA``: every pad slides over its surface at ``SURFACE_SPEED`` with
   the same grasp and normal forces, and nothing snaps or drops. ``SLIP`` starts after a 10-period transient.
   Contact slip speeds are 39-40 mm/s without the model (step-to-step variation < 4 %) and
   42-47 mm/s with the rough texture force (which also shakes the speed by up to 20 %).

Both cylinders get friction 0.1: the model's force does not depend on friction, and with
equal friction rough and smooth are physically identical except for their roughness label.
The env's own randomised slip vibration is off (``slip_vibration=False``): the model under
test is the only one, and "model off" really is off.

Why not move the hand, as the former rig did (it orbited the wrist target about the
cylinder's axis at 20 mm/s)? With the current hand and contact physics it gave no clean
slip: (a) the script's lift began inside the shifted settling time and dragged the closed
hand 3 cm up the 50 kg cylinder, so some "still" holds rattled (HF power up to 1e3) or the
grasp collapsed; (b) the env's default slip vibration acted in every trial, "model off"
included, and twice in the others; (c) stepping the wrist target once per period kicks the
wrist weld every period and, with the cylinder rocking on its table contacts, in about half
of the seeds (those whose middle finger misses the cylinder) the whole hand fell into a
~90 Hz contact chatter that the 70 Hz IMU aliases into the 10-35 Hz band at 50-100
(m/s^2)^2, whatever the model did. In this rig the simulation's own slip noise is 2e-4 to
1.1 (m/s^2)^2 (median 0.07) summed over the 48 accelerometer channels, holding still
0.003-0.04, and the slip with the rough texture model 2-11 (median 3.7), with the smooth one
0.16-1.6. At 20 mm/s the grasps without the middle finger still chattered at ~1 (m/s^2)^2
while the model's slip factor is lower (0.64 instead of 0.79), hence 40 mm/s.
"""

from __future__ import annotations

import dataclasses
import functools

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import softgrasp_gym  # noqa: F401  (registers the tasks)
from softgrasp_gym.agents import ScriptedGrasp
from softgrasp_gym.physics.slip import (
    RANDOMIZATION,
    SlipVibration,
    SlipVibrationSpec,
    bandpass_impulse_response,
)

SEEDS = range(20)
RATE = 70.0
FIX = 120  # closing (from step 46) and the motor lag are over: the cylinder becomes a fixture
HOLD = slice(140, 180)  # still, after the fixture's 20-period settling
DRIVE_START = 180
RAMP = 10  # periods to reach OMEGA
SLIP = slice(200, 280)  # turning steadily
N_STEPS = SLIP.stop
RADIUS = 0.040  # m, the eigen cylinder's
SURFACE_SPEED = 0.040  # m/s, of the cylinder's surface under the pads
OMEGA = SURFACE_SPEED / RADIUS  # rad/s about the cylinder's axis
FIXTURE_MASS = 2000.0  # kg
POSITION_TIMECONST = 0.05  # s, the fixture's drift correction (it drifts < 0.01 mm)
STATE = mujoco.mjtState.mjSTATE_INTEGRATION
ENV_OPTIONS = dict(
    grasp="lateral",
    imu_noise=False,
    mass_range=(50.0, 50.0),
    friction_range=(0.1, 0.1),
    slip_vibration=False,
)

#: the module-scoped rig runs once under pytest-xdist (``--dist loadgroup``, pyproject.toml),
#: not once per worker
pytestmark = pytest.mark.xdist_group("slip_rig")


def hf_power(acc: np.ndarray, fmin: float = 10.0) -> float:
    """Mean square per sample, summed over channels, of the part of ``(T, channels)`` 70 Hz
    samples above ``fmin`` (linear trend removed, then an FFT high-pass)."""
    t = np.arange(len(acc), dtype=float)
    design = np.stack([np.ones_like(t), t], axis=1)
    coef, *_ = np.linalg.lstsq(design, acc, rcond=None)
    spectrum = np.fft.rfft(acc - design @ coef, axis=0)
    spectrum[np.fft.rfftfreq(len(acc), 1.0 / RATE) < fmin] = 0.0
    high = np.fft.irfft(spectrum, n=len(acc), axis=0)
    return float((high**2).sum(axis=1).mean())


@dataclasses.dataclass
class Trial:
    """Per control period from ``FIX`` to ``N_STEPS``; windows are absolute step slices."""

    acc: np.ndarray  # (periods, n_imu * 3) noise-free accelerometers
    slip_speed: np.ndarray  # (periods,) max contact slip speed (m/s)
    excitation: np.ndarray  # (periods,) total applied force magnitude (N)
    normal: np.ndarray  # (periods,) summed hand-object normal force (N)

    @staticmethod
    def periods(window: slice) -> slice:
        return slice(window.start - FIX, window.stop - FIX)

    def power(self, window: slice) -> float:
        return hf_power(self.acc[self.periods(window)])

    def speed(self, window: slice) -> np.ndarray:
        return self.slip_speed[self.periods(window)]


_ENVS: dict[str, gym.Env] = {}
_SCENE: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}


def _env(obj: str) -> gym.Env:
    """The object's env, its scene restored to the normal physics (no fixture)."""
    if obj not in _ENVS:
        env = gym.make("softgrasp/GraspLift-v0", objects=obj, **ENV_OPTIONS).unwrapped
        m = env.sim.compiled(obj).model
        _ENVS[obj] = env
        _SCENE[obj] = (m.geom_contype.copy(), m.geom_conaffinity.copy(), m.body_gravcomp.copy())
    env = _ENVS[obj]
    m = env.sim.compiled(obj).model
    m.geom_contype[:], m.geom_conaffinity[:], m.body_gravcomp[:] = _SCENE[obj]
    return env


def _make_fixture(env: gym.Env, obj: str) -> None:
    """Turn the object into a kinematically driven fixture (see the module docstring): object
    geoms collide only with hand geoms, its weight is compensated, its mass raised."""
    sim = env.sim
    m, geoms, body = sim.model, sim.object_geoms(), sim.object_body()
    hand = np.setdiff1d(np.arange(m.ngeom), np.r_[geoms, m.geom(sim.blueprint.table_geom).id])
    m.geom_contype[geoms] = m.geom_conaffinity[geoms] = 2
    m.geom_contype[hand] = m.geom_conaffinity[hand] = 3  # hand: object (2) and table (1)
    m.body_gravcomp[body] = 1.0
    m.body_inertia[body] *= FIXTURE_MASS / m.body_mass[body]
    m.body_mass[body] = FIXTURE_MASS


@functools.lru_cache(maxsize=None)
def _closed_grasp(seed: int) -> bytes:
    """Approach and close on the cylinder (scene physics, no slip model); the state at FIX."""
    env = _env("cylinder_rough")
    obs, _ = env.reset(seed=seed)
    policy = ScriptedGrasp("lateral", env.control_dt)
    for _ in range(FIX):
        action = policy(obs)
        if policy.phase != "approach":
            action[:6] = 0.0  # the wrist target stays where the approach ended
        obs, _, _, _, info = env.step(action)
        assert "physics_error" not in info, info.get("physics_error")
    sim = env.sim
    state = np.empty(mujoco.mj_stateSize(sim.model, STATE))
    mujoco.mj_getState(sim.model, sim.data, state, STATE)
    return state.tobytes()


def _run(seed: int, obj: str, spec: SlipVibrationSpec, forces: list | None = None):
    """Continue the seed's closed grasp on ``obj``: hold still, then turn the cylinder."""
    closed = np.frombuffer(_closed_grasp(seed))  # first: it resets the rough cylinder's env
    env = _env(obj)
    env.reset(seed=seed)  # the episode's bookkeeping; the physics state is replaced below
    _make_fixture(env, obj)
    sim = env.sim
    m, d = sim.model, sim.data
    mujoco.mj_setState(m, d, closed, STATE)
    mujoco.mj_forward(m, d)
    vib = SlipVibration(spec)
    vib.reset(np.random.default_rng(seed))  # rough, smooth and model off draw alike
    sim.perturbations[:] = [vib]
    qpos = m.jnt_qposadr[m.body_jntadr[sim.object_body()]]
    dof = m.jnt_dofadr[m.body_jntadr[sim.object_body()]]
    home = d.qpos[qpos : qpos + 3].copy()
    action = np.zeros(7, dtype=np.float32)
    action[6] = 1.0  # closed, wrist target still
    acc, speed, excitation, normal = [], [], [], []
    for k in range(FIX, N_STEPS):
        omega = OMEGA * min(max(k - DRIVE_START + 1, 0) / RAMP, 1.0)
        d.qvel[dof : dof + 3] = (home - d.qpos[qpos : qpos + 3]) / POSITION_TIMECONST
        d.qvel[dof + 3 : dof + 6] = [0.0, 0.0, omega]
        _, _, _, _, info = env.step(action)
        assert "physics_error" not in info, info.get("physics_error")
        acc.append(info["imu_clean"][:, :3].ravel())
        speed.append(vib.slip_speed)
        excitation.append(vib.excitation)
        normal.append(vib.normal_forces.sum())
        if forces is not None:
            forces.append(d.xfrc_applied.copy())
    return Trial(np.array(acc), np.array(speed), np.array(excitation), np.array(normal)), vib


def slip_trial(seed: int, obj: str, spec: SlipVibrationSpec, forces: list | None = None) -> Trial:
    return _run(seed, obj, spec, forces)[0]


@pytest.fixture(scope="module")
def slip_results():
    """Per seed: rough with the model, smooth with the model, rough without it."""
    off = SlipVibrationSpec(gain=0.0)
    results = []
    for seed in SEEDS:
        results.append(
            {
                "rough": slip_trial(seed, "cylinder_rough", SlipVibrationSpec()),
                "smooth": slip_trial(seed, "cylinder_smooth", SlipVibrationSpec()),
                "off": slip_trial(seed, "cylinder_rough", off),
            }
        )
    return results


# -- IMU signature ----------------------------------------------------------------------
def test_the_rig_slips_steadily_and_holds_still(slip_results):
    stick = SlipVibrationSpec().stick_speed
    variation = {name: [] for name in slip_results[0]}
    hold_speed = []
    for r in slip_results:
        for name, trial in r.items():
            hold_speed.append(trial.speed(HOLD).max())
            assert hold_speed[-1] < stick, (name, hold_speed[-1])
            v = trial.speed(SLIP)
            assert 0.9 * SURFACE_SPEED < np.median(v) < 1.3 * SURFACE_SPEED, (name, np.median(v))
            variation[name].append(np.std(v) / np.mean(v))
    print(
        f"\nmax contact slip speed while holding: {1000 * max(hold_speed):.2f} mm/s; "
        "slip speed step-to-step variation (std / mean), max over seeds: "
        + ", ".join(f"{name} {max(cv):.3f}" for name, cv in variation.items())
    )
    # the rig's own slip is steady: no stick-slip bursts (the model's forces add some more)
    assert max(variation["off"]) < 0.1


def test_slip_excites_imu_far_above_the_still_grasp(slip_results):
    ratios = np.array([r["rough"].power(SLIP) / r["rough"].power(HOLD) for r in slip_results])
    control = np.array([r["off"].power(SLIP) / r["off"].power(HOLD) for r in slip_results])
    model_share = np.array([r["rough"].power(SLIP) / r["off"].power(SLIP) for r in slip_results])
    speeds = np.array([np.median(r["rough"].speed(SLIP)) for r in slip_results])
    print(
        f"\nHF power slip/hold (rough, model on) over {len(ratios)} seeds: "
        f"median {np.median(ratios):.3g}, min {ratios.min():.3g}; "
        f"model off: median {np.median(control):.3g}, min {control.min():.3g}; "
        f"slip with/without model: median {np.median(model_share):.3g}, min {model_share.min():.3g}; "
        f"median contact slip speed {1000 * np.median(speeds):.1f} mm/s "
        f"({1000 * speeds.min():.1f}-{1000 * speeds.max():.1f})"
    )
    assert (ratios >= 3.0).all(), ratios
    assert np.median(model_share) >= 2.0, model_share


def test_rough_excites_more_than_smooth_at_equal_slip_speed(slip_results):
    rough = np.array([r["rough"].power(SLIP) for r in slip_results])
    smooth = np.array([r["smooth"].power(SLIP) for r in slip_results])
    v_rough = np.array([np.median(r["rough"].speed(SLIP)) for r in slip_results])
    v_smooth = np.array([np.median(r["smooth"].speed(SLIP)) for r in slip_results])
    ratio = rough / smooth
    per_speed = (rough / v_rough) / (smooth / v_smooth)  # power per unit slip speed
    print(
        f"\nHF power rough/smooth at equal friction: median {np.median(ratio):.3g}, "
        f"min {ratio.min():.3g}, rough above smooth in {(ratio > 1.0).mean():.0%} of seeds; "
        f"per unit slip speed: median {np.median(per_speed):.3g}; "
        f"slip speed rough {1000 * np.median(v_rough):.1f} vs smooth {1000 * np.median(v_smooth):.1f} mm/s"
    )
    np.testing.assert_allclose(np.median(v_rough), np.median(v_smooth), rtol=0.2)
    assert np.median(ratio) >= 2.0, ratio
    assert (ratio > 1.0).mean() >= 0.8, ratio


def test_no_excitation_while_the_grasp_sticks(slip_results):
    stick = SlipVibrationSpec().stick_speed
    hold_mean, slip_mean = [], []
    for r in slip_results:
        for trial in (r["rough"], r["smooth"]):
            assert trial.normal[trial.periods(HOLD)].min() > 1.0  # the hand does hold the object
            # a contact below the stick speed never gets a force
            assert (trial.excitation[trial.slip_speed <= stick] == 0.0).all()
            hold_mean.append(trial.excitation[trial.periods(HOLD)].mean())
            slip_mean.append(trial.excitation[trial.periods(SLIP)].mean())
        # the still grasp sticks: no force at all
        hold = r["rough"].periods(HOLD)
        assert (r["rough"].excitation[hold] == 0.0).all(), r["rough"].slip_speed[hold].max()
    print(
        f"\nmean excitation: hold {np.mean(hold_mean):.3g} N, slip {np.mean(slip_mean):.3g} N "
        f"(rough and smooth trials)"
    )
    assert np.mean(hold_mean) < 0.01 * np.mean(slip_mean)
    assert min(slip_mean) > 0.05


# -- mechanics --------------------------------------------------------------------------
@pytest.fixture(scope="module")
def sliding_sim():
    """A simulation mid-slip (sliding contacts) and its SlipVibration, applied once."""
    _, vib = _run(0, "cylinder_rough", SlipVibrationSpec())
    sim = _ENVS["cylinder_rough"].sim
    sim.data.xfrc_applied[:] = 0.0
    vib.apply(sim)
    assert vib.excitation > 0.0 and len(vib.contact_ids) >= 3
    return sim, vib


def test_forces_are_equal_and_opposite(sliding_sim):
    sim, vib = sliding_sim
    d = sim.data
    wrench = d.xfrc_applied
    np.testing.assert_allclose(wrench[:, :3].sum(axis=0), 0.0, atol=1e-12)
    # total moment about the world origin: sum of torque + xipos x force
    moment = wrench[:, 3:].sum(axis=0) + np.cross(d.xipos, wrench[:, :3]).sum(axis=0)
    np.testing.assert_allclose(moment, 0.0, atol=1e-12)
    touched = np.flatnonzero(np.abs(wrench).sum(axis=1) > 0)
    assert set(touched) <= set(vib.contact_bodies.ravel())


def test_wrenches_match_mj_applyFT_at_the_contact_points(sliding_sim):
    sim, vib = sliding_sim
    m, d = sim.model, sim.data
    from_xfrc = np.zeros(m.nv)
    for body in range(m.nbody):
        if np.any(d.xfrc_applied[body]):
            mujoco.mj_applyFT(m, d, d.xfrc_applied[body, :3], d.xfrc_applied[body, 3:], d.xipos[body], body, from_xfrc)
    per_contact = np.zeros(m.nv)
    zero = np.zeros(3)
    for force, point, (b1, b2) in zip(vib.contact_forces, vib.contact_points, vib.contact_bodies):
        mujoco.mj_applyFT(m, d, force, zero, point, int(b2), per_contact)
        mujoco.mj_applyFT(m, d, -force, zero, point, int(b1), per_contact)
    np.testing.assert_allclose(from_xfrc, per_contact, atol=1e-10)


def test_normal_force_and_slip_velocity_match_mujoco(sliding_sim):
    sim, vib = sliding_sim
    m, d = sim.model, sim.data
    f6, v6 = np.zeros(6), np.zeros(6)
    for j, i in enumerate(vib.contact_ids):
        contact = d.contact[i]
        mujoco.mj_contactForce(m, d, int(i), f6)
        assert vib.normal_forces[j] == pytest.approx(max(f6[0], 0.0), rel=1e-9, abs=1e-12)
        vel = []
        for body in m.geom_bodyid[contact.geom]:
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, int(body), v6, 0)
            vel.append(v6[3:] + np.cross(v6[:3], contact.pos - d.xpos[body]))
        rel = vel[1] - vel[0]
        normal = contact.frame[:3]
        assert vib.slip_speeds[j] == pytest.approx(np.linalg.norm(rel - (rel @ normal) * normal), rel=1e-6, abs=1e-9)
    # the contact-frame velocity path and the cvel fallback agree
    fn, vt = vib._decode(
        sim, vib.contact_ids, d.contact.frame[vib.contact_ids].reshape(-1, 3, 3), vib.contact_points, vib.contact_bodies
    )
    np.testing.assert_allclose(fn, vib.normal_forces, rtol=1e-9)
    rows = d.contact.efc_address[vib.contact_ids][:, None] + np.array([1, 2])
    np.testing.assert_allclose(vt, d.efc_vel[rows], rtol=1e-6, atol=1e-9)  # same sign, too


def test_same_seed_gives_identical_forces():
    runs = []
    for _ in range(2):
        forces: list = []
        slip_trial(3, "cylinder_rough", SlipVibrationSpec(), forces=forces)
        runs.append(np.array(forces[Trial.periods(SLIP)]))
    assert np.abs(runs[0]).sum() > 0
    assert runs[0].tobytes() == runs[1].tobytes()


# -- the random process -----------------------------------------------------------------
def test_excitation_is_band_limited_unit_variance():
    vib = SlipVibration()
    vib.reset(np.random.default_rng(0))
    env = _env("cylinder_rough")
    env.reset(seed=0)
    vib._setup(env.sim)
    samples = np.array([vib._next_excitation().copy() for _ in range(64 * 100)])  # (T, nbody, 2)
    x = samples.reshape(len(samples), -1)
    assert np.std(x) == pytest.approx(1.0, rel=0.05)
    spectrum = (np.abs(np.fft.rfft(x - x.mean(0), axis=0)) ** 2).sum(axis=1)
    freqs = np.fft.rfftfreq(len(x), 1.0 / RATE)
    assert spectrum[freqs >= 10.0].sum() / spectrum.sum() > 0.85
    # the FIR is the band-pass's impulse response, unit energy
    h = bandpass_impulse_response((10.0, 32.0), RATE)
    assert h @ h == pytest.approx(1.0, rel=1e-6)


def test_reset_rng_is_the_only_source_of_randomness():
    env = _env("cylinder_rough")
    env.reset(seed=0)
    draws = []
    for _ in range(2):
        vib = SlipVibration()
        vib.reset(np.random.default_rng(42))
        vib._setup(env.sim)
        draws.append(np.array([vib._next_excitation().copy() for _ in range(100)]))
    assert draws[0].tobytes() == draws[1].tobytes()
    vib = SlipVibration()
    vib.reset(np.random.default_rng(43))
    vib._setup(env.sim)
    assert np.array([vib._next_excitation().copy() for _ in range(100)]).tobytes() != draws[0].tobytes()
    rng = np.random.default_rng(7)
    SlipVibration().reset(rng)
    assert rng.bit_generator.state == _advanced(np.random.default_rng(7), 1)


def _advanced(rng: np.random.Generator, draws: int) -> dict:
    for _ in range(draws):
        rng.integers(0, 2**63)
    return rng.bit_generator.state


def test_apply_before_reset_raises():
    env = _env("cylinder_rough")
    env.reset(seed=0)
    with pytest.raises(RuntimeError, match="reset"):
        SlipVibration().apply(env.sim)


# -- the spec ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("gain", -0.1),
        ("gain", float("nan")),
        ("stick_speed", -1e-3),
        ("saturation_speed", 0.0),
        ("tangential_ratio", float("inf")),
        ("clip_sigma", 0.0),
        ("band", (30.0, 10.0)),
        ("band", (0.0, 30.0)),
        ("band", "wide"),
        ("roughness", {"rough": 1.0}),
        ("roughness", {"rough": 1.0, "smooth": -0.5}),
        ("roughness", 3.0),
    ],
)
def test_spec_validation_names_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        SlipVibrationSpec(**{field: value})


def test_band_must_stay_below_nyquist():
    with pytest.raises(ValueError, match="band"):
        SlipVibrationSpec(band=(10.0, 35.0))
    with pytest.raises(ValueError, match="band"):
        bandpass_impulse_response((10.0, 40.0), RATE)


def test_spec_is_frozen_and_defaults_documented():
    spec = SlipVibrationSpec()
    with pytest.raises(dataclasses.FrozenInstanceError):
        spec.gain = 1.0  # type: ignore[misc]
    with pytest.raises(TypeError):
        spec.roughness["rough"] = 5.0  # type: ignore[index]
    assert spec.roughness["rough"] > 2 * spec.roughness["smooth"]


def test_randomize_stays_within_documented_ranges_and_is_deterministic():
    base = SlipVibrationSpec()
    rng = np.random.default_rng(0)
    drawn = [base.randomize(rng) for _ in range(200)]
    for name in ("gain", "saturation_speed", "tangential_ratio"):
        values = np.array([getattr(s, name) for s in drawn]) / getattr(base, name)
        r = RANDOMIZATION[name]
        assert values.min() >= 1 - r and values.max() <= 1 + r
        assert values.max() - values.min() > r  # it does vary
    for surface in base.roughness:
        values = np.array([s.roughness[surface] for s in drawn]) / base.roughness[surface]
        assert values.min() >= 1 - RANDOMIZATION["roughness"] and values.max() <= 1 + RANDOMIZATION["roughness"]
    assert all(s.stick_speed == base.stick_speed and s.band == base.band for s in drawn)
    again = [base.randomize(np.random.default_rng(0)) for _ in range(1)]
    assert again[0] == drawn[0]


def test_randomized_episodes_use_the_drawn_spec():
    vib = SlipVibration(randomize=True)
    vib.reset(np.random.default_rng(5))
    expected = SlipVibrationSpec().randomize(np.random.default_rng(5))
    assert vib.episode_spec == expected
    assert SlipVibration().spec == SlipVibrationSpec()


def test_spec_and_perturbation_pickle(sliding_sim):
    import copy
    import pickle

    spec = SlipVibrationSpec().randomize(np.random.default_rng(1))
    assert pickle.loads(pickle.dumps(spec)) == spec
    assert hash(copy.deepcopy(spec)) == hash(spec)
    sim, vib = sliding_sim
    clone = pickle.loads(pickle.dumps(vib))
    assert clone.episode_spec == vib.episode_spec
    assert clone._next_excitation().tobytes() == copy.deepcopy(vib)._next_excitation().tobytes()
