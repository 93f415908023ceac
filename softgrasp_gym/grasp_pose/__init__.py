"""Grasp poses from voxel grids (Choi et al. 2018): the 24 orientations (:mod:`.poses`), the
GraspPose-v0 wrappers (:mod:`.wrappers`), labelled grasps (:mod:`.dataset`, ``softgrasp
grasp-pose generate``), baselines, the 3-D CNN's training and the evaluations.

Modules are imported on use: :mod:`.poses` is what the task needs, the rest sits above it.
"""
