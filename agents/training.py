"""Stable-Baselines3 training of softgrasp tasks (``softgrasp train``).

A run trains ``algo`` on ``env_id`` with the hyper-parameters of ``agents/hyperparams``
on ``n_envs`` environments in one process (``DummyVecEnv``, one torch thread: the env's
physics dominates) or, with ``vec_env: subproc``, one process each (``SubprocVecEnv``), with
an evaluation callback (``EvalCallback``, 5 times a run, 5 episodes by default, best model
kept), checkpoints (``CheckpointCallback``), TensorBoard logs when ``tensorboard`` is installed
and a progress bar when ``tqdm`` and ``rich`` are. It writes into ``out``:

* ``model.zip``: the final model; ``best/best_model.zip``, ``checkpoints/``, ``eval/``, ``tb/``;
* ``run.json``: algorithm, env id and options, seed, budget, the typed hyper-parameters,
  the observation wrappers (what evaluation must rebuild), the arguments and the command
  line, package versions, wall time.

Everything is seeded from ``seed``: SB3's ``set_random_seed`` (Python, numpy, torch), the
training envs (``seed + i``) and the evaluation env (``seed + 10_000``).

:func:`train_seeds` trains one run per seed into ``out/seed-<seed>/``, the seeds in parallel
on a local process pool or a Ray cluster (:mod:`softgrasp_gym.parallel`); a run depends
only on its seed, so every backend gives the same models. A killed multi-seed run resumes:
finished seeds are kept, an unfinished one restarts from scratch (SB3 checkpoints do not
hold the random state a bit-identical continuation needs).
"""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import pathlib
import shutil
import sys
import time
from typing import Any, Callable

import gymnasium as gym

from softgrasp_gym.agents.hyperparams import load_hyperparams
from softgrasp_gym.io import atomic_path, atomic_write_text

EVAL_SEED_OFFSET = 10_000
EVAL_EPISODES = 5
N_EVALUATIONS = 5
N_CHECKPOINTS = 4


def algorithms() -> dict[str, type]:
    """The trainable algorithms by name (:data:`~softgrasp_gym.agents.hyperparams.HYPERPARAMS`'s keys)."""
    from sb3_contrib import RecurrentPPO
    from stable_baselines3 import PPO, SAC

    return {"ppo": PPO, "recurrent_ppo": RecurrentPPO, "sac": SAC}


def check_env_id(env_id: str) -> None:
    import softgrasp_gym  # noqa: F401  (registers the tasks)

    if env_id not in gym.registry:
        known = sorted(k for k in gym.registry if k.startswith("softgrasp/"))
        raise ValueError(f"unknown env id {env_id!r}; expected one of {known}")


