"""Which way an object leaves a lateral grasp when the grip goes: why ``averta2021``'s lateral
grasps (palm vertical, long fingers horizontal) give ``central`` slips and not ``lateral`` ones.

Each handle that the protocol grasps laterally (:data:`AVERTA_GRASPS`) is grasped by the
protocol's scripted lateral grasp, lifted, and then loses its grip entirely: the motor's force
limit falls to 0.1 % of nominal over 1 s, 0.5-2 s after lift-off, with no pull. That is the
deepest and fastest sag the scenario takes. It is run with the SoftHand drive's backdrive
damping at the values given (physics v3 has 1000 N s/m; 0 is a fully backdrivable drive),
at 200 and 700 g of added mass, for the env seeds given. Printed per run: the 3-class label,
the onset and the drop (s after the lift start), and the object's displacement in the palm
frame at the onset: along the palm normal (z, out of the palm), down (-y; in a lateral grasp
palm y is the world's vertical, across the long fingers) and along x.

    python scripts/lateral_grasp_exit.py --damping 0 250 1000 --seeds 1 2 3
"""

from __future__ import annotations

import argparse
import dataclasses

from softgrasp_gym import arguments
from softgrasp_gym.datasets.protocols import AVERTA_GRASPS, trial_spec
from softgrasp_gym.datasets.trial import make_trial_env, scripted_controller
from softgrasp_gym.models.hands.softhand import SoftHandSpec
from softgrasp_gym.models.objects import OBJECTS
from softgrasp_gym.physics.versions import PHYSICS

DEVELOPMENT_ROOT_SEED = 7777  # the spec's root seed; only its protocol fields are used
ADDED_MASSES = (0.2, 0.7)  # kg, the ends of Averta's added-mass range
DURATION = 11.0  # s, the averta2021 trial


def run(obj: str, damping: float, added_mass: float, seed: int) -> dict:
    """One lateral grasp that loses its grip: its labels and the displacement at the onset."""
    physics = dataclasses.replace(PHYSICS["v3"], name=f"v3_backdrive_{damping:g}",
                                  hands=(("softhand", SoftHandSpec(backdrive_damping=damping)),))  # fmt: skip
    mass = OBJECTS[obj].base_mass + added_mass
    spec = dataclasses.replace(
        trial_spec("averta2021", 0, DEVELOPMENT_ROOT_SEED, "softhand"), object=obj, grasp="lateral",
        env_seed=seed, weak_effort=(0.001, 0.001), weak_ramp=(1.0, 1.0), pull_force=(0.0, 0.0),
        mass_range=(mass, mass),
    )  # fmt: skip
    env = make_trial_env(spec, physics)
    obs, _ = env.reset(seed=seed)
    policy = scripted_controller(spec.grasp, spec.lift_speed, env.control_dt)
    labeler, reference, at_onset = env.task.labeler, None, None
    for _ in range(int(round(DURATION / env.control_dt))):
        obs, _, _, _, info = env.step(policy(obs))
        if "physics_error" in info:
            raise RuntimeError(f"{obj}, damping {damping:g}, seed {seed}: {info['physics_error']}")
        com = env.sim.object_com_in_palm()[0]
        if reference is None and labeler.lift_time is not None:
            reference = com
        if at_onset is None and labeler.onset_time is not None:
            at_onset = com - (reference if reference is not None else com)
    touching, on_table = env.sim.contacts()
    labels = labeler.finish(held_at_end=bool(touching.any()) and not on_table)
    env.close()
    after = (lambda t: None if t is None or labels.lift_time is None else t - labels.lift_time)
    return {"class3": labels.class3, "onset": after(labels.onset_time), "drop": after(labels.drop_time),
            "at_onset_mm": None if at_onset is None else 1000.0 * at_onset}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--damping", type=arguments.non_negative_float, nargs="+", default=[0.0, 250.0, 1000.0],
                        help="backdrive damping values, N s/m (v3: 1000)")
    parser.add_argument("--seeds", type=arguments.seed, nargs="+", default=[1, 2, 3], help="env seeds")
    args = parser.parse_args()
    objects = [name for name, _ in AVERTA_GRASPS["lateral"]]
    fmt = lambda t: "-" if t is None else f"{t:.2f}"  # noqa: E731
    print("object | damping N s/m | added kg | seed | class | onset s | drop s | at onset: out of palm (-z) / down (-y) / x mm")
    for obj in objects:
        for damping in args.damping:
            for added in ADDED_MASSES:
                for seed in args.seeds:
                    r = run(obj, damping, added, seed)
                    d = r["at_onset_mm"]
                    moved = "-" if d is None else f"{-d[2]:.1f} / {-d[1]:.1f} / {d[0]:.1f}"
                    print(f"{obj} | {damping:g} | {added} | {seed} | {r['class3']} | {fmt(r['onset'])} | {fmt(r['drop'])} | {moved}",
                          flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
