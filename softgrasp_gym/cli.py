"""The ``softgrasp`` command."""

from __future__ import annotations

import argparse
import json
import pathlib
import sys

from softgrasp_gym import render as render_cli
from softgrasp_gym.agents.evaluation import BASELINES, POLICY_FORMS
from softgrasp_gym.agents.hyperparams import HYPERPARAMS
from softgrasp_gym.arguments import json_object, non_negative_float, positive_int, seed
from softgrasp_gym.datasets import cli as dataset_cli
from softgrasp_gym.grasp_pose import cli as grasp_pose_cli
from softgrasp_gym.io import OutputError, check_writable
from softgrasp_gym.models.hands import HANDS


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="softgrasp", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser("demo", help="scripted grasp on every eigen-object and handle")
    demo.add_argument("--hand", default="softhand", choices=sorted(HANDS))
    demo.add_argument("--seed", type=seed, default=0, help="root seed of the trials, in [0, 2**32)")
    demo.add_argument("--out", type=pathlib.Path, default=pathlib.Path("out"), help="figure folder")
    demo.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    render_cli.add_parser(sub)
    dataset_cli.add_parser(sub)
    grasp_pose_cli.add_parser(sub)
    # parsed by softgrasp_gym.predictor.cli, imported only when run (it needs torch)
    predictor = sub.add_parser(
        "predictor", help="failure predictors: train, evaluate (needs the train extra)",
        add_help=False, prefix_chars="+",
    )  # fmt: skip
    predictor.add_argument("argv", nargs=argparse.REMAINDER)
    _add_agent_parsers(sub)
    return parser


def _add_agent_parsers(sub) -> None:
    """``train``, ``evaluate``, ``export-policy`` and ``leaderboard`` (need the train extra when run)."""
    train = sub.add_parser("train", help="train an SB3 agent (hyper-parameters from agents/hyperparams/<algo>.yml)")
    train.add_argument("--algo", required=True, choices=sorted(HYPERPARAMS))
    train.add_argument("--env", required=True, help="env id, e.g. softgrasp/SlipHold-v0")
    seeds = train.add_mutually_exclusive_group()
    seeds.add_argument("--seed", type=seed, default=0, help="in [0, 2**32)")
    seeds.add_argument("--seeds", type=seed, nargs="+", default=None, metavar="SEED",
                       help="train one run per seed into OUT/seed-<SEED>/, in parallel (see --backend)")
    train.add_argument("--timesteps", type=positive_int, default=None, help="default: the hyper-parameters' n_timesteps")
    train.add_argument("--out", type=pathlib.Path, required=True, help="run directory (model.zip, run.json, ...)")
    train.add_argument("--predictor-observation", nargs="?", const="default", default=None, metavar="PREDICTOR",
                       help="add the failure predictor's features (a pretrained name or checkpoint directory)")
    train.add_argument("--predictor-reward", nargs="?", const="default", default=None, metavar="PREDICTOR",
                       help="train on the reward plus the predictor's potential-based risk shaping (FailurePredictorReward)")
    train.add_argument("--predictor-reward-weight", type=non_negative_float, default=None,
                       help="scale of that shaping (default 20: a risk of 1 costs a fifth of SlipHold's drop penalty)")
    train.add_argument("--env-options", type=json_object, default={}, help="gym.make options as JSON")
    train.add_argument("--hyperparams", type=pathlib.Path, default=None, help="YAML file instead of the shipped one")
    train.add_argument("--eval-episodes", type=positive_int, default=5, help="episodes per evaluation callback")
    train.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    _add_backend_arguments(train, "seeds (with --seeds)")
    train.add_argument("--resume", action="store_true", help="with --seeds: keep finished seeds, restart the others")
    evaluate = sub.add_parser("evaluate", help="success, drop and crush rates, mean effort, episodes/s of a policy")
    evaluate.add_argument("--policy", required=True,
                          help=" | ".join(BASELINES) + " (the privileged_* ones: SlipHold-v2 to -v4 only) | "
                               + " | ".join(POLICY_FORMS) + " | a safe "
                               "policy DIR (softgrasp export-policy) | PATH.zip (with --trust-pickle)")
    evaluate.add_argument("--trust-pickle", action="store_true",
                          help="allow an SB3 .zip policy: loading it runs code pickled into it (trusted files only)")
    evaluate.add_argument("--env", required=True)
    evaluate.add_argument("--episodes", type=positive_int, default=20)
    evaluate.add_argument("--seed", type=seed, default=0, help="root of the episode seeds, in [0, 2**32)")
    evaluate.add_argument("--env-options", type=json_object, default={})
    evaluate.add_argument("--predictor", default=None, help="predictor of predictor_trigger (name or directory)")
    evaluate.add_argument("--out", type=pathlib.Path, default=None, help="also write the results as JSON")
    export = sub.add_parser("export-policy", help="write a trained model.zip as a safe policy directory (no pickle)")
    export.add_argument("--model", type=pathlib.Path, required=True, help="model.zip of a softgrasp train run")
    export.add_argument("--out", type=pathlib.Path, required=True, help="new (or empty) policy directory")
    export.add_argument("--trust-pickle", action="store_true",
                        help="required: reading the zip runs code pickled into it (trusted files only)")
    board = sub.add_parser("leaderboard", help="run a leaderboard entry or render the tables")
    bsub = board.add_subparsers(dest="leaderboard_command", required=True)
    run = bsub.add_parser("run", help="evaluate a policy on a task's benchmark spec, write its results JSON")
    run.add_argument("--task", required=True, help="spec name, e.g. SlipHold-v0")
    run.add_argument("--entry", required=True, help="entry name (the results file's name)")
    run.add_argument("--policy", required=True, help="as for softgrasp evaluate")
    run.add_argument("--trust-pickle", action="store_true", help="as for softgrasp evaluate")
    run.add_argument("--group", default=None, help="method name shared by entries over training seeds")
    run.add_argument("--predictor", default=None)
    run.add_argument("--root", type=pathlib.Path, default=pathlib.Path("leaderboards"))
    run.add_argument("--episodes", type=positive_int, default=None, help="override the spec's count (smoke tests)")
    _add_backend_arguments(run, "episode chunks")
    run.add_argument("--resume", action="store_true", help="continue a killed run from its finished episode chunks")
    run.add_argument("--episode-records", action="store_true",
                     help="also write every episode's record, a JSON line each, to <entry>.episodes.jsonl")
    run.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    render = bsub.add_parser("render", help="write leaderboards/README.md (and a web site) from every results file")
    render.add_argument("--root", type=pathlib.Path, default=pathlib.Path("leaderboards"))
    render.add_argument("--html", type=pathlib.Path, default=None, metavar="DIR",
                        help="also write the static web site (one sortable page per task) into DIR")


