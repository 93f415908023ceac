"""The grasp-pose objects (Choi et al. 2018 protocol): 10 training and 10 unseen test objects.

Household-sized objects built from the primitive shapes of :mod:`softgrasp_gym.models.objects`
(which registers them, family ``"grasp_pose"``, groups ``"grasp_pose_train"`` and
``"grasp_pose_test"``). The two sets share no object; the test set mixes shapes seen in
training at other proportions (a jar, a stick, a cereal box) with shapes never seen (a pyramid,
a flat bottle, a brick). Sizes fit the four-finger gripper (90 mm between its finger rows,
95 mm fingers): some are graspable from many of the 24 poses, some (long, flat or low objects)
only from a few. This module holds plain data so that ``objects.py`` can import it.

| object | shape | size (m, per shape) | surface | mass (kg) |
|---|---|---|---|---|
"""

from __future__ import annotations

FAMILY = "grasp_pose"

#: (name stem, shape, size, surface, base mass); the object is named ``gp_<stem>_<surface>``.
TRAIN = (
    ("can", "cylinder", (0.033, 0.120), "rough", 0.15),
    ("ball", "sphere", (0.035,), "rough", 0.10),
    ("long_box", "box", (0.160, 0.050, 0.045), "rough", 0.12),
    ("flat_box", "box", (0.120, 0.085, 0.030), "rough", 0.10),
    ("tall_box", "box", (0.060, 0.050, 0.170), "rough", 0.15),
    ("bottle", "bottle", (0.032, 0.140, 0.012, 0.040), "smooth", 0.20),
    ("mug", "mug", (0.038, 0.090, 0.030), "smooth", 0.12),
    ("tube", "tube", (0.170, 0.045, 0.040), "smooth", 0.08),
    ("egg", "ellipsoid", (0.045, 0.032, 0.030), "smooth", 0.06),
    ("lshape", "lshape", (0.060, 0.090, 0.020, 0.040), "rough", 0.10),
)
TEST = (
    ("jar", "cylinder", (0.040, 0.100), "smooth", 0.20),
    ("softball", "sphere", (0.042,), "rough", 0.12),
    ("stick", "box", (0.200, 0.035, 0.035), "rough", 0.08),
    ("cereal", "box", (0.090, 0.040, 0.150), "rough", 0.15),
    ("spray", "bottle", (0.027, 0.150, 0.010, 0.050), "smooth", 0.18),
    ("cup", "mug", (0.034, 0.080, 0.025), "rough", 0.10),
    ("case", "ellipsoid", (0.090, 0.030, 0.025), "rough", 0.07),
    ("pyramid", "pyramid", (0.070, 0.070), "rough", 0.10),
    ("shampoo", "flat_bottle", (0.065, 0.040, 0.140, 0.012, 0.030), "smooth", 0.20),
    ("brick", "box", (0.080, 0.060, 0.050), "rough", 0.12),
)


def name(row: tuple) -> str:
    """The registered name of a row of :data:`TRAIN` or :data:`TEST`."""
    return f"gp_{row[0]}_{row[3]}"


#: ``ObjectSpec`` arguments (name, family, shape, size, surface, base_mass) of every object.
ROWS = tuple((name(r), FAMILY, r[1], r[2], r[3], r[4]) for r in (*TRAIN, *TEST))
GROUPS = {
    "grasp_pose_train": tuple(name(r) for r in TRAIN),
    "grasp_pose_test": tuple(name(r) for r in TEST),
}

__doc__ += "".join(f"| ``{name(r)}`` | {r[1]} | {r[2]} | {r[3]} | {r[4]} |\n" for r in (*TRAIN, *TEST))
