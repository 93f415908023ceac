"""Shipped failure predictors, trained by the suite's own commands on its own datasets.

The checkpoints live inside the package (``softgrasp_gym/predictor/weights/<name>/``);
``weights/MODEL_CARD.md`` gives, for each, the command, data, seeds and evaluation figures.
Nothing is downloaded: :func:`load_pretrained` reads the packaged files through
:func:`~softgrasp_gym.predictor.checkpoint.load`, which matches the keys strictly and checks
the weights' sha256 against :data:`PRETRAINED_SHA256`, recorded here in the code (a
regenerated ``.sha256`` beside altered weights does not pass), and refuses non-finite weights.
"""

from __future__ import annotations

import importlib.resources
import pathlib

import torch

from softgrasp_gym.predictor.checkpoint import load
from softgrasp_gym.predictor.networks import IMUNet

#: name -> what it is (hand, IMU layout, network); the directory under ``weights/``.
PRETRAINED: dict[str, str] = {
    "softhand-arapi16-classifier": "SoftHand, arapi16 glove: Arapi 2020 CNN, whole-trial success/failure",
    "softhand-arapi16-predictor": "SoftHand, arapi16 glove: Arapi 2020 CNN+LSTM, per-step failure",
    "softhand-averta17-gru1": "SoftHand, averta17 glove: Averta 2021 GRU, delta 1 s, success/central/lateral",
    "softhand-averta17-gru2": "SoftHand, averta17 glove: Averta 2021 GRU, delta 2 s, success/central/lateral",
    "softhand-averta17-gru3": "SoftHand, averta17 glove: Averta 2021 GRU, delta 3 s, success/central/lateral",
    # physics v1 (GraspLift-v1, dataset schema 3): trained on the v1 averta2021 file (720 trials, root seed 11)
    "softhand-averta17-v1-gru1": "SoftHand, averta17 glove, physics v1: Averta 2021 GRU, delta 1 s, success/central/lateral",
    "softhand-averta17-v1-gru2": "SoftHand, averta17 glove, physics v1: Averta 2021 GRU, delta 2 s, success/central/lateral",
    "softhand-averta17-v1-gru3": "SoftHand, averta17 glove, physics v1: Averta 2021 GRU, delta 3 s, success/central/lateral",
    # physics v2 (GraspLift-v2, dataset schema 4): trained on the v2 averta2021 file (1440 trials, root seed 31)
    "softhand-averta17-v2-gru1": "SoftHand, averta17 glove, physics v2: Averta 2021 GRU, delta 1 s, success/central/lateral",
    "softhand-averta17-v2-gru2": "SoftHand, averta17 glove, physics v2: Averta 2021 GRU, delta 2 s, success/central/lateral",
    "softhand-averta17-v2-gru3": "SoftHand, averta17 glove, physics v2: Averta 2021 GRU, delta 3 s, success/central/lateral",
    # physics v3 (GraspLift-v3, dataset schema 5): trained on the v3 averta2021 file (1440 trials, root seed 51)
    "softhand-averta17-v3-gru1": "SoftHand, averta17 glove, physics v3: Averta 2021 GRU, delta 1 s, success/central/lateral",
    "softhand-averta17-v3-gru2": "SoftHand, averta17 glove, physics v3: Averta 2021 GRU, delta 2 s, success/central/lateral",
    "softhand-averta17-v3-gru3": "SoftHand, averta17 glove, physics v3: Averta 2021 GRU, delta 3 s, success/central/lateral",
    # physics v3, trained on the lead segments plus success windows from the whole streams (segment mode "stream")
    "softhand-averta17-v3-stream-gru1": "SoftHand, averta17 glove, physics v3, trained on whole streams: Averta 2021 GRU, delta 1 s",
    "softhand-averta17-v3-stream-gru2": "SoftHand, averta17 glove, physics v3, trained on whole streams: Averta 2021 GRU, delta 2 s",
    "softhand-averta17-v3-stream-gru3": "SoftHand, averta17 glove, physics v3, trained on whole streams: Averta 2021 GRU, delta 3 s",
    # physics v1: Arapi 2020's classifier for paper 1's three columns (200 training trials per hand)
    "softhand-arapi16-v1-classifier": "SoftHand, arapi16 glove, physics v1: Arapi 2020 whole-trial success/failure classifier",
    "rbo-arapi16-v1-classifier": "RBO hand, arapi16 glove, physics v1: Arapi 2020 whole-trial success/failure classifier",
    "mixed-arapi16-v1-classifier": "SoftHand and RBO hand merged, arapi16 glove, physics v1: Arapi 2020 whole-trial classifier",
    "softhand-arapi16-v1-predictor": "SoftHand, arapi16 glove, physics v1: Arapi 2020 per-step failure predictor (CNN + LSTM)",
    "rbo-arapi16-v1-predictor": "RBO hand, arapi16 glove, physics v1: Arapi 2020 per-step failure predictor (CNN + LSTM)",
    "mixed-arapi16-v1-predictor": "SoftHand and RBO hand merged, arapi16 glove, physics v1: Arapi 2020 per-step failure predictor",
    # physics v2: Arapi 2020's classifier and predictor for paper 1's three columns (200 training trials per hand)
    "softhand-arapi16-v2-classifier": "SoftHand, arapi16 glove, physics v2: Arapi 2020 whole-trial success/failure classifier",
    "rbo-arapi16-v2-classifier": "RBO hand, arapi16 glove, physics v2: Arapi 2020 whole-trial success/failure classifier",
    "mixed-arapi16-v2-classifier": "SoftHand and RBO hand merged, arapi16 glove, physics v2: Arapi 2020 whole-trial classifier",
    "softhand-arapi16-v2-predictor": "SoftHand, arapi16 glove, physics v2: Arapi 2020 per-step failure predictor (CNN + LSTM)",
    "rbo-arapi16-v2-predictor": "RBO hand, arapi16 glove, physics v2: Arapi 2020 per-step failure predictor (CNN + LSTM)",
    "mixed-arapi16-v2-predictor": "SoftHand and RBO hand merged, arapi16 glove, physics v2: Arapi 2020 per-step failure predictor",
    # physics v3: Arapi 2020's classifier for paper 1's three columns (200 training trials per hand)
    "softhand-arapi16-v3-classifier": "SoftHand, arapi16 glove, physics v3: Arapi 2020 whole-trial success/failure classifier",
    "rbo-arapi16-v3-classifier": "RBO hand, arapi16 glove, physics v3: Arapi 2020 whole-trial success/failure classifier",
    "mixed-arapi16-v3-classifier": "SoftHand and RBO hand merged, arapi16 glove, physics v3: Arapi 2020 whole-trial classifier",
    # physics v3: Arapi 2020's per-step predictor, the same columns and files
    "softhand-arapi16-v3-predictor": "SoftHand, arapi16 glove, physics v3: Arapi 2020 per-step failure predictor (CNN + LSTM)",
    "rbo-arapi16-v3-predictor": "RBO hand, arapi16 glove, physics v3: Arapi 2020 per-step failure predictor (CNN + LSTM)",
    "mixed-arapi16-v3-predictor": "SoftHand and RBO hand merged, arapi16 glove, physics v3: Arapi 2020 per-step failure predictor",
}

