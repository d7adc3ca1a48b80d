"""Which way round a carved person is turned before the forest sees it.

The voxel feature is not rotation invariant, so every person is turned about the vertical
until its shoulder axis runs along x (_core.estimate_heading, heading.h). The axis
has no sign: the person may face -y (as training wants) or +y. The geometric cue for the
sign (toes ahead of the shins) is wrong on ~40% of held-out frames, and a forest trained on
both ways round loses most of what the turn buys (mAP@10cm 0.61 against 0.77).

So the sign is decided differently in training and at capture:
- training knows the true joints: it turns by the estimated axis and takes the half turn
  that makes the true left shoulder and hip lie on +x (turn_with_truth);
- capture asks the forest (turn_by_forest): trained only on people facing -y, it is
  confident on the right half turn and confused on the wrong one, so the mean of each
  voxel's largest posterior picks the truth's half turn on nearly every held-out frame.

Models record which rule they were trained with (provenance "heading_sign").
"""

from __future__ import annotations

import math

import numpy as np

from voxmocap import _core
from voxmocap.tracking.reconstruction import to_turned
from voxmocap.skeleton import JOINT_NAMES

HEADING_SIGN_KEY = "heading_sign"
FOREST_SIGN = "forest"   # trained with truth-resolved signs; capture lets the forest pick
FEET_SIGN = "feet"       # trained and captured with the feet cue (models before this rule)

_L_SHOULDER, _R_SHOULDER = JOINT_NAMES.index("l_shoulder"), JOINT_NAMES.index("r_shoulder")
_L_HIP, _R_HIP = JOINT_NAMES.index("l_hip"), JOINT_NAMES.index("r_hip")


def faces_minus_y(joints_m: np.ndarray) -> bool:
    """Whether a skeleton faces -y: its left side (shoulder + hip) on +x of its right."""
    side = (joints_m[_L_SHOULDER] - joints_m[_R_SHOULDER]) + (joints_m[_L_HIP] - joints_m[_R_HIP])
    return bool(side[0] > 0)


def side_axis_yaw(joints_m: np.ndarray) -> float | None:
    """The yaw of a skeleton's right-to-left axis (shoulders and hips together), None when
    those joints are missing: turning by it makes the skeleton face -y."""
    side = (joints_m[_L_SHOULDER] - joints_m[_R_SHOULDER]) + (joints_m[_L_HIP] - joints_m[_R_HIP])
    if not np.isfinite(side[:2]).all() or np.hypot(side[0], side[1]) < 1e-6:
        return None
    return math.atan2(side[1], side[0])


def turn_with_truth(carved: _core.CarveResult, truth_m: np.ndarray):
    """Training: (turned grid, yaw, pivot), turned by the true skeleton's right-to-left axis
    (what capture's refinement measures, see turn_by_forest) about the carving's pivot."""
    yaw, pivot = _core.estimate_heading(carved)
    pivot = np.asarray(pivot, dtype=np.float64)
    true_yaw = side_axis_yaw(truth_m)
    if true_yaw is not None:
        yaw = true_yaw
    elif not faces_minus_y(to_turned(truth_m, yaw, pivot)):
        yaw = math.remainder(yaw + math.pi, 2 * math.pi)
    return _core.turn_to_heading(carved, yaw, pivot), float(yaw), pivot


def sign_score(posteriors: np.ndarray) -> float:
    """How sure the forest is of a turned grid: the mean of each voxel's largest posterior."""
    return float(np.mean(posteriors.max(axis=1), dtype=np.float64)) if len(posteriors) else 0.0


