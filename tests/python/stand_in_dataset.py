"""Test material: the stand-in dataset (voxmocap.studio.stand_in_dataset) and a small model
that any test may run."""

from voxmocap import _core
from voxmocap.training.forest import ForestConfig, train_forest
from voxmocap.studio.stand_in_dataset import FRAMES, FRAME_US, stand_in_joints, write_stand_in_dataset  # noqa: F401


def write_any_model(path, heading_sign: str | None = None):
    """A small forest of the body-part table (its answers are shown or compared, not judged).
    heading_sign "forest": the forest turns each person (and live capture and evaluation
    follow its heading from frame set to frame set)."""
    frames = [_core.forest_body_scene(40 + i) for i in range(2)]
    config = ForestConfig(num_trees=2, max_depth=10, num_candidates=20, window_vox=30, subsample_fraction=0.3,
                          num_classes=int(_core.NUM_PARTS), voxel_size_m=0.01, seed=5)
    provenance = {"canonical_heading": True, **({"heading_sign": heading_sign} if heading_sign else {})}
    train_forest(frames, config, provenance=provenance).save(path)
    return path