#: name -> sha256 of its shipped ``model.safetensors`` (update with the weights, never from the files).
PRETRAINED_SHA256: dict[str, str] = {
    "softhand-arapi16-classifier": "168748d42c4262cb09cf940370e91920e1d2890463e3a37d0006e777d084b3b1",
    "softhand-arapi16-predictor": "021035a7478d22d14b57f09615f5b554b9919f14e4ba6f37ff8fbe4770cfa1f9",
    "softhand-averta17-gru1": "f225d91c1572be47630ebe694118acf839c7177a3d05aa67b9098adf6fccbe80",
    "softhand-averta17-gru2": "7c2ea1d41fb8fcd777ef8f1fa5fc0a850ba584c35a5763c561ec868c4aec826c",
    "softhand-averta17-gru3": "aa91124349793d9cbdfec05f22c5f9ed422c128c5bfe003d6dbabbe59ccc0745",
    "softhand-averta17-v1-gru1": "c0dd7455d5228ee41a0d00a49b4e1e55f9b333d0a40c808ea892af0b812725f9",
    "softhand-averta17-v1-gru2": "cb58f4b55288f674deb7e614e243ad5657c3bfa89cd7be0f6a41510b63a8afc8",
    "softhand-averta17-v1-gru3": "d4ae1a82ed35695fa7d15c0dffc73b4bd20416662841926df27661e0a77c3190",
    "softhand-averta17-v2-gru1": "a59ce417f69feb63154efa921ab6997be19eb0b82d146de8f245ee0850b9346e",
    "softhand-averta17-v2-gru2": "b25e2ed45d9feb6f0286667be351df4b6bd6a5175f1c611ae1e83e1878069833",
    "softhand-averta17-v2-gru3": "5f79baf459072e1796ad88a3af68b420840852ff7ae17e96723b810b75d7d1be",
    "softhand-averta17-v3-gru1": "09e091b907ab168cf7e3af773d04924c907c108f39aa02c04a07db7001808da0",
    "softhand-averta17-v3-gru2": "f56f36677600122fc217077b43ada90e784c109e26752f3a660dc67f4e9ca213",
    "softhand-averta17-v3-gru3": "e916948da5d2280b7cefb87f5124f128eb6e647ffd2ca73400b21ea0156ab29a",
    "softhand-averta17-v3-stream-gru1": "ed007eca9bde8c9560cea0f013350256f38593ad0762ffdb04867ffa12c837cf",
    "softhand-averta17-v3-stream-gru2": "038240978567de68cea579bf8509a60ed103ace5bb3f0ef0d6678b17313a51ef",
    "softhand-averta17-v3-stream-gru3": "8c8f35dcb0dfd7c87f0b1c7ff02939a356ff197c7dd8bfc022da02c185c50196",
    "softhand-arapi16-v1-classifier": "89656da723a775f463591ec23a91ae6592a62a2ef7daf66fb30e9f79b54ea654",
    "rbo-arapi16-v1-classifier": "968f881d12f8acea767a750aea6695fdb77cd485aa8bbe29f81c2957738d2ac9",
    "mixed-arapi16-v1-classifier": "0c1d9b87cc8837ce94c9189c1ce61cf4e89b82cf631e3c0db7799a3222be1771",
    "softhand-arapi16-v1-predictor": "5810537cf44f6d6bd11700c1fd7175c42be4902d4ed66e1118da5ac036f6f0e4",
    "rbo-arapi16-v1-predictor": "f5cfe88e0ac7ad3a8fdabbf1fd8f1b1b4e1ba96ff902e96ebe5d79c8e79bcf1a",
    "mixed-arapi16-v1-predictor": "62951c42cc7c15924fc48648d7d86ddb2128e417387336a33579b3b2d4e2eb7a",
    "softhand-arapi16-v2-classifier": "3320597a6286a9cc4f1f53ee94959196ba768238ebf7834d17436767c9edadeb",
    "rbo-arapi16-v2-classifier": "42ae968d22a0aa9748a36f0dd540283ca2ed40406e010147f5743432fc91e864",
    "mixed-arapi16-v2-classifier": "10da3a73f8808d979af05d079b3ec62c53f7477b17644f35fd43dea3bd07b4fb",
    "softhand-arapi16-v2-predictor": "ab6ba1bb7d8990ecce0bcec120e987360196112bf89cc366ea0920a8bb60598d",
    "rbo-arapi16-v2-predictor": "bb7afd922c87cee72626a430915656e8ffa3c5a54f3f28c86a488986a67794ad",
    "mixed-arapi16-v2-predictor": "704691ab3b3ee169b738e180a730243058a4464d71cafbecb0802149d1958972",
    "softhand-arapi16-v3-classifier": "95fc4031f7902cfa0dc8faadbf61600c919718ccffdbe80b0814461d4cf1d365",
    "rbo-arapi16-v3-classifier": "ef98470e56e361a4280df84c7fffbcb804a206dbeb83f0057db9c3e07f410fe6",
    "mixed-arapi16-v3-classifier": "d3673807bb85dee2d0952c41de7cd5cc6b56c5ca49e47f331b5b862f0690c0f5",
    "softhand-arapi16-v3-predictor": "7552c1a193763a89386dfbddc02ee07ef060a29f519f9a23f6098a173866df0d",
    "rbo-arapi16-v3-predictor": "d66acdbcd217f371e9975cafbee873504f9fd5025920a3ac0758a4eae00f89b0",
    "mixed-arapi16-v3-predictor": "e369bc7833d8a694bc11ec87fd7dbca7f1c90777937b8b5b512f2cdb08ffa0a4",
}