@dataclasses.dataclass(frozen=True)
class ObservationSetup:
    """The observation wrappers of a run, rebuilt identically for evaluation.

    Attributes:
        imu_window: observe the last ``k`` IMU samples (:class:`~softgrasp_gym.wrappers.IMUWindow`).
        predictor: add :class:`~softgrasp_gym.wrappers.FailurePredictorObservation`
            features from this predictor (a pretrained name or checkpoint directory).
        phase_gate: with a predictor, gate its trigger by the recognised phase: this primitive
            recogniser (a shipped name or directory) in a
            :class:`~softgrasp_gym.wrappers.RecognisedPrimitive` under the predictor wrapper,
            which takes the default :class:`~softgrasp_gym.wrappers.PhaseGate`.

    On an env that primes its predictors (``prime_predictors``, SlipHold-v2) the predictor
    wrapper goes inside the ``IMUWindow``, so it is primed with the env's full reset window;
    it reads only ``obs["imu"][-1]`` per step, so the order leaves the features unchanged.
    """

    imu_window: int | None = None
    predictor: str | None = None
    phase_gate: str | None = None

    def __post_init__(self) -> None:
        if self.phase_gate is not None and self.predictor is None:
            raise ValueError(f"phase_gate {self.phase_gate!r} gates a predictor's trigger: it needs a predictor")

    def _predictor(self, env: gym.Env) -> gym.Env:
        from softgrasp_gym.wrappers import FailurePredictorObservation, PhaseGate, RecognisedPrimitive

        if self.phase_gate is None:
            return FailurePredictorObservation(env, self.predictor)
        return FailurePredictorObservation(RecognisedPrimitive(env, self.phase_gate), self.predictor, gate=PhaseGate())

    def wrap(self, env: gym.Env, *, predictor: bool = True) -> gym.Env:
        """Wrap one env (with ``predictor=False`` the predictor is left to a vector wrapper)."""
        from softgrasp_gym.wrappers import IMUWindow

        wrapped = predictor and self.predictor is not None
        if wrapped:  # the predictor wrappers import torch: only when used
            from softgrasp_gym.wrappers.predictor import primes_predictors
        primed = wrapped and primes_predictors(env)
        if primed:
            env = self._predictor(env)
        if self.imu_window is not None:
            env = IMUWindow(env, self.imu_window)
        if wrapped and not primed:
            env = self._predictor(env)
        return env

    def make_vec(self, env_id: str, n_envs: int, seed: int, env_options: dict[str, Any],
                 reward: TrainingReward | None = None, vec_env: str = "dummy"):
        """A seeded ``DummyVecEnv`` (``vec_env="subproc"``: ``SubprocVecEnv``, an env per process)
        with these wrappers (the predictor batched over it, or per env where the batched wrapper
        cannot serve: on envs that prime their predictors, inside the ``IMUWindow``, and with a
        phase gate), on the training ``reward`` when given."""
        from stable_baselines3.common.env_util import make_vec_env
        from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

        from softgrasp_gym.wrappers.predictor import primes_predictors, sb3_primes

        def wrap(env: gym.Env) -> gym.Env:
            if reward is not None:
                env = reward.wrap(env)
            return self.wrap(env, predictor=primes_predictors(env) or self.phase_gate is not None)

        classes = {"dummy": DummyVecEnv, "subproc": SubprocVecEnv}
        if vec_env not in classes:
            raise ValueError(f"vec_env must be one of {sorted(classes)}, got {vec_env!r}")
        venv = make_vec_env(env_id, n_envs=n_envs, seed=seed, env_kwargs=env_options, vec_env_cls=classes[vec_env],
                            wrapper_class=wrap)
        if self.predictor is not None and self.phase_gate is None and not sb3_primes(venv).any():
            from softgrasp_gym.wrappers import VecFailurePredictor

            venv = VecFailurePredictor(venv, self.predictor)
        return venv


#: scale of the predicted failure risk in ``--predictor-reward`` shaping: a risk of 1 held
#: to the end costs a fifth of SlipHold's drop penalty (100)
PREDICTOR_REWARD_WEIGHT = 20.0


@dataclasses.dataclass(frozen=True)
class TrainingReward:
    """What a run trains on instead of the task's reward (never rebuilt for evaluation).

    Attributes:
        weights: the task's reward terms reweighted (:class:`~softgrasp_gym.wrappers.RewardWeights`).
        predictor: add :class:`~softgrasp_gym.wrappers.FailurePredictorReward`'s potential-based
            shaping from this predictor's risk (a pretrained name or checkpoint directory).
        predictor_weight, gamma: its ``weight`` and discount (the learner's).
    """

    weights: dict[str, float] | None = None
    predictor: str | None = None
    predictor_weight: float = PREDICTOR_REWARD_WEIGHT
    gamma: float = 0.99

    def wrap(self, env: gym.Env) -> gym.Env:
        """``env`` on this reward: under the observation wrappers, where a primed predictor
        sees the env's whole reset window."""
        from softgrasp_gym.wrappers import RewardWeights

        if self.weights is not None:
            env = RewardWeights(env, self.weights)
        if self.predictor is not None:
            from softgrasp_gym.wrappers import FailurePredictorReward

            env = FailurePredictorReward(env, self.predictor, weight=self.predictor_weight, gamma=self.gamma)
        return env


def versions() -> dict[str, str]:
    from importlib.metadata import version

    return {name: version(name) for name in ("softgrasp-gym", "mujoco", "gymnasium", "stable_baselines3", "torch")}


def silent_logger():
    """An SB3 logger that writes nothing: without one, every ``learn`` at ``verbose=0`` and
    no TensorBoard directory makes an empty ``SB3-<date>`` folder in the temporary directory."""
    from stable_baselines3.common.logger import Logger

    return Logger(folder=None, output_formats=[])


def _write_json(path: pathlib.Path, data: dict[str, Any]) -> None:
    atomic_write_text(path, json.dumps(data, indent=2, sort_keys=True) + "\n")