def _add_backend_arguments(parser: argparse.ArgumentParser, what: str) -> None:
    """``--backend``, ``--workers``, ``--address`` (:mod:`softgrasp_gym.parallel`)."""
    parser.add_argument("--backend", choices=("local", "ray"), default="local",
                        help=f"where the {what} run: local processes (default) or a Ray cluster (the ray extra)")
    parser.add_argument("--workers", type=positive_int, default=1, help="local processes (default 1)")
    parser.add_argument("--address", default=None,
                        help="with --backend ray: the cluster (auto or HOST:PORT; default: a new local instance)")


def _check_backend(args) -> None:
    from softgrasp_gym.parallel import check_backend

    check_backend(args.backend, args.workers, args.address)


def _predictor_name(value: str | None) -> str | None:
    if value != "default":
        return value
    from softgrasp_gym.wrappers.predictor import DEFAULT_PREDICTOR

    return DEFAULT_PREDICTOR


def _run_agents(args) -> int:
    """Run ``train``, ``evaluate``, ``export-policy`` or ``leaderboard``; outputs are checked before any work."""
    if args.command == "train":
        from softgrasp_gym.agents.training import train, train_seeds

        check_writable(args.out, directory=True)
        _check_backend(args)
        if args.predictor_reward_weight is not None and args.predictor_reward is None:
            raise ValueError("--predictor-reward-weight scales --predictor-reward's shaping: give --predictor-reward")
        weight = {} if args.predictor_reward_weight is None else {"predictor_reward_weight": args.predictor_reward_weight}
        options = dict(timesteps=args.timesteps, predictor=_predictor_name(args.predictor_observation),
                       predictor_reward=_predictor_name(args.predictor_reward), **weight, env_options=args.env_options,
                       hyperparams_path=args.hyperparams, eval_episodes=args.eval_episodes,
                       arguments={k: str(v) if isinstance(v, pathlib.Path) else v for k, v in vars(args).items()})
        if args.seeds is not None:
            train_seeds(args.algo, args.env, args.seeds, args.out, backend=args.backend, workers=args.workers,
                        address=args.address, resume=args.resume, progress=not args.no_progress, **options)
        elif (args.backend, args.workers, args.resume) != ("local", 1, False):
            raise ValueError("--backend, --workers and --resume apply to a multi-seed run: give --seeds")
        else:
            train(args.algo, args.env, args.seed, args.out, progress_bar=False if args.no_progress else None, **options)
    elif args.command == "evaluate":
        from softgrasp_gym.agents.evaluation import evaluate

        if args.out is not None:
            check_writable(args.out)
        result = evaluate(args.policy, args.env, args.episodes, args.seed, args.env_options, args.predictor,
                          trust_pickle=args.trust_pickle)
        for name, value in result["metrics"].items():
            print(f"{name:>13}: {value:.3f}")
        print(f"   episodes/s: {result['episodes_per_second']:.2f}")
        if args.out is not None:
            from softgrasp_gym.io import atomic_write_text

            atomic_write_text(args.out, json.dumps(result, indent=2) + "\n")
    elif args.command == "export-policy":
        from softgrasp_gym.agents.safe_policy import export_policy

        print(export_policy(args.model, args.out, trust_pickle=args.trust_pickle))
    elif args.leaderboard_command == "run":
        from softgrasp_gym.leaderboard import run_entry

        check_writable(args.root / "results" / args.task / f"{args.entry}.json")
        _check_backend(args)
        print(run_entry(args.task, args.entry, args.policy, root=args.root, group=args.group,
                        predictor=args.predictor, episodes=args.episodes, trust_pickle=args.trust_pickle,
                        backend=args.backend, workers=args.workers, address=args.address, resume=args.resume,
                        progress=not args.no_progress, episode_records=args.episode_records))
    else:
        from softgrasp_gym.leaderboard import render

        print(render(args.root, html=args.html))
    return 0


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.command == "demo":
        from softgrasp_gym.demo import run_demo

        try:
            run_demo(args.hand, args.seed, args.out, progress=not args.no_progress)
        except OutputError as error:
            print(f"softgrasp demo: error: {error}", file=sys.stderr)
            return 2
    elif args.command == "render":
        return render_cli.run(args, _parser())
    elif args.command == "dataset":
        return dataset_cli.run(args, _parser())
    elif args.command == "grasp-pose":
        return grasp_pose_cli.run(args, _parser())
    elif args.command == "predictor":
        from softgrasp_gym.predictor.cli import main as predictor_main

        return predictor_main(args.argv)
    elif args.command in ("train", "evaluate", "export-policy", "leaderboard"):
        try:
            return _run_agents(args)
        except ValueError as error:
            print(f"softgrasp {args.command}: error: {error}", file=sys.stderr)
            return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
