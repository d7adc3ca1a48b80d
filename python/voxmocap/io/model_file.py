"""The model file: the trained body-part forest (paper, section IV.B), its training
configuration and provenance, saved and loaded through voxmocap._core.

    from voxmocap.io.model_file import load_forest
    model = load_forest("body.vxf")
    posteriors, labels = model.predict(occupancy, indices)
    model.save("copy.vxf")

Training lives in voxmocap.training.forest. The inputs of predict are read in place; no
copies are made."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from voxmocap import _core

TEST_FAMILIES = ("threshold", "subset")


@dataclass
class ForestConfig:
    """Training parameters. Defaults follow the paper (Table I) except max_depth (50 there,
    20 here for speed) and the test family (the paper thresholds the code; the subset test
    generalises it and measured better, see tools/bench_forest.py)."""

    num_trees: int = 3
    max_depth: int = 20
    num_candidates: int = 1500  # fresh random offset sets per node
    min_samples_leaf: int = 5
    window_vox: int = 70  # offsets within +-window_vox/2 per axis: the paper's 70 cm at 1 cm voxels
    # Share of each node's candidates that test the voxel's position in the person's frame
    # (across from the pivot, up from the floor) instead of the occupancy code; 0 = the
    # paper's feature alone. Frames then need their position reference (4-tuples).
    position_share: float = 0.0
    test_family: str = "subset"  # or "threshold" (code < tau), the paper's
    subsample_fraction: float = 0.15  # of each frame's voxels, drawn per tree
    max_split_samples: int = 10000  # a node chooses its split on at most this many samples
    level_split_samples: int = 2_000_000  # the nodes of a level, all together (0 = no limit)
    min_gain_nats: float = 1e-6
    seed: int = 0
    num_classes: int = int(_core.NUM_PARTS)  # part ids 0..NUM_PARTS-1 (0 = background)
    voxel_size_m: float = 0.01
    num_threads: int = 0  # 0 = every core; the model does not depend on it

    def to_core(self) -> "_core.ForestTrainConfig":
        if self.test_family not in TEST_FAMILIES:
            raise ValueError(f"test_family: expected one of {TEST_FAMILIES}, got {self.test_family!r}")
        c = _core.ForestTrainConfig()
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "test_family":
                value = _core.TestFamily.SUBSET if value == "subset" else _core.TestFamily.THRESHOLD
            setattr(c, f.name, value)
        c.validate()
        return c

    @classmethod
    def from_json(cls, text: str) -> "ForestConfig":
        data = json.loads(text)
        known = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in data.items() if k in known})


class ForestModel:
    """A trained forest: predict, save, metadata."""

    def __init__(self, core: "_core.Forest"):
        self._core = core

    def predict(self, occupancy: np.ndarray, indices: np.ndarray, num_threads: int = 0,
                reference: bool = False, position_reference=None, num_trees: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Posteriors (N, num_classes) float32 (mean over trees) and argmax labels (N,) uint8
        of the voxels `indices` (N, 3) int32 of `occupancy` (nx, ny, nz) uint8. The inputs are
        read in place; the outputs are new arrays. reference=True runs the slow reference.
        position_reference: the grid's (ix, iy, iz) that position tests measure from
        (_core.position_reference of the carving); a model with position tests needs it.
        num_trees: the mean over the first num_trees trees only (0: every tree)."""
        return self._core.predict(occupancy, indices, num_threads=num_threads, reference=reference,
                                  position_reference=position_reference, num_trees=num_trees)

    def predict_carved(self, carved: "_core.CarveResult", indices: np.ndarray | None = None,
                       num_threads: int = 0, block_vox=(1, 1, 1), num_trees: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """predict on a carving: its voxels (or `indices` of its grid), with its position
        reference when the model tests positions. block_vox (with every voxel only): one
        voxel of each block of that many voxels is classified and the block's voxels take
        its posteriors, as the pipeline does (PipelineConfig.classify_block_vox)."""
        ref = _core.position_reference(carved) if self.uses_position else None
        if tuple(block_vox) != (1, 1, 1):
            if indices is not None:
                raise ValueError("predict_carved: block_vox classifies every voxel of the carving, not given indices")
            representatives, block_of = _core.group_into_blocks(carved, list(block_vox))
            posteriors, labels = self.predict(carved.occupancy, representatives, num_threads=num_threads,
                                              position_reference=ref, num_trees=num_trees)
            return posteriors[block_of], labels[block_of]
        return self.predict(carved.occupancy, carved.indices if indices is None else indices,
                            num_threads=num_threads, position_reference=ref, num_trees=num_trees)

    @property
    def uses_position(self) -> bool:
        """Whether the model has position tests (then predict needs position_reference)."""
        return self._core.uses_position

    def save(self, path: str | os.PathLike) -> None:
        self._core.save(os.fspath(path))

    def to_bytes(self) -> bytes:
        return self._core.to_bytes()

    @property
    def num_trees(self) -> int:
        return self._core.num_trees

    @property
    def num_classes(self) -> int:
        return self._core.num_classes

    @property
    def config(self) -> ForestConfig:
        return ForestConfig.from_json(self._core.training_config_json)

    @property
    def provenance(self) -> dict:
        """A copy: change it through update_provenance."""
        return json.loads(self._core.provenance_json)

    def update_provenance(self, updates: dict, remove: tuple = ()) -> None:
        """Sets these provenance keys (and drops those in `remove`): what the pipeline reads
        from a model (pipeline/model_settings.h) changes with them."""
        p = self.provenance
        for k in remove:
            p.pop(k, None)
        p.update(updates)
        self._core.provenance_json = json.dumps(p, sort_keys=True)

    @property
    def metadata(self) -> dict[str, Any]:
        c = self._core
        return {
            "feature_kind": c.feature_kind,
            "num_trees": c.num_trees,
            "num_classes": c.num_classes,
            "window_vox": c.window_vox,
            "voxel_size_m": c.voxel_size_m,
            "max_depth": c.max_depth,
            "num_nodes": c.num_nodes,
            "num_leaves": c.num_leaves,
            "training_config": json.loads(c.training_config_json),
            "provenance": json.loads(c.provenance_json),
            "part_table": json.loads(c.part_table_json),
        }

    def __repr__(self) -> str:
        return (f"ForestModel({self.num_trees} trees, depth {self._core.max_depth}, "
                f"{self._core.num_nodes} nodes, window {self._core.window_vox} vox)")


def load_forest(path: str | os.PathLike, check_parts: bool = True) -> ForestModel:
    """Loads a model file. RuntimeError if it cannot be read; ValueError if it is not a
    valid model (foreign, truncated, corrupted) or, with check_parts, if it was trained on
    another body-part table than this build's."""
    model = ForestModel(_core.Forest.load(os.fspath(path)))
    if check_parts:
        _check_part_table(model, os.fspath(path))
    return model


def forest_from_bytes(data: bytes, check_parts: bool = True) -> ForestModel:
    model = ForestModel(_core.Forest.from_bytes(data))
    if check_parts:
        _check_part_table(model, "model bytes")
    return model


def _check_part_table(model: ForestModel, where: str) -> None:
    if json.loads(model._core.part_table_json) != json.loads(_core.body_tables_json()):
        raise ValueError(f"{where}: the model was trained on another body-part table than this build's")

