"""Train the DualArmRecovery learners with Stable-Baselines3 PPO, and export them as safe policies.

    python scripts/train_dual_arm.py helper --out runs/dar-ppo --seed 0 [--timesteps 100000] [--predictor softhand-averta17-gru1]
    python scripts/train_dual_arm.py team --out runs/dar-team --seed 0 --rounds 3 --timesteps 40000 [--predictor softhand-averta17-gru1]

``helper``: PPO on ``softgrasp/DualArmRecovery-v0`` (the helper the agent, the holder the
protocol) with :func:`softgrasp_gym.agents.training.train` and the hyper-parameters of
``agents/hyperparams/dual_arm_recovery.yml``; the model is exported to ``<out>-safe`` (the
leaderboard's PPO-helper entry). ``team``: both agents of the PettingZoo env as independent PPO
learners in alternating rounds (:mod:`softgrasp_gym.agents.multiagent_training`); ``<out>`` is
the two-agent entry. ``--predictor`` adds the online predictor's features to the observations.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import warnings

from softgrasp_gym.arguments import positive_int, seed


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    for name in ("helper", "team"):
        p = sub.add_parser(name)
        p.add_argument("--out", type=pathlib.Path, required=True)
        p.add_argument("--seed", type=seed, default=0)
        p.add_argument("--timesteps", type=positive_int, default=None,
                       help="training steps (helper: default the hyper-parameters'; team: per round, required)")
        p.add_argument("--predictor", default=None, help="a pretrained predictor name or checkpoint directory")
        p.add_argument("--no-progress", action="store_true")
        if name == "team":
            p.add_argument("--rounds", type=positive_int, default=3)
    args = parser.parse_args(argv)
    from softgrasp_gym.agents.multiagent_training import HYPERPARAMS

    try:
        if args.command == "helper":
            from softgrasp_gym.agents.safe_policy import export_policy
            from softgrasp_gym.agents.training import train

            model = train("ppo", "softgrasp/DualArmRecovery-v0", args.seed, args.out, timesteps=args.timesteps,
                          predictor=args.predictor, hyperparams_path=HYPERPARAMS, progress_bar=not args.no_progress,
                          arguments=vars(args) | {"out": str(args.out)})
            safe = args.out.with_name(args.out.name + "-safe")
            with warnings.catch_warnings():  # our own zip, written just now
                warnings.filterwarnings("ignore", message="loading .* unpickles code", category=UserWarning)
                export_policy(model, safe, trust_pickle=True)
            print(f"exported {safe}")
        else:
            from softgrasp_gym.agents.multiagent_training import train_team

            if args.timesteps is None:
                parser.error("team: --timesteps (per round) is required")
            train_team(args.out, seed=args.seed, rounds=args.rounds, timesteps=args.timesteps, predictor=args.predictor,
                       progress_bar=not args.no_progress)
    except ValueError as error:
        parser.error(str(error))
    return 0


if __name__ == "__main__":
    sys.exit(main())
