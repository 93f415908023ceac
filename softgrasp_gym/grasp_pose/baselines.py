"""The paper's baselines: RAND, the principal-axis heuristic (PCA) and an SVM on the flattened
grid (scikit-learn's ``SVC``). Each gives scores ``(n, 10)`` for grids ``(n, 32, 32, 32)``: 6 directions
then 4 wrist angles, the highest score being the choice (the FCN is a network:
:class:`~softgrasp_gym.predictor.voxnet.GraspPoseFCN`).

PCA: the principal axis ``p`` is the first principal component of the occupied voxels'
centres. The direction scores ``-|a . p|``: approach across the object's long axis (ties, as for
an upright object, go to the first in :data:`~softgrasp_gym.grasp_pose.poses.DIRECTIONS`
order after a 1e-3 preference for each earlier direction). The wrist scores ``-|c . p|`` for
the closing axis ``c`` of each wrist angle of a top grasp in the grid's frame (a turned grid is
a top grasp): close across the long axis. An empty grid scores 0 everywhere.
"""

from __future__ import annotations

import numpy as np

from softgrasp_gym.grasp_pose import poses
from softgrasp_gym.grasp_pose.dataset import N_OUT, Samples

TOP_CLOSING = np.stack([poses.closing_axis(0, w) for w in range(len(poses.WRIST_ANGLES))])
TIE_BREAK = 1e-3


def rand_scores(n: int, rng: np.random.Generator) -> np.ndarray:
    """Uniform random scores: a uniformly random direction and wrist angle."""
    return rng.random((n, N_OUT))


def principal_axis(grid: np.ndarray) -> np.ndarray | None:
    """Unit first principal axis of the occupied voxels (None for fewer than 2)."""
    points = np.argwhere(grid > 0).astype(float)
    if len(points) < 2:
        return None
    centred = points - points.mean(axis=0)
    return np.linalg.svd(centred, full_matrices=False)[2][0]


def pca_scores(grids: np.ndarray) -> np.ndarray:
    """The principal-axis heuristic's scores (see the module doc)."""
    scores = np.zeros((len(grids), N_OUT))
    preference = -TIE_BREAK * np.arange(len(poses.DIRECTIONS))
    for i, grid in enumerate(grids):
        axis = principal_axis(grid)
        if axis is None:
            continue
        scores[i, :6] = -np.abs(poses.APPROACH @ axis) + preference
        scores[i, 6:] = -np.abs(TOP_CLOSING @ axis)
    return scores


def rbf_kernel(a: np.ndarray, b: np.ndarray | None = None, gamma: float = 1.0) -> np.ndarray:
    """``exp(-gamma |a_i - b_j|^2)`` through one float32 matrix product (exact for the grids'
    small integers), in float64."""
    b = a if b is None else b
    sq = (a * a).sum(axis=1)[:, None] + (b * b).sum(axis=1)[None, :] - 2.0 * (a @ b.T)
    return np.exp(-gamma * np.maximum(sq.astype(np.float64), 0.0))


class GridSVM:
    """One SVM per output on the flattened grid: ``sklearn.svm.SVC`` with its default RBF kernel
    ``exp(-gamma |x - x'|^2)``, ``C = 1`` and ``gamma = "scale"`` (1 / (n_features * var(x))),
    each fitted on the samples that label that output; scores are their decision values. The
    kernel matrices are computed once by a matrix product (:func:`rbf_kernel`) and passed as
    ``kernel="precomputed"``: the same SVMs, but libsvm's own kernel evaluations took 12 min for
    420 grids of 32 768 voxels on this machine (and a linear SVM did not converge in 5000
    liblinear iterations)."""

    def __init__(self, C: float = 1.0) -> None:
        self.C = C
        self.models: list = []
        self.train_x: np.ndarray | None = None
        self.gamma = 0.0

    def fit(self, samples: Samples) -> GridSVM:
        from sklearn.svm import SVC

        x = samples.grids.reshape(len(samples), -1).astype(np.float32)
        self.train_x, self.gamma = x, 1.0 / (x.shape[1] * float(x.var()))
        gram = rbf_kernel(x, gamma=self.gamma)
        self.models = []
        for k in range(N_OUT):
            rows = np.flatnonzero(samples.mask[:, k])
            y = samples.targets[rows, k] > 0.5
            if len(set(y.tolist())) < 2:  # one class (+-1) or no sample (0): a constant decision
                self.models.append((rows, 0.0 if len(y) == 0 else float(y[0]) * 2.0 - 1.0))
                continue
            self.models.append((rows, SVC(C=self.C, kernel="precomputed").fit(gram[np.ix_(rows, rows)], y)))
        return self

    def scores(self, grids: np.ndarray) -> np.ndarray:
        if self.train_x is None:
            raise ValueError("fit the SVM first")
        kernel = rbf_kernel(grids.reshape(len(grids), -1).astype(np.float32), self.train_x, gamma=self.gamma)
        return np.stack([np.full(len(grids), m) if isinstance(m, float) else m.decision_function(kernel[:, rows])
                         for rows, m in self.models], axis=1)  # fmt: skip
