"""MuJoCo solver options on a held grasp: bare ``mj_step`` rate against how far the object drifts.

The scripted lateral grasp of the rough cylinder on GraspLift-``--physics`` (default v2) is run to
its hold (``--settle`` env steps); from that state each variant of the model's solver options
is stepped ``--steps`` times with bare ``mujoco.mj_step`` (controls frozen, no friction-model
or vibration updates, so only the solver differs) and reports its CPU rate, the mean solver
iterations per step and the object's displacement in the palm frame at the end. A variant
that lets the object leave the hand is no speed-up. Physics v3 took the sparse Jacobian and
the 1e-10 tolerance from this comparison (README, "Physics v3").

    python benchmarks/solver_options.py [--physics v2] [--steps 2800] [--repeats 3]
"""

from __future__ import annotations

import argparse
import copy
import statistics
import time

import gymnasium as gym
import mujoco
import numpy as np

import softgrasp_gym  # noqa: F401  (registers the tasks)
from softgrasp_gym.arguments import positive_int
from softgrasp_gym.controllers import ScriptedGrasp

#: name -> mjOption fields set on a copy of the model
VARIANTS: dict[str, dict] = {
    "as built": {},
    "sparse Jacobian": {"jacobian": mujoco.mjtJacobian.mjJAC_SPARSE},
    "tolerance 1e-10": {"tolerance": 1e-10},
    "sparse, tolerance 1e-10 (v3)": {"jacobian": mujoco.mjtJacobian.mjJAC_SPARSE, "tolerance": 1e-10},
    "line search 20 iterations": {"ls_iterations": 20},
    "line search 10 iterations": {"ls_iterations": 10},
    "CG solver": {"solver": mujoco.mjtSolver.mjSOL_CG},
    "PGS solver": {"solver": mujoco.mjtSolver.mjSOL_PGS},
}


def held_state(physics: str, settle: int):
    """The model and a copy of the data of the scripted lateral grasp ``settle`` steps in."""
    env = gym.make(f"softgrasp/GraspLift-{physics}", hand="softhand", imu_layout="arapi16",
                   objects="cylinder_rough", grasp="lateral", imu_noise=False)  # fmt: skip
    obs, _ = env.reset(seed=0)
    sim = env.unwrapped.sim
    policy = ScriptedGrasp("lateral", env.unwrapped.control_dt)
    for _ in range(settle):
        obs, *_ = env.step(policy(obs))
    if policy.phase != "holding":
        raise RuntimeError(f"the scripted grasp is in phase {policy.phase!r} after {settle} steps, not holding")
    return sim.model, copy.deepcopy(sim.data), sim


def run(model, start, variant: dict, steps: int, in_palm) -> tuple[float, float, float]:
    """CPU steps/s, mean solver iterations and the object's final drift in the palm (mm)."""
    m, d = copy.deepcopy(model), copy.deepcopy(start)
    for field, value in variant.items():
        setattr(m.opt, field, value)
    before = in_palm(d)
    iterations = 0
    t0 = time.process_time()
    for _ in range(steps):
        mujoco.mj_step(m, d)
        iterations += int(d.solver_niter[0])
    rate = steps / (time.process_time() - t0)
    return rate, iterations / steps, 1000.0 * float(np.linalg.norm(in_palm(d) - before))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--physics", default="v2", choices=["v1", "v2", "v3"])
    parser.add_argument("--settle", type=positive_int, default=450, help="env steps of the scripted grasp before timing")
    parser.add_argument("--steps", type=positive_int, default=2800, help="bare mj_step calls per variant (2800: 10 s on v2)")
    parser.add_argument("--repeats", type=positive_int, default=3, help="interleaved rounds; the rate is their median")
    args = parser.parse_args()
    model, start, sim = held_state(args.physics, args.settle)
    palm, obj = model.site(sim.blueprint.hand.palm_site).id, model.body(sim.blueprint.obj.body).id

    def in_palm(d) -> np.ndarray:  # the labels' palm frame
        return d.site_xmat[palm].reshape(3, 3).T @ (d.xpos[obj] - d.site_xpos[palm])

    rates = {name: [] for name in VARIANTS}
    for _ in range(args.repeats):
        for name, variant in VARIANTS.items():
            rate, iterations, drift = run(model, start, variant, args.steps, in_palm)
            rates[name].append((rate, iterations, drift))
    base = statistics.median(r for r, _, _ in rates["as built"])
    print(f"GraspLift-{args.physics}, SoftHand, held lateral grasp of the rough cylinder: {args.steps} bare "
          f"mj_step from step {args.settle}, median of {args.repeats} rounds (CPU)")  # fmt: skip
    print(f"{'variant':30s} {'mj_step/s':>10s} {'vs built':>9s} {'iterations':>10s} {'drift, mm':>10s}")
    for name, runs in rates.items():
        rate = statistics.median(r for r, _, _ in runs)
        _, iterations, drift = runs[-1]
        print(f"{name:30s} {rate:10.0f} {rate / base:8.2f}x {iterations:10.2f} {drift:10.2f}")


if __name__ == "__main__":
    main()
