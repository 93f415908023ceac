"""The development sweep behind physics v2 (issue 11): contact settings against how fast a
grasp lets go and how much a stable grasp creeps.

For each variant of physics v1 (``VARIANTS``), on a development root seed (default 901, never a
dataset's): the averta2021 trials of the SoftHand (the dataset code path, 11 s each), all of
them or one (object, grasp) cell, reporting the class counts and the onset -> drop median per
cell over the failures with a drop; and, with ``--creep``, the creep test of
``tests/test_physics.py`` (:func:`softgrasp_gym.testing.scripted_grasp_run`: 200 g rough
cylinder, seeds 0-9, the largest displacement in the palm frame over 5 s after a 1 s
settling; bound 1 mm).

Variants change the scene's ``SceneSpec`` fields or, for settings it has no field for (the
contact damping ratio, an explicit stiffness and damping, the solver tolerance, the objects'
rolling friction), patch the scene builder in the worker processes; none of them is a
shipped physics but ``v1`` and ``contact_timeconst=0.035`` (v2).

    python scripts/physics_v2_sweep.py --variant v2 --n 80
    python scripts/physics_v2_sweep.py --variant dampratio_2 --n 48 --cell handle_sphere_rough:top --creep
"""

from __future__ import annotations

import argparse
import concurrent.futures
import dataclasses
import math
import statistics

import softgrasp_gym  # noqa: F401  (registers the tasks)
from softgrasp_gym.datasets.protocols import AVERTA_GRASPS, trial_spec
from softgrasp_gym.datasets.trial import run_trial
from softgrasp_gym.testing import scripted_grasp_run
from softgrasp_gym.physics.versions import PHYSICS, PhysicsSpec
from softgrasp_gym.sim import PhysicsError

#: name -> (SceneSpec fields, builder patches, FrictionSpec fields)
VARIANTS: dict[str, tuple[dict, dict, dict]] = {
    "v1": ({}, {}, {}),
    "timeconst_30ms": ({"contact_timeconst": 0.03}, {}, {}),
    "v2": ({"contact_timeconst": 0.035}, {}, {}),
    "timeconst_40ms": ({"contact_timeconst": 0.04}, {}, {}),
    "timeconst_40ms_impratio_3000": ({"contact_timeconst": 0.04, "impratio": 3000.0}, {}, {}),
    "dampratio_1.5": ({}, {"dampratio": 1.5}, {}),
    "dampratio_2": ({}, {"dampratio": 2.0}, {}),
    "damping_x2": ({}, {"solref": (-2525.0, -202.0)}, {}),  # v1's stiffness, twice its damping
    "solimp_wide": ({}, {"solimp": (0.9, 0.99, 0.004, 0.5, 2.0)}, {}),
    "rolling_0.02": ({}, {"rolling_friction": 0.02}, {}),
    "strengthening_0.8": ({}, {}, {"strengthening": 0.8}),
    "v2_tolerance_1e-6": ({"contact_timeconst": 0.035}, {"tolerance": 1e-6}, {}),
}


def physics_of(name: str) -> PhysicsSpec:
    """The variant's physics (v1's hands and friction law), with its builder patches applied."""
    scene_fields, patches, friction_fields = VARIANTS[name]
    v1 = PHYSICS["v1"]
    _patch_builder(patches)
    return PhysicsSpec(
        f"sweep-{name}",
        scene=dataclasses.replace(v1.scene, **scene_fields),
        hands=v1.hands,
        friction=dataclasses.replace(v1.friction, **friction_fields),
    )


_PATCHED: list[dict] = []  # the patches this process applied (a worker runs one variant)


