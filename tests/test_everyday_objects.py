"""The ``everyday`` protocol's twelve household objects: catalogue, documented dimensions and a
scripted-grasp smoke test. Generic properties (mass, friction, rest, grasp targets) are covered
for every object by ``test_objects.py``."""

from __future__ import annotations

import re

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import softgrasp_gym  # noqa: F401  (registers the envs)
import softgrasp_gym.models.objects as objects_module
from softgrasp_gym.controllers.scripted import TALL_OBJECT_HEIGHT, ScriptedGrasp, grasp_for
from softgrasp_gym.models.objects import OBJECT_GROUPS, OBJECTS, build_object, resolve_objects

EVERYDAY = OBJECT_GROUPS["everyday"]
ITEMS = (
    "sauce_bottle", "apple", "tennis_ball", "squeeze_tube", "mug", "box", "saucepan",
    "water_bottle", "food_box", "shampoo_bottle", "lshape",
)  # fmt: skip
# The parts resting on the table; handles, caps, necks and seals are off it.
BASE_PARTS = {"geom", "body", "upright", "foot"}


def documented_rows() -> dict[str, dict]:
    """The object table of the objects module's docstring, by object name."""
    rows = {}
    for line in objects_module.__doc__.splitlines():
        match = re.match(r"\| ``(everyday_\w+)`` \|(.*)\|\s*$", line)
        if match:
            _, shape, extents, mass, surface, grasp = (c.strip() for c in match[2].split("|"))
            rows[match[1]] = dict(
                shape=shape,
                extents=[float(v) / 1000 for v in extents.split(" x ")],
                base_mass=float(mass) / 1000,
                surface=surface,
                grasp=grasp,
            )
    return rows


def compiled(name):
    spec = mujoco.MjSpec()
    bp = build_object(spec, OBJECTS[name])
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data, bp


def geom_box(model, data, name):
    """World-frame (low, high) corners of a geom's bounding box (exact at right angles)."""
    g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)
    centre, half = model.geom_aabb[g][:3], model.geom_aabb[g][3:]
    signs = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T
    corners = (centre + signs * half) @ data.geom_xmat[g].reshape(3, 3).T + data.geom_xpos[g]
    return corners.min(axis=0), corners.max(axis=0)


def test_twelve_everyday_objects():
    assert len(EVERYDAY) == len(set(EVERYDAY)) == 12
    assert resolve_objects("everyday") == EVERYDAY
    assert set(EVERYDAY) <= set(OBJECT_GROUPS["all"])
    for item in ITEMS:
        assert any(name.startswith(f"everyday_{item}_") for name in EVERYDAY), item
    assert {"everyday_lshape_rough", "everyday_lshape_smooth"} <= set(EVERYDAY)
    for name in EVERYDAY:
        obj = OBJECTS[name]
        assert obj.family == "everyday" and name.endswith(f"_{obj.surface}")
    # the everyday L is the eigen L under a new name
    for surface in ("rough", "smooth"):
        eigen, everyday = OBJECTS[f"lshape_{surface}"], OBJECTS[f"everyday_lshape_{surface}"]
        assert (everyday.shape, everyday.size) == (eigen.shape, eigen.size)
    surfaces = {name.rsplit("_", 1)[1] for name in EVERYDAY}
    assert surfaces == {"rough", "smooth"}
    assert OBJECTS["everyday_apple_smooth"].surface == "smooth"
    assert OBJECTS["everyday_tennis_ball_rough"].surface == "rough"


def test_documented_table_matches_the_objects():
    rows = documented_rows()
    assert sorted(rows) == sorted(EVERYDAY)
    for name, row in rows.items():
        obj = OBJECTS[name]
        assert row["shape"] == obj.shape, name
        assert row["surface"] == obj.surface, name
        assert row["base_mass"] == pytest.approx(obj.base_mass, abs=1e-9), name
        assert row["grasp"] == grasp_for(name), name
        assert (row["grasp"] == "lateral") == (obj.height >= TALL_OBJECT_HEIGHT), name
        model, data, bp = compiled(name)
        boxes = [geom_box(model, data, g) for g in bp.geoms]
        low = np.min([b[0] for b in boxes], axis=0)
        high = np.max([b[1] for b in boxes], axis=0)
        np.testing.assert_allclose(high - low, row["extents"], atol=5e-5, err_msg=name)
        assert low[2] == pytest.approx(0.0, abs=1e-9), name  # base at the body origin
        assert high[2] == pytest.approx(obj.height), name
        # sized for the hand: every extent 40-200 mm
        assert np.all(high - low >= 0.040 - 1e-9) and np.all(high - low <= 0.200 + 1e-9), name


@pytest.mark.parametrize("name", EVERYDAY)
def test_only_the_base_touches_the_table(name):
    model, data, bp = compiled(name)
    for geom in bp.geoms:
        low = geom_box(model, data, geom)[0][2]
        if geom.removeprefix(f"{bp.body}_") in BASE_PARTS:
            assert low == pytest.approx(0.0, abs=1e-9), geom
        else:
            assert low > 0.003, f"{geom} reaches down to {low * 1e3:.1f} mm"


def test_handles_point_away_from_the_fingers():
    # fingers extend along +x in both grasps: handles and the tube's cap are on the -x side
    for name, part in [
        ("everyday_mug_smooth", "handle_grip"),
        ("everyday_saucepan_smooth", "handle"),
        ("everyday_squeeze_tube_smooth", "cap"),
    ]:
        model, data, _ = compiled(name)
        assert geom_box(model, data, f"object_{part}")[1][0] < 0.0, name


# --- scripted grasp smoke test ---------------------------------------------------------------

SEEDS = (0, 1)
MASS = 0.3  # kg, inside the protocol's 0.2-0.7 kg
#: Known solver ejections of the scripted grasp (a physics defect, not a test to relax): the
#: lying smooth tube spins past 80 rad/s while the top grasp closes on it (seed 1, 0.83 s,
#: with 20 ms contacts; seed 5 with 10 ms). Strict: the test fails once the physics is fixed.
EJECTS = {"everyday_squeeze_tube_smooth"}
GRASP_CASES = [pytest.param(n, marks=pytest.mark.xfail(strict=True, reason="solver ejection")) if n in EJECTS
               else n for n in EVERYDAY]  # fmt: skip


@pytest.mark.parametrize("name", GRASP_CASES)
def test_scripted_grasp_runs(name):
    """The scripted grasp runs without a physics error; whether it holds is reported only."""
    grasp = grasp_for(name)
    env = gym.make(
        "softgrasp/GraspLift-v0",
        objects=name,
        grasp=grasp,
        imu_noise=False,
        mass_range=(MASS, MASS),
    )
    agent = ScriptedGrasp(grasp, env.unwrapped.control_dt)
    held, lifts = 0, []
    for seed in SEEDS:
        obs, _ = env.reset(seed=seed)
        agent.reset()
        lift = 0.0
        while True:
            obs, _, terminated, truncated, info = env.step(agent(obs))
            assert "physics_error" not in info, f"{name} seed {seed}: {info['physics_error']}"
            lift = max(lift, info["lift_height"])
            if terminated or truncated:
                break
        held += bool(info["is_success"])
        lifts.append(lift)
    env.close()
    lifted = ", ".join(f"{1000 * v:.0f}" for v in lifts)
    print(f"\n{name} ({grasp}): held {held}/{len(SEEDS)}, max lift {lifted} mm", end="")
