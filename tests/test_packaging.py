"""The built wheel adds exactly one import name, ``softgrasp_gym``."""

from __future__ import annotations

import pathlib
import subprocess
import sys
import zipfile

from softgrasp_gym.predictor.pretrained import GRASP_POSE_PRETRAINED, PRETRAINED

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_wheel_has_one_top_level_name(tmp_path):
    subprocess.run(
        [sys.executable, "-m", "build", "--wheel", "--no-isolation", "--outdir", str(tmp_path), str(ROOT)],
        check=True,
        capture_output=True,
    )
    (wheel,) = tmp_path.glob("softgrasp_gym-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    top = {name.split("/")[0] for name in names}
    dist_info = {t for t in top if t.endswith(".dist-info")}
    assert top - dist_info == {"softgrasp_gym"}
    assert "softgrasp_gym/agents/__init__.py" in names
    assert "softgrasp_gym/wrappers/__init__.py" in names
    assert "softgrasp_gym/agents/baselines.py" in names
    # every module of the source tree (agents/ and wrappers/ through their links) is packaged
    sources = {f"softgrasp_gym/{p.relative_to(ROOT / 'softgrasp_gym').as_posix()}"
               for p in (ROOT / "softgrasp_gym").rglob("*.py") if "__pycache__" not in p.parts}  # fmt: skip
    assert sources <= set(names), sorted(sources - set(names))
    assert "softgrasp_gym/agents/hyperparams/ppo.yml" in names
    assert "softgrasp_gym/predictor/weights/MODEL_CARD.md" in names  # the shipped weights travel too
    assert "softgrasp_gym/leaderboard_schema.json" in names  # the results JSON Schema
    assert "softgrasp_gym/controllers/data/adaptations.npz" in names  # the covariation reaction's recordings
    assert {"softgrasp_gym/leaderboard_assets/leaderboard.js", "softgrasp_gym/leaderboard_assets/leaderboard.css"} <= set(names)
    for name in (*PRETRAINED, *GRASP_POSE_PRETRAINED):
        for part in ("model.safetensors", "model.safetensors.sha256", "config.json"):
            assert f"softgrasp_gym/predictor/weights/{name}/{part}" in names
    assert not [n for n in names if ".tmp-" in n]
    (info,) = dist_info
    top_level = zipfile.ZipFile(wheel).read(f"{info}/top_level.txt").decode().split()
    assert top_level == ["softgrasp_gym"]
    entry_points = zipfile.ZipFile(wheel).read(f"{info}/entry_points.txt").decode()
    assert "softgrasp = softgrasp_gym.cli:main" in entry_points


def test_wrappers_and_agents_import_inside_the_namespace():
    import softgrasp_gym.agents
    import softgrasp_gym.wrappers

    assert pathlib.Path(softgrasp_gym.agents.__file__).resolve().parent == ROOT / "agents"
    assert pathlib.Path(softgrasp_gym.wrappers.__file__).resolve().parent == ROOT / "wrappers"


def test_a_plain_checkout_imports_the_same_names(tmp_path):
    """Without installing: ``softgrasp_gym.agents`` / ``.wrappers`` resolve from the source tree."""
    code = (
        "import sys; sys.path.insert(0, sys.argv[1]); "
        "import softgrasp_gym.agents, softgrasp_gym.wrappers, softgrasp_gym.controllers; "
        "print(softgrasp_gym.agents.__file__); print(softgrasp_gym.wrappers.__file__)"
    )
    out = subprocess.run(
        [sys.executable, "-S", "-c", code, str(ROOT)], capture_output=True, text=True, cwd=tmp_path,
        env={"PYTHONPATH": ":".join(p for p in sys.path if "site-packages" in p)},
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    agents, wrappers = (pathlib.Path(line).resolve().parent for line in out.stdout.split())
    assert (agents, wrappers) == (ROOT / "agents", ROOT / "wrappers")