def _patch_builder(patches: dict) -> None:
    """Apply settings ``SceneSpec`` has no field for to every scene this process builds (once)."""
    if not patches or patches in _PATCHED:
        return
    if _PATCHED:
        raise RuntimeError(f"this process already builds scenes with {_PATCHED[0]}; run one variant per process")
    _PATCHED.append(patches)
    from softgrasp_gym.models import objects, scene

    if "rolling_friction" in patches:
        objects.ROLLING_FRICTION = patches["rolling_friction"]
    configure = scene._configure

    def patched(spec, scene_spec):
        configure(spec, scene_spec)
        if "dampratio" in patches:
            spec.default.geom.solref = [scene_spec.contact_timeconst, patches["dampratio"]]
        if "solref" in patches:
            spec.default.geom.solref = list(patches["solref"])
        if "solimp" in patches:
            spec.default.geom.solimp = list(patches["solimp"])
        if "tolerance" in patches:
            spec.option.tolerance = patches["tolerance"]

    scene._configure = patched


def _trial(args: tuple[str, int, int]) -> dict:
    name, root_seed, index = args
    spec = trial_spec("averta2021", index, root_seed, "softhand")
    try:
        labels = run_trial(spec, physics=physics_of(name)).labels
    except PhysicsError as error:  # a diverged trial (the datasets would retry it)
        return {"cell": f"{spec.object}:{spec.grasp}", "error": str(error)}
    return {"cell": f"{spec.object}:{spec.grasp}", "class3": labels.class3, "failed": labels.failed,
            "onset": labels.onset_time, "drop": labels.drop_time}  # fmt: skip


def _creep(args: tuple[str, str, int]) -> float | None:
    """The creep test's figure (mm) for one grasp and seed; None if the grasp did not hold."""
    name, grasp, seed = args
    run = scripted_grasp_run("cylinder_rough", grasp, 0.2, seed, physics=physics_of(name))
    return run["creep_mm"] if run["success"] else None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--variant", required=True, choices=sorted(VARIANTS))
    parser.add_argument("--n", type=int, default=80, help="trials (of --cell, if given)")
    parser.add_argument("--seed", type=int, default=901, help="development root seed")
    parser.add_argument("--cell", default=None, help="only trials of OBJECT:GRASP")
    parser.add_argument("--creep", action="store_true", help="also run the creep test's 20 grasps")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    cells = sorted(f"{obj}:{grasp}" for grasp, entries in AVERTA_GRASPS.items() for obj, _ in entries)
    if args.cell is not None and args.cell not in cells:
        parser.error(f"--cell: unknown cell {args.cell!r}; the averta2021 cells are {cells}")
    if args.n < 1:
        parser.error(f"--n: must be a positive number of trials, got {args.n}")
    indices, i = [], 0
    while len(indices) < args.n:
        spec = trial_spec("averta2021", i, args.seed, "softhand")
        if args.cell is None or f"{spec.object}:{spec.grasp}" == args.cell:
            indices.append(i)
        i += 1
    with concurrent.futures.ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(_trial, [(args.variant, args.seed, k) for k in indices]))
        creep = {grasp: list(pool.map(_creep, [(args.variant, grasp, s) for s in range(10)]))
                 for grasp in (("lateral", "top") if args.creep else ())}  # fmt: skip
    classes = {}
    for row in rows:
        key = row.get("class3", "error" if "error" in row else None)
        classes[key] = classes.get(key, 0) + 1
    fails = [r for r in rows if r.get("failed") and r.get("drop") is not None and not math.isnan(r["drop"])]
    lead = [r["drop"] - r["onset"] for r in fails]
    median = f"{statistics.median(lead):.2f} s" if lead else "n/a"
    print(f"{args.variant}: {len(rows)} trials of root seed {args.seed}{' (' + args.cell + ')' if args.cell else ''}; "
          f"classes {classes}; onset -> drop median {median} over {len(fails)} failures with a drop")  # fmt: skip
    for cell in sorted({r["cell"] for r in fails}):
        values = [r["drop"] - r["onset"] for r in fails if r["cell"] == cell]
        print(f"  {cell:32s} {len(values):3d} failures, median {statistics.median(values):.2f} s")
    for grasp, values in creep.items():
        held = [v for v in values if v is not None]
        print(f"  creep, {grasp}: {len(held)}/10 held, max {max(held):.2f} mm: " + " ".join(f"{v:.2f}" for v in held))


if __name__ == "__main__":
    main()
