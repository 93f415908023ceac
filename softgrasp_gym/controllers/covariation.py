"""The chapter's reactive grasp for Top-type and Lateral primitives: 13 basis adaptations and
the covariation rule that picks one from the fingertip IMUs.

On contact, the chapter compares the fingertip acceleration profile ``a : [0, T] -> R^5``
with the profiles ``alpha_i`` recorded while a person performed each of 13 basis adaptation
movements, and executes ``j = argmax_i integral_0^T a(t)^T alpha_i(t) dt``.

Here a basis adaptation is a move of the wrist across the approach direction (in the
:func:`~softgrasp_gym.controllers.reactions.approach_basis` plane): none, 20 mm in eight
directions, 40 mm along the four axes (:data:`BASIS`). It is the correction of a start
misplaced by the opposite move (an object localised that far off). Recording
(``scripts/record_adaptations.py``) stands in for the person: for each primitive, hand and
adaptation, the start is misplaced by ``-BASIS[i]`` on training objects, the approach runs
until the glove detects the contact and the profile over ``T`` is recorded; ``alpha_i`` is
the mean over the recordings. The profiles ship in ``controllers/data/adaptations.npz``
(:func:`load_templates`).
"""

from __future__ import annotations

import functools
import json
import math
import pathlib

import numpy as np

DIAGONAL = math.sqrt(0.5)
#: The 13 basis adaptations: moves (m) across the approach, in the approach basis.
BASIS = np.array(
    [[0.0, 0.0]]
    + [[0.02 * math.cos(k * math.pi / 4), 0.02 * math.sin(k * math.pi / 4)] for k in range(8)]
    + [[0.04, 0.0], [0.0, 0.04], [-0.04, 0.0], [0.0, -0.04]]
)
N_ADAPTATIONS = len(BASIS)
#: The primitives that react by covariation.
COVARIATION_PRIMITIVES = ("top", "top_left", "top_right", "lateral")
DATA = pathlib.Path(__file__).with_name("data") / "adaptations.npz"


def covariation(profile: np.ndarray, templates: np.ndarray, dt: float) -> np.ndarray:
    """``integral a(t)^T alpha_i(t) dt`` for every template: ``(T, n)`` and ``(k, T, n)`` -> ``(k,)``."""
    profile = np.asarray(profile, dtype=float)
    templates = np.asarray(templates, dtype=float)
    if templates.ndim != 3 or profile.shape != templates.shape[1:]:
        raise ValueError(f"profile {profile.shape} and templates {templates.shape} must be (T, n) and (k, T, n)")
    return np.einsum("tn,ktn->k", profile, templates) * dt


def select(profile: np.ndarray, templates: np.ndarray, dt: float) -> int:
    """The chapter's rule: the adaptation whose recorded profile covaries most with ``profile``."""
    return int(np.argmax(covariation(profile, templates, dt)))


@functools.lru_cache(maxsize=None)
def _load(path: str) -> tuple[dict, dict[tuple[str, str], np.ndarray]]:
    with np.load(path, allow_pickle=False) as data:
        meta = json.loads(str(data["meta"]))
        templates = {}
        for key in data.files:
            if key.startswith("templates/"):
                _, hand, primitive = key.split("/")
                templates[hand, primitive] = data[key].astype(np.float64)
    return meta, templates


def load_templates(hand: str, primitive: str, path: str | pathlib.Path = DATA) -> np.ndarray:
    """The recorded profiles ``(13, T, n_tips)`` of a hand (blueprint name) and primitive.

    Raises:
        ValueError: no recording for that hand and primitive (``scripts/record_adaptations.py``
            makes them).
    """
    _, templates = _load(str(path))
    if (hand, primitive) not in templates:
        raise ValueError(
            f"no recorded adaptation profiles for hand {hand!r} and primitive {primitive!r} in {path}; "
            f"recorded: {sorted(templates)}"
        )
    return templates[hand, primitive]


def recording_metadata(path: str | pathlib.Path = DATA) -> dict:
    """How the shipped profiles were recorded (command, commit, seed, objects, counts)."""
    return dict(_load(str(path))[0])


class CovariationChooser:
    """``profile -> adaptation move`` by the covariation rule, for one hand and primitive."""

    def __init__(self, hand: str, primitive: str, dt: float, path: str | pathlib.Path = DATA) -> None:
        self.templates = load_templates(hand, primitive, path)
        self.dt = dt
        self.last: int | None = None

    def __call__(self, profile: np.ndarray) -> np.ndarray:
        self.last = select(profile, self.templates, self.dt)
        return BASIS[self.last].copy()
