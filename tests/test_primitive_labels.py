"""Action-primitive labels (physics/primitive_labels.py): the rules on a stand-in simulation,
and the labels scripted episodes of each primitive must produce, in order, in every task."""

from __future__ import annotations

import dataclasses
import math
from itertools import groupby

import gymnasium as gym
import numpy as np
import pytest

import softgrasp_gym  # noqa: F401
from softgrasp_gym.controllers.push import TablePush
from softgrasp_gym.controllers.scripted import ScriptedGrasp
from softgrasp_gym.models.scene import SceneSpec
from softgrasp_gym.physics.primitive_labels import PRIMITIVES, PrimitiveLabeler, PrimitiveLabelSpec, object_tilt

SPEC = PrimitiveLabelSpec()
DT = 1.0 / 70.0


class StandIn:
    """The accessors the labeller reads, set by hand."""

    def __init__(self, **state) -> None:
        self.time = 0.0
        self.scene = SceneSpec()
        self.touching, self.on_table, self.command, self.encoder = False, False, 0.0, 0.0
        self.com, self.quat = np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0])
        self.target = (np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0]))
        self.set(**state)

    def set(self, **state) -> StandIn:
        for key, value in state.items():
            setattr(self, key, value)
        return self

    def touch(self, hand=None):
        return self.touching, self.on_table

    def closure_command(self, hand=None):
        return self.command

    def closure(self, hand=None):
        return self.encoder

    def object_com(self, obj=None):
        return np.asarray(self.com, dtype=float)

    def object_pose(self, obj=None):
        return np.asarray(self.com, dtype=float), np.asarray(self.quat, dtype=float)

    def wrist_target(self, hand=None):
        return tuple(np.asarray(v, dtype=float) for v in self.target)


def tilted(angle: float) -> np.ndarray:
    return np.array([math.cos(angle / 2), math.sin(angle / 2), 0.0, 0.0])


def turned(angle: float) -> np.ndarray:
    return np.array([math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2)])


def label(moved=(0.0, 0.0, 0.0), shifted=(0.0, 0.0, 0.0), turn: float = 0.0, closed: float = 0.0, **state) -> str:
    """The label of a sample ``slide_window`` s after one at which the object was ``moved``
    (m), the wrist target ``shifted`` (m) and ``turn`` (rad) and the closure ``closed`` away,
    both in ``state``."""
    labeler, sim = PrimitiveLabeler(), StandIn(**state)
    com = np.asarray(sim.com, dtype=float)
    labeler.update(sim.set(com=com - np.asarray(moved), target=(-np.asarray(shifted), turned(-turn)), encoder=-closed))
    return labeler.update(sim.set(time=SPEC.slide_window, com=com, target=(np.zeros(3), turned(0.0)), encoder=0.0))


SLID = SPEC.slide_speed * SPEC.slide_window  # the displacement over the window that is a slide


def test_each_rule_and_its_threshold():
    table = {"touching": True, "on_table": True}
    assert label() == "rest"
    window = SPEC.slide_window
    assert label(shifted=(0, 0, SPEC.rest_speed * window * 1.2)) == "approach"
    assert label(turn=SPEC.rest_rotation * window * 1.2) == "approach"
    assert label(shifted=(SPEC.rest_speed * window * 0.8, 0, 0), turn=SPEC.rest_rotation * window * 0.8) == "rest"
    assert label(**table) == "approach"
    assert label(**table, command=1.0) == "close"
    assert label(touching=True, command=1.0) == "close"  # lifted in the closed hand
    assert label(command=1.0) == "rest"  # closed on nothing, still
    assert label(command=1.0, closed=SPEC.close_speed * window * 1.2) == "close"  # closing, short of it
    assert label(command=1.0, closed=SPEC.close_speed * window * 0.8) == "rest"
    assert label(closed=SPEC.close_speed * window * 1.2) == "rest"  # command off: not a closing
    assert label(**table, moved=(SLID * 1.2, 0, 0)) == "slide"
    assert label(**table, moved=(0, -SLID * 1.2, 0)) == "slide"
    assert label(**table, moved=(SLID * 0.8, 0, 0)) == "approach"
    assert label(**table, moved=(0, 0, SLID * 5)) == "approach"  # lifted, not slid
    assert label(**table, moved=(SLID * 1.2, 0, 0), command=1.0) == "close"
    assert label(touching=True, moved=(SLID * 5, 0, 0)) == "approach"  # off the table: no slide
    edge = SceneSpec().table_half_size[1] - SPEC.edge_distance
    assert label(**table, com=[0, edge + 0.01, 0.02]) == "edge"
    assert label(**table, com=[-(edge + 0.01), 0, 0.02], command=1.0) == "edge"
    assert label(**table, com=[0, edge - 0.01, 0.02]) == "approach"
    assert label(**table, quat=tilted(SPEC.flip_tilt + 0.05)) == "flip"
    assert label(**table, quat=tilted(SPEC.flip_tilt - 0.05)) == "approach"
    assert label(touching=True, quat=tilted(math.pi / 2)) == "approach"  # in the air: no flip
    assert label(on_table=True, quat=tilted(math.pi / 2)) == "rest"  # untouched


