"""Grasp-failure predictors from IMU glove signals (needs the ``train`` extra: torch, safetensors).

- :mod:`~softgrasp_gym.predictor.networks`: Arapi et al. 2020's 2-D CNN classifier and
  CNN+LSTM predictor, Averta et al. 2021's GRU per anticipation delta; sizes derived from
  the IMU layout, normalisation stored as buffers.
- :mod:`~softgrasp_gym.predictor.checkpoint`: safetensors + JSON config + sha256
  checkpoints, rebuilt in code and loaded with strict key matching (never unpickled).
- :mod:`~softgrasp_gym.predictor.online`: batched online inference, the paper's 5 Hz FIFO
  window and an O(1)-per-sample streaming mode, with the k-in-a-row slip trigger.
- :mod:`~softgrasp_gym.predictor.pretrained`: the shipped SoftHand predictors,
  :func:`load_pretrained` (see ``weights/MODEL_CARD.md``).

``import softgrasp_gym`` never imports this package (torch stays optional).
"""

from softgrasp_gym.predictor.checkpoint import load, model_config, save
from softgrasp_gym.predictor.networks import (
    ARCHITECTURES,
    GRU_SIZES,
    Classifier,
    GRUPredictor,
    IMUNet,
    Predictor,
    RecurrentNet,
    build_model,
    normalization_from_data,
)
from softgrasp_gym.predictor.online import Decisions, OnlinePredictor
from softgrasp_gym.predictor.pretrained import PRETRAINED, load_pretrained, pretrained_dir

__all__ = [
    "ARCHITECTURES",
    "GRU_SIZES",
    "Classifier",
    "Decisions",
    "GRUPredictor",
    "IMUNet",
    "OnlinePredictor",
    "PRETRAINED",
    "Predictor",
    "RecurrentNet",
    "build_model",
    "load",
    "load_pretrained",
    "model_config",
    "normalization_from_data",
    "pretrained_dir",
    "save",
]