def train(
    algo: str,
    env_id: str,
    seed: int,
    out: str | pathlib.Path,
    *,
    timesteps: int | None = None,
    predictor: str | None = None,
    predictor_reward: str | None = None,
    predictor_reward_weight: float = PREDICTOR_REWARD_WEIGHT,
    env_options: dict[str, Any] | None = None,
    hyperparams_path: str | pathlib.Path | None = None,
    eval_episodes: int = EVAL_EPISODES,
    progress_bar: bool | None = None,
    arguments: dict[str, Any] | None = None,
    command: list[str] | None = None,
    log: Callable[[str], None] = print,
) -> pathlib.Path:
    """Train and save; returns the path of ``model.zip``.

    Args:
        algo: ``"ppo"``, ``"recurrent_ppo"`` (sb3-contrib's ``RecurrentPPO``) or ``"sac"``.
        env_id: registered env id (``softgrasp/SlipHold-v0``).
        seed: the one seed of the run.
        out: run directory; refused if it already holds a ``model.zip``.
        timesteps: training budget (default: the hyper-parameters' ``n_timesteps``).
        predictor: add the failure predictor's features to the observation.
        predictor_reward: train on the task's reward plus this predictor's shaping
            (:class:`TrainingReward`), ``predictor_reward_weight`` its scale.
        env_options: ``gym.make`` keyword arguments.
        hyperparams_path: a YAML file instead of ``agents/hyperparams/<algo>.yml``.
        eval_episodes: episodes per evaluation of the ``EvalCallback``.
        progress_bar: SB3's progress bar (default: when ``tqdm`` and ``rich`` are installed).
        arguments: the caller's parsed arguments, recorded in ``run.json``.
        command: the command line recorded in ``run.json`` (default ``sys.argv``).

    Raises:
        ValueError: unknown algorithm, env id or hyper-parameter, or an existing run.
    """
    import torch
    from stable_baselines3.common.callbacks import CheckpointCallback, EvalCallback
    from stable_baselines3.common.utils import set_random_seed

    algos = algorithms()
    if algo not in algos:
        raise ValueError(f"unknown algorithm {algo!r}; expected one of {sorted(algos)}")
    check_env_id(env_id)
    hp = load_hyperparams(algo, env_id, hyperparams_path)
    budget = hp.n_timesteps if timesteps is None else int(timesteps)
    if budget < 1:
        raise ValueError(f"timesteps must be >= 1, got {timesteps}")
    out = pathlib.Path(out)
    if (out / "model.zip").exists():
        raise ValueError(f"{out} already holds a trained model.zip; choose another --out")
    out.mkdir(parents=True, exist_ok=True)
    env_options = dict(env_options or {})
    setup = ObservationSetup(imu_window=hp.imu_window, predictor=predictor)

    torch.set_num_threads(1)
    set_random_seed(seed)
    reward = TrainingReward(hp.reward_weights, predictor_reward, predictor_reward_weight, hp.gamma)
    venv = setup.make_vec(env_id, hp.n_envs, seed, env_options, reward, vec_env=hp.vec_env)
    eval_env = setup.make_vec(env_id, 1, seed + EVAL_SEED_OFFSET, env_options, reward)
    per_env = max(budget // hp.n_envs, 1)
    callbacks = [
        CheckpointCallback(save_freq=max(per_env // N_CHECKPOINTS, 1), save_path=str(out / "checkpoints"), name_prefix="model"),
        EvalCallback(
            eval_env, n_eval_episodes=eval_episodes, eval_freq=max(per_env // N_EVALUATIONS, 1),
            best_model_save_path=str(out / "best"), log_path=str(out / "eval"), deterministic=True, verbose=0,
        ),
    ]
    tensorboard = importlib.util.find_spec("tensorboard") is not None
    if progress_bar is None:
        progress_bar = all(importlib.util.find_spec(m) is not None for m in ("tqdm", "rich"))
    model = algos[algo](
        hp.policy, venv, seed=seed, verbose=0, device="cpu",
        tensorboard_log=str(out / "tb") if tensorboard else None, **hp.algorithm_kwargs(),
    )
    if not tensorboard:
        model.set_logger(silent_logger())
    record = {
        "algo": algo,
        "env_id": env_id,
        "env_options": env_options,
        "seed": seed,
        "timesteps": budget,
        "hyperparams": dataclasses.asdict(hp),
        "observation": dataclasses.asdict(setup),
        "training_reward": dataclasses.asdict(reward),
        "arguments": arguments or {},
        "command": sys.argv if command is None else list(command),
        "versions": versions(),
        "tensorboard": tensorboard,
    }
    _write_json(out / "run.json", {**record, "status": "training"})
    start = time.perf_counter()
    model.learn(total_timesteps=budget, callback=callbacks, progress_bar=progress_bar)
    seconds = time.perf_counter() - start
    with atomic_path(out / "model.zip") as tmp:
        model.save(tmp)
    venv.close()
    eval_env.close()
    _write_json(out / "run.json", {**record, "status": "done", "train_seconds": seconds, "steps_per_second": budget / seconds})
    log(f"trained {algo} on {env_id} for {budget} steps in {seconds:.0f} s ({budget / seconds:.0f} steps/s): {out / 'model.zip'}")
    return out / "model.zip"


SEED_DIR = "seed-{seed}"


def _run_status(run: pathlib.Path) -> str | None:
    """``"done"`` or ``"training"`` from a run directory's ``run.json``; None without one."""
    try:
        return json.loads((run / "run.json").read_text()).get("status")
    except (OSError, ValueError, AttributeError):
        return None


def _train_seed(algo: str, env_id: str, seed: int, out: str, options: dict[str, Any]) -> tuple[int, str, float]:
    """One seed of :func:`train_seeds` (runs in a worker): seed, model path, steps/s."""
    path = train(algo, env_id, seed, out, progress_bar=False, log=lambda _: None, **options)
    return seed, str(path), float(json.loads((pathlib.Path(out) / "run.json").read_text())["steps_per_second"])


def train_seeds(
    algo: str,
    env_id: str,
    seeds: list[int],
    out: str | pathlib.Path,
    *,
    backend: str = "local",
    workers: int = 1,
    address: str | None = None,
    resume: bool = False,
    progress: bool = True,
    log: Callable[[str], None] = print,
    **options: Any,
) -> list[pathlib.Path]:
    """Train ``algo`` once per seed into ``out/seed-<seed>/``; returns the ``model.zip`` paths.

    Args:
        algo, env_id: as :func:`train`.
        seeds: distinct seeds, one run each.
        out: parent directory of the runs.
        backend, workers, address: where the seeds run (:func:`softgrasp_gym.parallel.run_tasks`).
        resume: keep the seeds already trained (``run.json`` status ``done``) and restart the
            unfinished ones; without it any existing run directory is an error.
        progress: a progress bar over the seeds (the runs' own bars are off).
        options: :func:`train`'s keyword arguments (``timesteps``, ``predictor``,
            ``env_options``, ``hyperparams_path``, ``eval_episodes``, ``arguments``, ``command``).

    Raises:
        ValueError: no or repeated seeds, bad backend settings, unknown algorithm, env id or
            hyper-parameters, or existing runs without ``resume``; all before any training.
    """
    from softgrasp_gym.parallel import check_backend, run_tasks

    if not seeds or len(set(seeds)) != len(seeds):
        raise ValueError(f"seeds must be distinct and at least one, got {seeds!r}")
    check_backend(backend, workers, address)
    if algo not in algorithms():
        raise ValueError(f"unknown algorithm {algo!r}; expected one of {sorted(algorithms())}")
    check_env_id(env_id)
    load_hyperparams(algo, env_id, options.get("hyperparams_path"))
    out = pathlib.Path(out)
    todo, restart = [], []
    for seed in seeds:
        run = out / SEED_DIR.format(seed=seed)
        status = _run_status(run)
        if run.exists() and any(run.iterdir()):
            if not resume:
                raise ValueError(f"{run} already exists; pass --resume to keep finished seeds, or choose another --out")
            if status == "done" and (run / "model.zip").is_file():
                continue
            if status is None:
                raise ValueError(f"{run} is not a softgrasp train run (no readable run.json); move it away to resume")
            restart.append(run)
        todo.append(seed)
    for run in restart:  # unfinished: restarted from scratch, bit-identical to an uninterrupted run
        shutil.rmtree(run)
    options = {**options, "command": options.get("command", sys.argv)}
    calls = [(algo, env_id, seed, str(out / SEED_DIR.format(seed=seed)), options) for seed in todo]
    if len(todo) < len(seeds):
        log(f"resuming: {len(seeds) - len(todo)} of {len(seeds)} seeds already trained")
    for _, (seed, path, speed) in run_tasks(_train_seed, calls, backend=backend, workers=workers, address=address,
                                            progress=progress, desc=f"{algo} seeds", unit="seed"):
        log(f"seed {seed}: {path} ({speed:.0f} steps/s)")
    return [out / SEED_DIR.format(seed=seed) / "model.zip" for seed in seeds]