def test_precedence_flip_slide_edge_close():
    edge = [0, SceneSpec().table_half_size[1] - 0.01, 0.02]
    state = {"touching": True, "on_table": True, "com": edge, "moved": (SLID * 2, 0, 0), "quat": tilted(1.0)}
    assert label(**state) == "flip"
    assert label(**{**state, "quat": tilted(0.0)}) == "slide"
    assert label(**{**state, "quat": tilted(0.0), "moved": (0, 0, 0)}) == "edge"


def test_the_slide_needs_the_displacement_within_the_window():
    labeler, sim = PrimitiveLabeler(), StandIn(touching=True, on_table=True)
    labeler.update(sim)
    sim.set(time=2 * SPEC.slide_window, com=np.array([SLID * 1.5, 0.0, 0.0]))  # slower than slide_speed
    assert labeler.update(sim) == "approach"
    sim.set(time=2 * SPEC.slide_window + DT, com=np.array([SLID * 3.0, 0.0, 0.0]))
    assert labeler.update(sim) == "slide"


def test_contacts_are_held_then_forgotten_and_reset_clears_them():
    labeler = PrimitiveLabeler()
    sim = StandIn(touching=True, on_table=True, command=1.0)
    assert labeler.update(sim) == "close"
    sim.set(touching=False, on_table=False)
    held = []
    for k in range(1, 12):
        sim.set(time=k * DT, target=(np.array([0.001 * k, 0.0, 0.0]), turned(0.0)))  # 0.07 m/s
        held.append(labeler.update(sim))
    n_held = int(math.floor(SPEC.hold / DT + 1e-9))
    assert held == ["close"] * n_held + ["approach"] * (11 - n_held)
    sim.set(time=0.0, touching=True)
    labeler.update(sim)
    sim.set(time=DT, touching=False)
    labeler.reset()
    assert labeler.update(sim) == "rest"  # no contact held, no earlier target to move from


def test_update_is_idempotent_per_sample():
    labeler = PrimitiveLabeler()
    sim = StandIn(touching=True, command=1.0)
    assert labeler.update(sim) == "close"
    sim.set(touching=False, command=0.0)  # the same time: the same sample
    assert labeler.update(sim) == "close"


@pytest.mark.parametrize("field", [f.name for f in dataclasses.fields(PrimitiveLabelSpec)])
@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf])
def test_bad_thresholds_are_value_errors(field, value):
    with pytest.raises(ValueError, match=field):
        PrimitiveLabelSpec(**{field: value})


def test_object_tilt():
    assert object_tilt(np.array([1.0, 0.0, 0.0, 0.0])) == 0.0
    assert object_tilt(tilted(0.7)) == pytest.approx(0.7)
    yawed = np.array([math.cos(0.6), 0.0, 0.0, math.sin(0.6)])
    assert object_tilt(yawed) == pytest.approx(0.0, abs=1e-7)  # yaw is not a tilt


# --- scripted episodes ---------------------------------------------------------------------


def runs(labels: list[str]) -> list[str]:
    """The labels with repeats collapsed."""
    return [key for key, _ in groupby(labels)]


def in_order(labels: list[str], expected: list[str]) -> bool:
    """Whether ``expected`` occurs in ``labels`` as a subsequence."""
    it = iter(labels)
    return all(any(label == e for label in it) for e in expected)


def play(env, actions, seed: int = 0):
    """Run the actions; the labels (the reset's first) and the object poses."""
    _, info = env.reset(seed=seed)
    sim = env.unwrapped.task.sim
    labels, poses = [info["labels"]["action_primitive"]], [sim.object_pose()]
    for action in actions:
        _, _, terminated, truncated, info = env.step(action)
        labels.append(info["labels"]["action_primitive"])
        poses.append(sim.object_pose())
        if terminated or truncated:
            break
    return labels, poses, info


def test_labels_are_in_every_single_hand_task_info():
    for env_id in ("softgrasp/GraspLift-v0", "softgrasp/SlipHold-v0", "softgrasp/PrimitiveSelect-v0"):
        env = gym.make(env_id)
        _, info = env.reset(seed=1)
        assert info["labels"]["action_primitive"] in PRIMITIVES
        env.close()


def test_scripted_top_grasp_rests_approaches_and_closes():
    env = gym.make("softgrasp/GraspLift-v0", objects="cylinder_rough")
    script = ScriptedGrasp("top", 1.0 / 70.0)
    _, info = env.reset(seed=0)
    labels = [info["labels"]["action_primitive"]]
    obs = None
    for _ in range(400):
        obs, _, terminated, truncated, info = env.step(script(obs))
        labels.append(info["labels"]["action_primitive"])
        if terminated or truncated:
            break
    env.close()
    assert labels[0] == "rest"  # settled, the hand still
    assert runs(labels) == ["rest", "approach", "close"]
    assert info["lift_height"] > 0.05 and labels[-1] == "close"  # lifted in the closed hand


