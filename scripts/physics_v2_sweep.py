"""The development sweeps behind physics v2 and v3 (issue 11): contact and solver settings
against how fast a grasp lets go, how much a stable grasp creeps, and what it costs.

For each variant of physics v1 (``VARIANTS``), on a development root seed (default 901, never a
dataset's): the averta2021 trials of the SoftHand (the dataset code path, 11 s each), all of
them or one (object, grasp) cell, reporting the class counts and the onset -> drop median per
cell over the failures with a drop; and, with ``--creep``, the creep test of
``tests/test_physics.py`` (:func:`softgrasp_gym.testing.scripted_grasp_run`: 200 g rough
cylinder, seeds 0-9 or ``--creep-seeds``, the largest displacement in the palm frame over 5 s
after a 1 s settling; bound 1 mm), with the process CPU time its grasps took (``--n 0`` runs
only the creep test).

Variants change the scene's ``SceneSpec`` fields or, for settings it has no field for (the
contact damping ratio, an explicit stiffness and damping, the objects' rolling friction), patch the scene builder in the worker processes; none of them is a
shipped physics but ``v1``, ``v2`` and ``v3`` (v2 with the sparse constraint Jacobian and a 1e-10
solver tolerance).

    python scripts/physics_v2_sweep.py --variant v2 --n 80
    python scripts/physics_v2_sweep.py --variant dampratio_2 --n 48 --cell handle_sphere_rough:top --creep
    python scripts/physics_v2_sweep.py --variant v3 --n 0 --creep --creep-seeds 100:140 --workers 1
"""

from __future__ import annotations

import argparse
import concurrent.futures
import dataclasses
import math
import statistics
import time

import numpy as np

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
    "v2_tolerance_1e-6": ({"contact_timeconst": 0.035, "solver_tolerance": 1e-6}, {}, {}),
    # physics v3's sweep: v2's model, other solves
    "v2_sparse": ({"contact_timeconst": 0.035, "jacobian": "sparse"}, {}, {}),
    "v2_tolerance_1e-10": ({"contact_timeconst": 0.035, "solver_tolerance": 1e-10}, {}, {}),
    "v3": ({"contact_timeconst": 0.035, "jacobian": "sparse", "solver_tolerance": 1e-10}, {}, {}),
    "v3_3substeps": ({"contact_timeconst": 0.035, "jacobian": "sparse", "solver_tolerance": 1e-10, "n_substeps": 3},
                     {}, {}),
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


def _creep(args: tuple[str, str, int]) -> tuple[float | None, float]:
    """The creep test's figure (mm) for one grasp and seed (None if the grasp did not hold), and
    the CPU seconds the episode took."""
    name, grasp, seed = args
    physics = physics_of(name)
    start = time.process_time()
    run = scripted_grasp_run("cylinder_rough", grasp, 0.2, seed, physics=physics)
    return (run["creep_mm"] if run["success"] else None), time.process_time() - start


def _seed_range(text: str) -> range:
    start, _, stop = text.partition(":")
    seeds = range(int(start), int(stop))
    if not seeds or seeds.start < 0:
        raise ValueError(f"expected START:STOP with 0 <= START < STOP, got {text!r}")
    return seeds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--variant", required=True, choices=sorted(VARIANTS))
    parser.add_argument("--n", type=int, default=80, help="trials (of --cell, if given); 0: the creep test only")
    parser.add_argument("--seed", type=int, default=901, help="development root seed")
    parser.add_argument("--cell", default=None, help="only trials of OBJECT:GRASP")
    parser.add_argument("--creep", action="store_true", help="also run the creep test's grasps (both grasps per seed)")
    parser.add_argument("--creep-seeds", default="0:10", metavar="START:STOP",
                        help="the creep test's episode seeds (default 0:10, the test's)")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    cells = sorted(f"{obj}:{grasp}" for grasp, entries in AVERTA_GRASPS.items() for obj, _ in entries)
    if args.cell is not None and args.cell not in cells:
        parser.error(f"--cell: unknown cell {args.cell!r}; the averta2021 cells are {cells}")
    if args.n < 0 or (args.n == 0 and not args.creep):
        parser.error(f"--n: must be a positive number of trials (0 only with --creep), got {args.n}")
    try:
        creep_seeds = _seed_range(args.creep_seeds)
    except ValueError as error:
        parser.error(f"--creep-seeds: {error}")
    indices, i = [], 0
    while len(indices) < args.n:
        spec = trial_spec("averta2021", i, args.seed, "softhand")
        if args.cell is None or f"{spec.object}:{spec.grasp}" == args.cell:
            indices.append(i)
        i += 1
    with concurrent.futures.ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(_trial, [(args.variant, args.seed, k) for k in indices]))
        creep = {grasp: list(pool.map(_creep, [(args.variant, grasp, s) for s in creep_seeds]))
                 for grasp in (("lateral", "top") if args.creep else ())}  # fmt: skip
    classes = {}
    for row in rows:
        key = row.get("class3", "error" if "error" in row else None)
        classes[key] = classes.get(key, 0) + 1
    fails = [r for r in rows if r.get("failed") and r.get("drop") is not None and not math.isnan(r["drop"])]
    lead = [r["drop"] - r["onset"] for r in fails]
    median = f"{statistics.median(lead):.2f} s" if lead else "n/a"
    if rows:
        print(f"{args.variant}: {len(rows)} trials of root seed {args.seed}{' (' + args.cell + ')' if args.cell else ''}; "
              f"classes {classes}; onset -> drop median {median} over {len(fails)} failures with a drop")  # fmt: skip
    for cell in sorted({r["cell"] for r in fails}):
        values = [r["drop"] - r["onset"] for r in fails if r["cell"] == cell]
        print(f"  {cell:32s} {len(values):3d} failures, median {statistics.median(values):.2f} s")
    for grasp, runs in creep.items():
        held = np.array([v for v, _ in runs if v is not None])
        cpu = sum(t for _, t in runs)
        summary = (f"median {np.median(held):.2f}, p90 {np.percentile(held, 90):.2f}, max {held.max():.2f} mm, "
                   f"{int((held >= 1.0).sum())} at or above 1 mm" if held.size else "none held")  # fmt: skip
        print(f"{args.variant}: creep, {grasp}, seeds {args.creep_seeds}: {held.size}/{len(runs)} held; {summary}; "
              f"{cpu:.1f} CPU s for the {len(runs)} episodes: " + " ".join(f"{v:.2f}" for v in held))


if __name__ == "__main__":
    main()
