"""Training the body-part forest (paper, section IV.B) on carved, labelled frames.

    from voxmocap.training.forest import ForestConfig, train_forest
    model = train_forest([(occupancy, indices, labels), ...], ForestConfig(seed=1))
    model.save("body.vxf")

Frames are (occupancy (nx, ny, nz) uint8, indices (N, 3) int32, labels (N,) uint8[,
position_reference (ix, iy, iz)]): the carved grid, the voxels to learn from (occupied ones)
and their part ids, and for position tests the voxel they measure from. C++ reads them in
place; no copies are made."""

from __future__ import annotations

import json
import logging
from typing import Any, Callable, Iterable

from voxmocap import _core
from voxmocap.io.model_file import ForestConfig, ForestModel

__all__ = ["ForestConfig", "ForestModel", "train_forest"]

log = logging.getLogger("voxmocap.training.forest")


def _frame_tuple(frame: Any) -> tuple:
    if isinstance(frame, tuple):
        return frame
    if all(hasattr(frame, a) for a in ("occupancy", "indices", "labels")):
        ref = getattr(frame, "position_reference", None)
        return (frame.occupancy, frame.indices, frame.labels) + (() if ref is None else (tuple(ref),))
    if isinstance(frame, list) and len(frame) in (3, 4):
        return tuple(frame)
    raise TypeError(f"a training frame is (occupancy, indices, labels[, position_reference]), got {type(frame).__name__}")


def train_forest(frames: Iterable[Any], config: ForestConfig | None = None,
                 progress: Callable[[Any], None] | None = None,
                 provenance: dict | None = None) -> ForestModel:
    """Trains on frames of (occupancy, indices, labels) (tuples or objects with those
    attributes). progress(p) receives a _core.ForestTrainProgress once per tree level
    (p.message is the log line; it is also logged at INFO on "voxmocap.io.model_file")."""
    config = config or ForestConfig()
    core_config = config.to_core()

    def report(p):
        log.info(p.message)
        if progress is not None:
            progress(p)

    model = _core.train_forest([_frame_tuple(f) for f in frames], core_config, report)
    model.provenance_json = json.dumps(provenance or {}, sort_keys=True)
    return ForestModel(model)
