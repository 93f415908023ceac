"""``softgrasp render``: a picture of the scripted grasp holding an object (``--out``), or a
video of one episode of any policy (``--video``, :mod:`softgrasp_gym.video`).

Arguments and outputs are checked before the simulation starts: a bad one is an argparse
error (exit status 2) naming it, and nothing is written.
"""

from __future__ import annotations

import argparse
import pathlib

from softgrasp_gym.arguments import json_object, positive_int, seed

GRASP_LIFT = "softgrasp/GraspLift-v0"
DEFAULT_OBJECT = "cylinder_rough"


def add_parser(sub) -> argparse.ArgumentParser:
    """Add the ``render`` command to the top-level sub-parsers ``sub``."""
    from softgrasp_gym.models.hands import HANDS
    from softgrasp_gym.models.objects import OBJECTS
    from softgrasp_gym.video import DEFAULT_FPS, FPS_CHOICES, GIF_FPS_CHOICES

    render = sub.add_parser("render", help="picture of the scripted grasp of one object, held; or a video of an episode")
    what = render.add_mutually_exclusive_group(required=True)
    what.add_argument("--out", type=pathlib.Path, help="picture path (.png, .jpg, .pdf, ...)")
    what.add_argument("--video", type=pathlib.Path, help="video path (.mp4 and other ffmpeg containers: the video extra; .gif)")
    render.add_argument("--hand", default="softhand", choices=sorted(HANDS))
    render.add_argument("--object", default=None, choices=sorted(OBJECTS), metavar="OBJECT",
                        help=f"an object name of softgrasp_gym.models.objects (default {DEFAULT_OBJECT} on "
                             "GraspLift-v0, the env's draw otherwise)")
    render.add_argument("--seed", type=seed, default=0, help="reset seed, in [0, 2**32)")
    video = render.add_argument_group("video options (with --video)")
    video.add_argument("--policy", default="scripted",
                       help="scripted (GraspLift-v0) | random | no_reaction | max_grip | predictor_trigger | "
                            "POLICY_DIR (softgrasp export-policy) | PATH.zip (with --trust-pickle)")
    video.add_argument("--env", default=GRASP_LIFT, help=f"env id (default {GRASP_LIFT})")
    video.add_argument("--env-options", type=json_object, default={}, help="gym.make options as JSON")
    video.add_argument("--predictor", default=None, help="predictor of predictor_trigger (name or directory)")
    video.add_argument("--fps", type=positive_int, choices=FPS_CHOICES, default=None, metavar="FPS",
                       help=f"frames per second, a divisor of the 70 Hz steps: {', '.join(map(str, FPS_CHOICES))} "
                            f"(default {DEFAULT_FPS['ffmpeg']}; GIF: {', '.join(map(str, GIF_FPS_CHOICES))}, "
                            f"default {DEFAULT_FPS['gif']})")
    video.add_argument("--steps", type=positive_int, default=None, help="stop after this many steps (default: the episode's end)")
    video.add_argument("--imu-panel", action="store_true", help="draw the glove signals beside the frames")
    video.add_argument("--trust-pickle", action="store_true",
                       help="allow an SB3 .zip policy: loading it runs code pickled into it (trusted files only)")
    return render


VIDEO_ONLY = ("policy", "env", "env_options", "predictor", "fps", "steps", "imu_panel", "trust_pickle")


def run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    """Run a parsed ``render`` command; ``parser`` is the top-level parser (for errors)."""
    from softgrasp_gym.datasets.cli import _subparser

    sub = _subparser(parser, "render")
    if args.out is not None:
        return _picture(args, sub)
    options = {"hand": args.hand, **args.env_options}
    if args.object is not None or args.env == GRASP_LIFT:
        options.setdefault("objects", args.object or DEFAULT_OBJECT)
    from softgrasp_gym.video import record_episode

    try:
        report = record_episode(args.video, args.policy, args.env, env_options=options, seed=args.seed, fps=args.fps,
                                imu_panel=args.imu_panel, max_steps=args.steps, predictor=args.predictor,
                                trust_pickle=args.trust_pickle)  # fmt: skip
    except ValueError as error:  # softgrasp_gym.io.OutputError is one
        sub.error(str(error))
    print(f"wrote {report.path}: {report.frames} frames of {report.width}x{report.height} at {report.fps} fps, "
          f"{report.steps} steps ({'success' if report.success else 'no success'}); {report.wall_s:.1f} s")  # fmt: skip
    return 0


def _picture(args, sub) -> int:
    from softgrasp_gym.demo import render_grasp
    from softgrasp_gym.io import check_writable, figure_suffixes

    given = [f"--{name.replace('_', '-')}" for name in VIDEO_ONLY if getattr(args, name) != sub.get_default(name)]
    if given:
        sub.error(f"{', '.join(given)}: video options, for --video only (not with --out)")
    try:
        check_writable(args.out, suffixes=figure_suffixes())
    except ValueError as error:
        sub.error(str(error))
    print(render_grasp(args.hand, args.object or DEFAULT_OBJECT, args.out, args.seed))
    return 0
