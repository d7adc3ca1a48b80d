"""Skeletons from frame sets: reconstruction, the forest over every voxel, mean shift.

The offline path of the pipeline, run as one C++ call (_core.SkeletonPipeline, GIL
released); the per-stage times it returns are what a live capture would spend."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from voxmocap import _core
from voxmocap.io.model_file import ForestModel
from voxmocap.skeleton import JOINT_NAMES
from voxmocap.tracking.confidence_calibration import PROVENANCE_KEY as CALIBRATION_KEY, apply_confidence_calibration
from voxmocap.tracking.heading import FOREST_SIGN, turn_by_forest
from voxmocap.tracking.joint_corrections import PROVENANCE_KEY as OFFSETS_KEY, apply_joint_offsets
from voxmocap.tracking.reconstruction import ReconstructionConfig, canonical, from_turned, reconstruct


@dataclass
class Skeleton:
    person_id: int
    joints_m: np.ndarray      # (13, 3), NaN where missing
    found: np.ndarray         # (13,) bool
    confidence: np.ndarray    # (13,) share of the joint's weight in the final window
    num_voxels: int
    carved: _core.CarveResult | None = None   # the grid the forest saw (turned, when canonical)
    posteriors: np.ndarray | None = None
    yaw_rad: float = 0.0                     # the turn from the world to that grid
    pivot_m: np.ndarray | None = None


@dataclass
class FrameSetSkeletons:
    skeletons: list[Skeleton]
    timings_ms: dict
    # Each person's heading and the evidence for its half turn, (yaw_rad, pivot_m, evidence):
    # what process takes as `earlier` for the next frame set of the same capture.
    headings: list = field(default_factory=list)


# A frame set follows the headings of the one before only when it comes at most
# FOLLOW_MAX_GAP_US after it: the live executable's rule (pipeline/skeleton_pipeline.h).
FOLLOW_MAX_GAP_US = int(_core.FOLLOW_MAX_GAP_US)


def follows(previous_us: int | None, timestamp_us: int) -> bool:
    """Whether a frame set at timestamp_us follows the headings of one at previous_us."""
    return bool(_core.follows_earlier(previous_us, int(timestamp_us)))


_LEGS = [JOINT_NAMES.index(n) for n in ("r_knee", "r_foot", "l_knee", "l_foot")]
_LEGS_TRADED = [JOINT_NAMES.index(n) for n in ("l_knee", "l_foot", "r_knee", "r_foot")]


def follow_earlier_legs(earlier: list[Skeleton], skeletons: list[Skeleton],
                        config: _core.LegContinuityConfig | None = None) -> list[bool]:
    """Each skeleton's knees and feet traded, in place, where they follow a skeleton of the
    frame set before better so (joints/leg_continuity.h, the rule live capture applies);
    which were traded."""
    traded = _core.follow_earlier_legs([s.joints_m for s in earlier], [s.joints_m for s in skeletons],
                                       config or _core.LegContinuityConfig())
    for s, t in zip(skeletons, traded):
        if t:
            for field_name in ("joints_m", "found", "confidence"):
                values = np.array(getattr(s, field_name), copy=True)
                values[_LEGS] = values[_LEGS_TRADED]
                setattr(s, field_name, values)
    return traded


class SkeletonTracker:
    """The fused method: everything needed to turn a frame set into skeletons. The settings
    are read once, here: the engine keeps its own copy of the rig, backgrounds and model."""

    def __init__(self, rig: _core.Rig, backgrounds: list[np.ndarray], model: ForestModel,
                 reconstruction: ReconstructionConfig | None = None,
                 mean_shift: _core.MeanShiftConfig | None = None, keep_voxels: bool = False,
                 limb_repair: _core.LimbRepairConfig | None = None):
        if abs(model.config.voxel_size_m - (reconstruction or ReconstructionConfig()).voxel_size_m) > 1e-9:
            raise ValueError("the model was trained on another voxel size than the reconstruction's")
        self.rig = rig
        self.backgrounds = backgrounds
        self.model = model
        self.reconstruction = reconstruction or ReconstructionConfig(voxel_size_m=model.config.voxel_size_m)
        model_bytes = model.to_bytes()
        # The settings the model carries (pipeline/model_settings.h reads them, for live
        # capture too): its joint corrections were fitted with its mean shift and limb
        # repairs, so those are the defaults; a caller may override them.
        settings = _core.pipeline_config_of_model(model_bytes)
        self.mean_shift = mean_shift or settings.mean_shift
        # LimbRepairConfig(enabled=False) leaves the modes as mean shift found them.
        self.limb_repair = limb_repair or settings.limb_repair
        self.limb_repair.validate()
        self.keep_voxels = keep_voxels
        self.canonical_heading = settings.canonical_heading
        self.heading_sign = settings.heading_sign
        # The corrections as process_by_stages applies them (the one-call pipeline has its arrays).
        self.joint_offsets = model.provenance.get(OFFSETS_KEY) if self.canonical_heading else None
        self.confidence_calibration = model.provenance.get(CALIBRATION_KEY)
        self._settings = settings
        self._pipeline = _core.SkeletonPipeline(rig, list(backgrounds), model_bytes, self._pipeline_config())

    def _pipeline_config(self) -> _core.PipelineConfig:
        c = self._settings
        c.segment = self.reconstruction.segment
        c.carve = self.reconstruction.carve
        c.voxel_size_m = self.reconstruction.voxel_size_m
        c.padding_m = self.reconstruction.padding_m
        c.mean_shift = self.mean_shift
        c.limb_repair = self.limb_repair
        c.keep_voxels = self.keep_voxels
        return c

    def process(self, depths: list[np.ndarray], earlier: FrameSetSkeletons | list | None = None) -> FrameSetSkeletons:
        """Skeletons of one frame set (a (H, W) uint16 depth image a sensor). earlier: the
        frame set before in the same capture (its FrameSetSkeletons, when follows() says so):
        each person's half turn follows its headings, and each person's legs its skeletons
        (PipelineConfig.leg_continuity), as live capture does; a list of headings alone
        (FrameSetSkeletons.headings) is followed for the half turns only; None decides afresh.
        ValueError for a wrong number of images or a wrong size; nobody in view gives no
        skeletons."""
        headings = earlier.headings if isinstance(earlier, FrameSetSkeletons) else earlier
        result = self._pipeline.process(list(depths), headings)
        skeletons = [Skeleton(s.person_id, s.joints_m, s.found, s.confidence, s.num_voxels, s.carved, s.posteriors,
                              s.yaw_rad, np.asarray(s.pivot_m)) for s in result.skeletons]
        if isinstance(earlier, FrameSetSkeletons):
            follow_earlier_legs(earlier.skeletons, skeletons, self._settings.leg_continuity)
        return FrameSetSkeletons(skeletons, result.timings_ms, result.headings())

    def _in_enough_views(self, positions_m: np.ndarray, found: np.ndarray) -> np.ndarray:
        """The found joints less those too few sensors have in view (PipelineConfig.min_joint_views)."""
        needed = min(self._settings.min_joint_views, len(self.rig) - 1)
        if needed <= 0:
            return found
        return np.array([f and self.rig.sensors_with_in_view(p) >= needed for f, p in zip(found, positions_m)])

    def process_by_stages(self, depths: list[np.ndarray]) -> FrameSetSkeletons:
        """The same skeletons composed from the Python-visible stages, one crossing a stage
        (what process did before the one-call pipeline): the reference that tests and
        tools/bench_pipeline.py compare it with, for a frame set decided afresh (process
        without `earlier`). Slower; total is the sum of the stages."""
        rec = reconstruct(self.rig, self.backgrounds, depths, self.reconstruction)
        timings = dict(rec.timings_ms, turn=0.0, classify=0.0, joints=0.0)
        skeletons = []
        c = self._settings
        for p in rec.persons:
            if p.carved.num_occupied < c.min_person_voxels:
                continue  # too little of a body to report (PipelineConfig.min_person_voxels)
            t0 = time.perf_counter()
            carved, yaw, pivot = p.carved, 0.0, np.zeros(2)
            if self.canonical_heading and self.heading_sign == FOREST_SIGN:
                carved, yaw, pivot, _ = turn_by_forest(carved, self.model, sample_every=c.sign_sample_every,
                                                       refine=c.refine_heading, mean_shift=self.mean_shift,
                                                       refine_passes=c.refine_heading_passes,
                                                       refine_stop_deg=c.refine_heading_stop_deg,
                                                       heading_trees=c.heading_trees, axes=c.heading_axes,
                                                       axes_sample_every=c.heading_axes_sample_every)
            elif self.canonical_heading:
                turned = canonical(carved)
                carved, yaw, pivot = turned.carved, turned.yaw_rad, turned.pivot_m
            t1 = time.perf_counter()
            block = tuple(self._settings.classify_block_vox)
            if block != (1, 1, 1) and self._settings.joints_from_blocks:
                # Mean shift on the blocks, as the pipeline: one cell a block, weighing its voxels.
                representatives, block_of = _core.group_into_blocks(carved, list(block))
                rows, _ = self.model.predict_carved(carved, indices=representatives)
                posteriors = rows[block_of] if self.keep_voxels else None
                t2 = time.perf_counter()
                cells_m, cell_voxels = _core.block_cells(carved, block_of)
                joints = _core.estimate_joints(cells_m, rows, self.mean_shift, self.limb_repair, cell_voxels)
            else:
                posteriors, _ = self.model.predict_carved(carved, block_vox=block)
                t2 = time.perf_counter()
                joints = _core.estimate_joints(carved.centres_m, posteriors, self.mean_shift, self.limb_repair)
            positions = joints["positions_m"]
            if self.canonical_heading:
                positions = from_turned(apply_joint_offsets(positions, self.joint_offsets), yaw, pivot)
            t3 = time.perf_counter()
            for stage, dt in (("turn", t1 - t0), ("classify", t2 - t1), ("joints", t3 - t2)):
                timings[stage] += 1e3 * dt
            found = self._in_enough_views(positions, np.array(joints["found"], dtype=bool))
            dropped = found != np.asarray(joints["found"], dtype=bool)  # as the pipeline: nothing of them kept
            positions = np.where(found[:, None], positions, np.nan)
            raw = np.where(dropped, 0.0, joints["confidence"])
            confidence = np.where(found, apply_confidence_calibration(raw, self.confidence_calibration), raw)
            skeletons.append(Skeleton(p.person.id, positions, found, confidence,
                                      p.carved.num_occupied, carved if self.keep_voxels else None,
                                      posteriors if self.keep_voxels else None, yaw, pivot))
        timings["total"] = sum(timings[k] for k in ("segment", "carve", "turn", "classify", "joints"))
        return FrameSetSkeletons(skeletons, timings)