def turn_by_forest(carved: _core.CarveResult, model, sample_every: int | None = None, refine: bool = True,
                   mean_shift: _core.MeanShiftConfig | None = None, refine_passes: int = 2,
                   refine_stop_deg: float = 2.0, heading_trees: int | None = None, axes: int | None = None,
                   axes_sample_every: int | None = None):
    """Capture: (turned grid, yaw, pivot, scores), as the one-call pipeline turns
    (SkeletonPipeline::TurnByForest, the reference for it).

    1. The half turn of the estimated shoulder axis the forest is surer of, each scored on
       every sample_every-th voxel (None: the pipeline's default,
       PipelineConfig.sign_sample_every). The score is a mean over ~100k voxels: a 24th of
       them decides as well as all of them, and their shoulders and hips (step 2) still
       turn as well as an 8th of them did; a 32nd of them turns worse on unseen motion
       (docs/decisions.md).
    2. With refine, the axis itself is corrected: the carving's axis is off by a median 18
       degrees (arms in the shoulder band), enough to swing a foot of a long stride across
       to the other side of the body; the forest's shoulders and hips on those sampled
       voxels give the right-to-left axis that training turned by (turn_with_truth).
    3. A trunk twisted against the hips (salsa) needs more than one correction: the forest's
       shoulders and hips move as the turn comes nearer the one it was trained on. Up to
       refine_passes corrections, each measured on the grid turned by the last; after the
       first, one under refine_stop_deg ends them unapplied.
    Every prediction walks the model's first heading_trees trees (0: all; None: the
    pipeline's default, PipelineConfig.heading_trees): on so few voxels
    the walk costs what the tree nodes it visits cost, and two of the demo's three trees turn
    as well as three (docs/decisions.md).

    With axes > 1 (None: PipelineConfig.heading_axes, which the pipeline uses for a frame
    set decided afresh; likewise axes_sample_every), step 1
    scores both half turns of `axes` axes spread evenly over a half turn from the estimated
    one, on every axes_sample_every-th voxel, and keeps the best: when the arms reach across
    the shoulder band or the trunk twists, the band's axis is far off and neither of its half
    turns is near the truth."""
    if sample_every is None:
        sample_every = _core.PipelineConfig().sign_sample_every
    if sample_every < 1:
        raise ValueError(f"turn_by_forest: sample_every must be >= 1, got {sample_every}")
    if refine_passes < 1:
        raise ValueError(f"turn_by_forest: refine_passes must be >= 1, got {refine_passes}")
    if heading_trees is None:
        heading_trees = _core.PipelineConfig().heading_trees
    if heading_trees < 0:
        raise ValueError(f"turn_by_forest: heading_trees must be >= 0 (0: every tree), got {heading_trees}")
    if axes is None:
        axes = _core.PipelineConfig().heading_axes
    if axes_sample_every is None:
        axes_sample_every = _core.PipelineConfig().heading_axes_sample_every
    if not 1 <= axes <= 32 or axes_sample_every < 1:
        raise ValueError(f"turn_by_forest: axes must be in [1, 32] and axes_sample_every >= 1, got {axes}, "
                         f"{axes_sample_every}")
    yaw, pivot = _core.estimate_heading(carved)
    # About a pivot on the half-voxel lattice the second candidate is the first mirrored.
    pivot = np.asarray(_core.pivot_on_half_voxels(pivot, carved.grid.voxel_size_m), dtype=np.float64)

    def sampled(turned, every):
        sample = np.ascontiguousarray(turned.indices[::every])
        if not len(sample):
            return sample, np.zeros((0, _core.NUM_PARTS), np.float32)
        return sample, model.predict_carved(turned, sample, num_trees=heading_trees)[0]

    score_every = axes_sample_every if axes > 1 else sample_every
    best = None
    scores = []
    for a in range(axes):
        axis_yaw = math.remainder(yaw + a * math.pi / axes, 2 * math.pi)
        first = _core.turn_to_heading(carved, axis_yaw, pivot)
        pair = []
        for candidate, turned in ((axis_yaw, first), (math.remainder(axis_yaw + math.pi, 2 * math.pi), None)):
            if turned is None:
                turned = _core.half_turn(first, pivot)
            sample, posteriors = sampled(turned, score_every)
            pair.append({"turned": turned, "yaw": candidate, "score": sign_score(posteriors), "sample": sample,
                         "posteriors": posteriors})
        chosen = pair[1] if pair[1]["score"] > pair[0]["score"] else pair[0]
        scores += [pair[0]["score"], pair[1]["score"]]
        if best is None or chosen["score"] > best["score"]:
            best = chosen
    turned, yaw, sample, posteriors = best["turned"], best["yaw"], best["sample"], best["posteriors"]
    if not refine:
        return turned, yaw, pivot, scores
    if score_every != sample_every:
        sample, posteriors = sampled(turned, sample_every)
    for p in range(refine_passes):
        if not len(sample):
            break
        centres = np.ascontiguousarray(turned.centres_m[::sample_every])
        joints = _core.estimate_joints(centres, posteriors, mean_shift or _core.MeanShiftConfig())
        correction = side_axis_yaw(joints["positions_m"])
        if correction is None or abs(correction) >= math.pi / 2:
            break
        if p > 0 and abs(correction) < math.radians(refine_stop_deg):
            break
        yaw = math.remainder(yaw + correction, 2 * math.pi)
        turned = _core.turn_to_heading(carved, yaw, pivot)
        if p + 1 < refine_passes:
            sample, posteriors = sampled(turned, sample_every)
    return turned, yaw, pivot, scores
