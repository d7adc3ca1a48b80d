"""Test material: the stand-in dataset (voxmocap.studio.stand_in_dataset) and a small model
that any test may run."""

from voxmocap import _core
from voxmocap.training.forest import ForestConfig, train_forest
from voxmocap.studio.stand_in_dataset import FRAMES, FRAME_US, stand_in_joints, write_stand_in_dataset  # noqa: F401


def write_any_model(path):
    """A small forest of the body-part table (its answers are shown or compared, not judged)."""
    frames = [_core.forest_body_scene(40 + i) for i in range(2)]
    config = ForestConfig(num_trees=2, max_depth=10, num_candidates=20, window_vox=30, subsample_fraction=0.3,
                          num_classes=int(_core.NUM_PARTS), voxel_size_m=0.01, seed=5)
    train_forest(frames, config, provenance={"canonical_heading": True}).save(path)
    return path
