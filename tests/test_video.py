"""``softgrasp render --video``: short episodes decode with the expected frame count and size."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from softgrasp_gym.cli import main
from softgrasp_gym.video import record_episode


def test_mp4_with_the_imu_panel_decodes(tmp_path, capsys):
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    out = tmp_path / "videos" / "grasp.mp4"
    assert main(["render", "--video", str(out), "--steps", "6", "--imu-panel"]) == 0  # a frame every 2 steps
    assert f"wrote {out}: 4 frames of 640x240 at 35 fps, 6 steps" in capsys.readouterr().out
    reader = imageio_ffmpeg.read_frames(str(out))
    meta = next(reader)
    frames = [np.frombuffer(f, np.uint8).reshape(240, 640, 3) for f in reader]
    assert meta["size"] == (640, 240) and meta["fps"] == 35 and len(frames) == 4
    scene, panel = frames[-1][:, :320], frames[-1][:, 320:]
    assert scene.std() > 10 and panel.std() > 10  # both halves drawn
    assert sorted(p.name for p in out.parent.iterdir()) == ["grasp.mp4"]


def test_gif_of_a_random_policy_on_slip_hold(tmp_path):
    out = tmp_path / "random.gif"
    report = record_episode(out, "random", "softgrasp/SlipHold-v0", max_steps=14, seed=1)  # 10 fps: every 7 steps
    assert (report.frames, report.steps, report.width, report.height, report.fps) == (3, 14, 320, 240, 10)
    with Image.open(out) as gif:
        assert gif.n_frames == 3 and gif.size == (320, 240) and gif.info["duration"] == 100


def test_bad_video_requests_fail_before_the_episode(tmp_path):
    for kwargs, message in [
        ({"path": tmp_path / "v.avi.txt"}, "unsupported file type '.txt'"),
        ({"path": tmp_path / "v.gif", "fps": 3}, "fps must divide the 70 Hz step rate"),
        ({"path": tmp_path / "v.gif", "fps": 35}, r"a GIF frame lasts a whole number of 1/100 s, 2 at least: fps must be one of \(1, 2, 5, 10\)"),
        ({"path": tmp_path / "v.gif", "env_id": "softgrasp/SlipHold-v0"}, "the scripted policy plays"),
        ({"path": tmp_path / "v.gif", "env_options": {"objects": "eigen"}}, "needs the grasp option, or one object"),
        ({"path": tmp_path / "v.gif", "policy": "greedy", "env_id": "softgrasp/SlipHold-v0"}, "unknown policy 'greedy'"),
    ]:
        with pytest.raises(ValueError, match=message):
            record_episode(**kwargs)
    assert list(tmp_path.iterdir()) == []
