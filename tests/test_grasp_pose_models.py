"""The grasp-pose networks (3-D CNN, FCN), their checkpoints, the SVM baseline and the CLI's checks."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("sklearn")

from softgrasp_gym.cli import main  # noqa: E402
from softgrasp_gym.grasp_pose import dataset  # noqa: E402
from softgrasp_gym.grasp_pose.baselines import GridSVM, rbf_kernel  # noqa: E402
from softgrasp_gym.grasp_pose.train import fit, masked_bce  # noqa: E402
from softgrasp_gym.predictor import voxnet  # noqa: E402
from softgrasp_gym.predictor.checkpoint import SHA256, WEIGHTS, _sha256  # noqa: E402


def grids(n: int, seed: int = 0) -> np.ndarray:
    return np.where(np.random.default_rng(seed).random((n, 32, 32, 32)) < 0.05, 1, -1).astype(np.int8)


@pytest.mark.parametrize("arch", sorted(voxnet.NETWORKS))
def test_networks_take_grids_and_give_ten_logits(arch):
    model = voxnet.build(arch, {})
    x = torch.from_numpy(grids(3))
    assert model(x).shape == (3, 10) and model(x[:, None]).shape == (3, 10)
    with pytest.raises(ValueError, match="expected grids"):
        model(torch.zeros(2, 16, 16, 16))
    probabilities = voxnet.probabilities(model, grids(5))
    assert probabilities.shape == (5, 10) and ((probabilities > 0) & (probabilities < 1)).all()


def test_the_cnn_is_the_papers():
    model = voxnet.GraspPoseCNN()
    convs = [m for m in model.modules() if isinstance(m, torch.nn.Conv3d)]
    assert [(c.out_channels, c.kernel_size, c.stride) for c in convs] == [(32, (5, 5, 5), (2, 2, 2)), (32, (3, 3, 3), (1, 1, 1))]
    assert [m.kernel_size for m in model.modules() if isinstance(m, torch.nn.MaxPool3d)] == [2]
    dense = [m for m in model.modules() if isinstance(m, torch.nn.Linear)]
    assert [(d.in_features, d.out_features) for d in dense] == [(32 * 6**3, 128), (128, 10)]
    assert voxnet.GraspPoseCNN(stride=1).head[0].in_features == 32 * 13**3
    with pytest.raises(ValueError, match="stride"):
        voxnet.GraspPoseCNN(stride=0)
    with pytest.raises(ValueError, match="unknown grasp-pose architecture 'resnet'"):
        voxnet.build("resnet", {})


def test_checkpoint_round_trip_and_refusals(tmp_path):
    model = voxnet.GraspPoseCNN()
    config = voxnet.save(model, {"note": "test"}, tmp_path / "ckpt")
    assert config["arch"] == "choi-3dcnn" and config["outputs"] == list(voxnet.OUTPUTS)
    loaded, read = voxnet.load(tmp_path / "ckpt")
    x = torch.from_numpy(grids(2))
    assert torch.equal(loaded(x), model.eval()(x)) and read["note"] == "test" and not loaded.training
    tampered = tmp_path / "tampered"
    shutil.copytree(tmp_path / "ckpt", tampered)
    data = bytearray((tampered / WEIGHTS).read_bytes())
    data[-1] ^= 0xFF
    (tampered / WEIGHTS).write_bytes(bytes(data))
    with pytest.raises(ValueError, match="sha256 mismatch"):
        voxnet.load(tampered)
    with pytest.raises(ValueError, match="expected 0000"):
        voxnet.load(tmp_path / "ckpt", sha256="0" * 64)
    other = tmp_path / "fcn-config"  # weights of one network under another's config
    shutil.copytree(tmp_path / "ckpt", other)
    cfg = json.loads((other / "config.json").read_text())
    (other / "config.json").write_text(json.dumps({**cfg, "arch": "fcn", "hparams": {}}))
    with pytest.raises(ValueError, match="keys do not match 'fcn'"):
        voxnet.load(other)
    with torch.no_grad():
        model.head[0].weight[0, 0] = float("nan")
    with pytest.raises(ValueError, match="non-finite"):
        voxnet.save(model, None, tmp_path / "nan")


def test_the_shipped_sha256_of_a_name_is_enforced(tmp_path, monkeypatch):
    from softgrasp_gym.predictor import pretrained

    voxnet.save(voxnet.GraspPoseFCN(), None, tmp_path / "shipped-name")
    monkeypatch.setitem(pretrained.GRASP_POSE_SHA256, "shipped-name", "f" * 64)
    (tmp_path / "shipped-name" / SHA256).write_text(f"{_sha256((tmp_path / 'shipped-name' / WEIGHTS).read_bytes())}  {WEIGHTS}\n")
    with pytest.raises(ValueError, match="recorded in softgrasp_gym.predictor.pretrained"):
        voxnet.load(tmp_path / "shipped-name")


def test_masked_loss_and_training_learn_a_labelled_output():
    logits = torch.tensor([[10.0, -10.0], [0.0, 0.0]])
    targets = torch.tensor([[1.0, 1.0], [0.0, 0.0]])
    mask = torch.tensor([[1.0, 0.0], [0.0, 0.0]])
    assert float(masked_bce(logits, targets, mask)) == pytest.approx(np.log1p(np.exp(-10.0)))
    x = grids(32, seed=1)
    x[:16, :, :16] = -1  # left half empty: output 0 is 1 for the others
    targets = np.zeros((32, 10), np.float32)
    targets[16:, 0] = 1
    mask = np.zeros((32, 10), bool)
    mask[:, 0] = True
    samples = dataset.Samples(x, targets, mask, np.arange(32), np.zeros(32, np.int64))
    model = voxnet.GraspPoseFCN(hidden=(16, 8))
    history = fit(model, samples, epochs=6, seed=3, batch_size=8, progress=False)
    assert history[-1] < 0.5 * history[0]
    again = voxnet.GraspPoseFCN(hidden=(16, 8))
    assert fit(again, samples, epochs=6, seed=3, batch_size=8, progress=False) == history  # one seed, one result


def test_svm_separates_grids_and_its_kernel_is_the_rbf():
    sklearn_rbf = pytest.importorskip("sklearn.metrics.pairwise").rbf_kernel
    x = grids(40, seed=2)
    x[:20, :, :, :8] = 1  # a floor under the first 20
    np.testing.assert_allclose(rbf_kernel(x[:4].reshape(4, -1).astype(np.float32), x.reshape(40, -1).astype(np.float32), 1e-4),
                               sklearn_rbf(x[:4].reshape(4, -1), x.reshape(40, -1), gamma=1e-4), rtol=1e-10)  # fmt: skip
    targets = np.zeros((40, 10), np.float32)
    targets[:20, 3] = 1
    mask = np.zeros((40, 10), bool)
    mask[:, 3] = True
    svm = GridSVM().fit(dataset.Samples(x[::2], targets[::2], mask[::2], np.arange(20), np.zeros(20, np.int64)))
    scores = svm.scores(x[1::2])
    assert ((scores[:, 3] > 0) == (targets[1::2, 3] > 0)).all()
    assert (scores[:, 0] == 0).all()  # an output nothing labels: no preference


@pytest.mark.parametrize("argv", [
    ["grasp-pose", "generate", "--split", "train", "--per-object", "0", "--seed", "0", "--out", "x.h5"],
    ["grasp-pose", "generate", "--split", "train", "--per-object", "1", "--seed", "-3", "--out", "x.h5"],
    ["grasp-pose", "train", "--arch", "choi-3dcnn", "--data", "missing.h5", "--out", "ckpt", "--epochs", "0"],
    ["grasp-pose", "train", "--arch", "choi-3dcnn", "--data", "missing.h5", "--out", "ckpt"],
    ["grasp-pose", "success", "--cnn", "nowhere", "--out", "s.json", "--tries", "0"],
])  # fmt: skip
def test_bad_command_lines_exit_2_and_write_nothing(argv, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "error:" in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


# -- the shipped 3-D CNN -------------------------------------------------------------------------
def test_the_shipped_cnn_loads_checked_and_is_the_evaluated_one(tmp_path):
    import importlib.resources
    import pathlib

    from softgrasp_gym.predictor import pretrained

    assert set(pretrained.GRASP_POSE_PRETRAINED) == set(pretrained.GRASP_POSE_SHA256) == {"choi4-3dcnn"}
    root = pathlib.Path(str(importlib.resources.files("softgrasp_gym.predictor") / "weights" / "choi4-3dcnn"))
    assert _sha256((root / WEIGHTS).read_bytes()) == pretrained.GRASP_POSE_SHA256["choi4-3dcnn"]
    model, config = voxnet.load_pretrained()
    assert isinstance(model, voxnet.GraspPoseCNN) and not model.training
    assert config["arch"] == "choi-3dcnn" and config["hparams"] == {"channels": 32, "stride": 2, "hidden": 128}
    assert config["dataset"]["split"] == "train" and config["dataset"]["hand"] == "choi4"
    p = voxnet.probabilities(model, grids(3))
    assert p.shape == (3, 10) and bool(((p >= 0) & (p <= 1)).all())
    # the figures in docs/grasp_pose/ were measured with these very weights
    docs = pathlib.Path(__file__).parents[1] / "docs" / "grasp_pose"
    evaluation = json.loads((docs / "evaluation" / "evaluation.json").read_text())
    assert evaluation["cnn"]["weights_sha256"] == pretrained.GRASP_POSE_SHA256["choi4-3dcnn"]
    assert json.loads((docs / "success.json").read_text())["cnn"]["weights_sha256"] == pretrained.GRASP_POSE_SHA256["choi4-3dcnn"]
    card = root.parent / "MODEL_CARD.md"
    assert "choi4-3dcnn" in card.read_text()
    # a copy under the shipped name with altered weights and a regenerated .sha256 is refused
    copy = tmp_path / "choi4-3dcnn"
    shutil.copytree(root, copy)
    torch.manual_seed(0)
    voxnet.save(voxnet.GraspPoseCNN(), None, copy)
    with pytest.raises(ValueError, match="recorded in softgrasp_gym.predictor.pretrained"):
        voxnet.load(copy)
    with pytest.raises(ValueError, match="unknown pretrained grasp-pose network"):
        voxnet.load_pretrained("choi-nope")
