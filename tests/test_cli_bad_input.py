"""Bad command-line input: every ``softgrasp`` command refuses it before any work, with exit
status 2, a message naming the argument and the value, no traceback and nothing written.

Parse-level checks (no simulation runs): each typed argument of each command gets values
drawn by hypothesis from what its type must refuse; the output checks use paths that
cannot be written.
"""

from __future__ import annotations

import json
import math
import pathlib
import re

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from softgrasp_gym.arguments import SEED_LIMIT
from softgrasp_gym.cli import main

SAMPLE = pathlib.Path(__file__).parent / "data" / "sample_arapi2020.h5"
ENV = "softgrasp/SlipHold-v0"

_INT = re.compile(r"[+-]?[0-9]+")
_FLOAT = re.compile(r"[+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?")


def _is_float(text: str) -> bool:
    return bool(_FLOAT.fullmatch(text)) and math.isfinite(float(text))


not_int = st.text(max_size=12).filter(lambda t: not _INT.fullmatch(t))
not_float = st.one_of(st.text(max_size=12).filter(lambda t: not _is_float(t)),
                      st.sampled_from(["nan", "inf", "-inf", "1_0", " 1", "1e999", "0x10"]))  # fmt: skip


def ints(low=None, high=None):
    return st.integers(min_value=low, max_value=high).map(str)


def floats(low=None, high=None, **kw):
    return st.floats(min_value=low, max_value=high, allow_nan=False, allow_infinity=False, **kw).map(repr)


BAD = {
    "positive int": st.one_of(not_int, ints(high=0)),
    "non-negative int": st.one_of(not_int, ints(high=-1)),
    "seed": st.one_of(not_int, ints(high=-1), ints(low=SEED_LIMIT, high=10**30)),
    "positive float": st.one_of(not_float, floats(high=0.0)),
    "fraction": st.one_of(not_float, floats(high=0.0), floats(low=1.0)),
    "finite float": not_float,
    "duration": st.one_of(not_float, floats(high=1 / 70, exclude_max=True), floats(low=600.0, exclude_min=True)),
    "trials": st.one_of(not_int, ints(high=0), ints(low=100_001)),
    "fps": st.one_of(not_int, ints().filter(lambda t: int(t) <= 0 or 70 % int(t) != 0)),
    "delta": st.one_of(not_int, ints().filter(lambda t: int(t) not in (1, 2, 3))),
    "json object": st.one_of(
        st.text(max_size=12).filter(lambda t: not isinstance(_json(t), dict)),
        st.lists(st.integers(), max_size=3).map(json.dumps),
    ),
}


def _json(text: str):
    try:
        return json.loads(text)
    except ValueError:
        return None


GENERATE = ["dataset", "generate", "--protocol", "arapi2020", "--n", "2", "--seed", "0", "--out", "d.h5"]
PLOT = ["dataset", "plot", "--data", str(SAMPLE), "--trial", "0", "--out", "p.png"]
BASELINE = ["dataset", "baseline", "--data", str(SAMPLE)]
TRAIN = ["train", "--algo", "ppo", "--env", ENV, "--out", "run"]
EVALUATE = ["evaluate", "--policy", "no_reaction", "--env", ENV]
PTRAIN = ["predictor", "train", "--arch", "gru", "--data", str(SAMPLE), "--out", "ckpt"]

#: (command line, option, kind): the option's value comes from BAD[kind]
CASES = [
    (["demo"], "--seed", "seed"),
    (["render", "--out", "r.png"], "--seed", "seed"),
    (["render", "--video", "v.gif"], "--fps", "fps"),
    (["render", "--video", "v.gif"], "--steps", "positive int"),
    (["render", "--video", "v.gif"], "--env-options", "json object"),
    (GENERATE, "--n", "trials"),
    (GENERATE, "--seed", "seed"),
    (GENERATE, "--workers", "positive int"),
    (GENERATE, "--duration", "duration"),
    (PLOT, "--trial", "non-negative int"),
    (BASELINE, "--seed", "seed"),
    (BASELINE, "--test-fraction", "fraction"),
    (BASELINE, "--delta", "finite float"),
    (BASELINE, "--offset", "finite float"),
    (TRAIN, "--seed", "seed"),
    (TRAIN, "--timesteps", "positive int"),
    (TRAIN, "--eval-episodes", "positive int"),
    (TRAIN, "--env-options", "json object"),
    (EVALUATE, "--episodes", "positive int"),
    (EVALUATE, "--seed", "seed"),
    (EVALUATE, "--env-options", "json object"),
    (["leaderboard", "run", "--task", "SlipHold-v0", "--entry", "e", "--policy", "random"], "--episodes", "positive int"),
    (PTRAIN, "--seed", "seed"),
    (PTRAIN, "--epochs", "positive int"),
    (PTRAIN, "--lr", "positive float"),
    (PTRAIN, "--batch-size", "positive int"),
    (PTRAIN, "--hparams", "json object"),
    (PTRAIN, "--delta", "delta"),
]