#: Shipped grasp-pose networks (Choi et al. 2018's 3-D CNN), under ``weights/<name>/``, loaded by
#: :func:`softgrasp_gym.predictor.voxnet.load_pretrained`: name -> what it is, name -> sha256.
GRASP_POSE_PRETRAINED: dict[str, str] = {
    "choi4-3dcnn": "choi4 gripper, GraspPose-v0 labels: Choi 2018 3-D CNN, 6 directions + 4 wrist angles from a 32^3 grid",
}
GRASP_POSE_SHA256: dict[str, str] = {
    "choi4-3dcnn": "4c707db532802195515e978e553a5614c2b4069b0ef846e9b98bb82cfeadec4e",
}


def pretrained_dir(name: str) -> pathlib.Path:
    """The packaged checkpoint directory of ``name``."""
    if name not in PRETRAINED:
        raise ValueError(f"unknown pretrained predictor {name!r}; expected one of {sorted(PRETRAINED)}")
    root = importlib.resources.files("softgrasp_gym.predictor") / "weights" / name
    return pathlib.Path(str(root))


def load_pretrained(name: str, device: str | torch.device = "cpu") -> tuple[IMUNet, dict]:
    """The shipped network ``name`` (in ``eval()`` mode) and its config.

    Raises:
        ValueError: an unknown name, or packaged files that fail the checkpoint checks
            (weights whose sha256 is not the recorded one included).
    """
    return load(pretrained_dir(name), device=device, sha256=PRETRAINED_SHA256[name])


__all__ = ["GRASP_POSE_PRETRAINED", "GRASP_POSE_SHA256", "PRETRAINED", "PRETRAINED_SHA256", "load_pretrained", "pretrained_dir"]