def test_push_along_the_table_slides_the_object_to_the_edge():
    env = gym.make("softgrasp/GraspLift-v0", objects="everyday_box_rough", grasp="lateral")
    push = TablePush(DT, duration=8.0)
    labels, poses, _ = play(env, push.actions(round((2 * push.wait + push.duration) / DT)))  # no closing
    env.close()
    y = np.array([p[0][1] for p in poses])
    assert y[-1] - y[0] > 0.25  # the push carried the box across the table
    assert runs(labels)[:3] == ["rest", "approach", "slide"] and runs(labels)[-1] == "edge"
    assert labels.count("slide") > 0.5 * (push.duration / DT)  # most of the push
    first_edge = labels.index("edge")
    assert SceneSpec().table_half_size[1] - y[first_edge] < SPEC.edge_distance
    assert "flip" not in labels and "close" not in labels


def test_a_push_to_the_edge_then_a_grasp_there_is_an_edge_grasp():
    env = gym.make("softgrasp/GraspLift-v0", objects="everyday_box_rough", grasp="lateral")
    push = TablePush(DT, duration=8.0)
    labels, _, _ = play(env, push.actions(700))
    env.close()
    closing = round((2 * push.wait + push.duration) / DT)  # the first sample of the closure command
    assert in_order(runs(labels), ["rest", "approach", "slide", "edge"])
    assert set(labels[closing : closing + 20]) == {"edge"}  # closing on the box at the edge


def test_push_on_a_tall_object_flips_it_over():
    env = gym.make("softgrasp/GraspLift-v0", objects="cylinder_rough", grasp="lateral")
    push = TablePush(DT, duration=4.0)
    labels, poses, _ = play(env, push.actions(round((push.wait + push.duration) / DT)))
    env.close()
    assert object_tilt(poses[-1][1]) > math.radians(60)  # turned over onto its side
    assert in_order(runs(labels), ["approach", "slide", "flip"])
    first_flip = labels.index("flip")
    assert object_tilt(poses[first_flip][1]) > SPEC.flip_tilt
    assert all(object_tilt(q) <= SPEC.flip_tilt for _, q in poses[:first_flip])


def test_the_chapters_slide_primitive_drags_a_flat_object():
    env = gym.make("softgrasp/PrimitiveSelect-v0", objects="household_train_flat0_smooth")
    labels, poses, info = play(env, [7] * 1400)  # Slide
    env.close()
    assert info["primitive"] == "slide"
    # the hand slides on over the object, then closes on nothing short of the table's edge
    assert in_order(runs(labels), ["rest", "approach", "slide", "approach", "close"])
    xy = np.array([p[0][:2] for p in poses])
    slid = [k for k, name in enumerate(labels) if name == "slide"]
    assert np.linalg.norm(xy[slid[-1]] - xy[slid[0]]) > 0.01  # dragged, if only 1-2 cm (README)
    assert "edge" not in labels  # it stays where it was dragged to


def test_reactive_adapt_closes_after_the_contact():
    env = gym.make("softgrasp/ReactiveAdapt-v0")
    labels, _, _ = play(env, [0] * 1100, seed=1)
    env.close()
    assert labels[0] == "approach"  # the reset's pre-roll ends touching, before closing
    assert in_order(runs(labels), ["approach", "close"])


def test_slip_hold_starts_in_the_closed_hand():
    env = gym.make("softgrasp/SlipHold-v0")
    _, info = env.reset(seed=0)
    env.close()
    assert info["lifted_at_start"] and info["labels"]["action_primitive"] == "close"


def test_dual_arm_recovery_labels_both_hands():
    env = gym.make("softgrasp/DualArmRecovery-v0")
    _, info = env.reset(seed=0)
    env.close()
    assert info["labels"]["action_primitive"] == "close"  # the holder carries the object
    assert info["labels"]["helper_action_primitive"] == "rest"  # the helper waits at home


def test_table_push_plays_its_segments_and_rejects_bad_settings():
    push = TablePush(DT, wait=0.1, height=0.01, speed=0.05, duration=0.5, close_time=0.2)
    actions = push.actions(200)
    assert actions.shape == (200, 7) and actions.dtype == np.float32
    wait, rise, run = round(0.1 / DT), round(0.01 / 0.05 / DT), round(0.5 / DT)
    assert not actions[:wait, :6].any() and (actions[: wait + rise + run + wait, 6] == -1.0).all()
    assert actions[wait : wait + rise, 2] == pytest.approx(0.05 / 0.25)  # up
    assert actions[wait + rise : wait + rise + run, 1] == pytest.approx(0.05 / 0.25)  # along +y
    closing = wait + rise + run + wait
    assert (actions[closing:, 6] == 1.0).all() and actions[-1, 2] == pytest.approx(push.lift_speed / 0.25)
    for bad in ({"grasp": "side"}, {"speed": -0.1}, {"speed": 1.0}, {"duration": math.nan}, {"control_dt": 0.0}):
        with pytest.raises(ValueError):
            TablePush(**{"control_dt": DT, **bad})