def _run(argv: list[str]) -> int:
    try:
        return main(argv)
    except SystemExit as exit_:
        return exit_.code


def _named(value: str, err: str) -> bool:
    forms = {value, repr(value)}
    if _INT.fullmatch(value):
        forms.add(str(int(value)))
    return any(form in err for form in forms)


@pytest.mark.parametrize("argv, option, kind", CASES, ids=[f"{' '.join(c[0][:2])} {c[1]}" for c in CASES])
def test_bad_values_are_refused_before_any_work(argv, option, kind, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)

    @settings(max_examples=12, deadline=None, database=None,  # nothing written, nothing replayed
              suppress_health_check=[HealthCheck.function_scoped_fixture])
    @given(value=BAD[kind])
    def check(value):
        code = _run([*argv, f"{option}={value}"])
        err = capsys.readouterr().err
        assert code == 2, err
        assert f"argument {option}" in err and _named(value, err), err
        assert "Traceback" not in err
        assert list(tmp_path.iterdir()) == []

    check()


@pytest.mark.parametrize(
    "argv, message",
    [
        (["evaluate", "--policy", "no_reaction", "--env", ENV, "--out", "FILE/r.json"], "FILE is not a directory"),
        (["evaluate", "--policy", "no_reaction", "--env", ENV, "--out", "DIR"], "DIR is a directory"),
        (["predictor", "evaluate", "--model", "m", "--data", str(SAMPLE), "--out", "FILE/eval"], "FILE is not a directory"),
        (["predictor", "evaluate", "--model", "m", "--data", str(SAMPLE), "--out", "FILE"], "FILE is a file"),
        (["predictor", "train", "--arch", "gru", "--data", str(SAMPLE), "--out", "FILE/c"], "FILE is not a directory"),
        (["demo", "--out", "FILE"], "FILE is not a directory"),
        (["render", "--out", "DIR"], "DIR is a directory"),
        (["render", "--out", "picture.xyz"], "unsupported file type '.xyz'"),
        (["render", "--video", "FILE/v.mp4"], "FILE is not a directory"),
        (["render", "--video", "v.png"], "unsupported file type '.png'"),
        (["render", "--video", "v.gif", "--fps", "35"], "a GIF frame lasts a whole number of 1/100 s"),
        (["render", "--out", "r.png", "--imu-panel"], "--imu-panel: video options, for --video only"),
        (["train", "--algo", "ppo", "--env", ENV, "--out", "FILE"], "FILE is a file"),
        (["train", "--algo", "ppo", "--env", ENV, "--out", "FILE/run"], "FILE is not a directory"),
        ([*GENERATE[:-1], "DIR"], "DIR is a directory"),
        ([*GENERATE[:-1], "FILE/d.h5"], "FILE is not a directory"),
        ([*PLOT[:-1], "FILE/p.png"], "FILE is not a directory"),
        ([*PLOT[:-1], "p.h5"], "unsupported file type '.h5'"),
        (["dataset", "export", "--data", str(SAMPLE), "--out", "x-v0", "--root", "FILE"], "FILE is not a directory"),
        (["leaderboard", "run", "--task", "SlipHold-v0", "--entry", "e", "--policy", "random", "--root", "FILE"],
         "FILE is not a directory"),
    ],
)
def test_unwritable_outputs_are_refused_before_the_work(argv, message, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    pathlib.Path("FILE").write_text("precious")
    pathlib.Path("DIR").mkdir()
    assert _run(argv) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["DIR", "FILE"] and not any(pathlib.Path("DIR").iterdir())
    assert pathlib.Path("FILE").read_text() == "precious"
