"""Learnt per-joint corrections from the mean-shift mode to the joint (voxel method).

Mean shift finds the densest place of a part, and for the end joints that is not the joint:
the wrist part holds the whole hand, which reaches 15-20 cm beyond the wrist, and the foot
part the whole foot, ahead of the ankle. Shotton et al. push their modes back by a learnt
depth offset for the same reason; here, in the turned frame of the canonical heading, each
joint gets a constant offset, a pull towards its parent joint (the wrist's mode lies out
along the hand, which points away from the elbow; the head's parent is the neck, midway
between the shoulders: its mode lies at the skull's centre, above the joint along the neck,
which a constant alone follows only on an upright body) and one towards its child joint:

    joint = mode + constant_m + pull_m @ unit(mode[parent] - mode)
                 + child_pull_m @ unit(mode[child] - mode)

The two pulls together move a middle joint across its bend: an elbow's or knee's part holds
the ends of both bones, so on a bent limb its mode lies inside the angle, towards both
neighbours, by more the more the limb bends, and not at all on a straight one (on unseen
motion a bent elbow's mode sat ~3.5 cm inside the bend, a straight one's on the joint).
The pulls are 3 x 3 matrices, not lengths: how far and which way a mode lies off its joint
depends on where the limb points in the body's frame (a shoulder's mode with the arm hanging
beside the trunk lies elsewhere than with the arm raised or reaching forward). A pull of a
number (models before session 29) is that number times the identity.

fitted by least squares on frames with true joints (truth minus mode: held-out frames of the
training motions, training/held_out_offsets.py, or the training frames), on those where the mode
lies within INLIER_M of the truth (a mode on the wrong limb says nothing about the offset),
and kept for a joint only where it lowers the median error on those frames. The wrists and
hips gain most: a wrist mode lies on the forearm, a hip mode on the surface of the pelvis.

The offsets travel in the model's provenance JSON (key "joint_offsets"), as the depth-pixel
baseline's do; the one-call pipeline applies the same arithmetic (skeleton_pipeline.cc)."""

from __future__ import annotations

import numpy as np

from voxmocap import _core
from voxmocap.skeleton import JOINT_NAMES

PROVENANCE_KEY = "joint_offsets"
MEAN_SHIFT_KEY = "mean_shift"  # the mean-shift settings the offsets were fitted with
# Wide enough for the matrices' spread of directions, narrow enough to leave out most modes
# on the wrong limb (0.15 -> 0.25: validation draw 48.3 -> 48.0 mm; docs/decisions.md).
INLIER_M = 0.25
# The fused method's final mean-shift window. The engine's default (6 cm) finds the densest
# spot of a part's cloud, which on a noisy forest is often a stray clump; a 15 cm window
# averages the part. Chosen on a validation set of unseen sequences and confirmed on the
# demo's held-out set (docs/decisions.md).
FUSED_TARGET_RADIUS_M = 0.15

_MS_FIELDS = ("start_radius_m", "target_radius_m", "shrink", "min_density_ratio", "max_iterations",
              "tolerance_m", "min_weight", "min_support", "coarse_cell_m", "coarse_min_radius_m")


def _config_from_dict(config, fields: tuple, d: dict):
    """`config` with the fields of d that it knows set (others ignored), validated
    (ValueError for a bad value)."""
    for k, v in d.items():
        if k in fields:
            setattr(config, k, v)
    config.validate()
    return config


def mean_shift_to_dict(c: "_core.MeanShiftConfig") -> dict:
    return {k: getattr(c, k) for k in _MS_FIELDS}


def mean_shift_from_dict(d: dict) -> "_core.MeanShiftConfig":
    """A config from a dict of its fields (others ignored); ValueError for a bad value."""
    return _config_from_dict(_core.MeanShiftConfig(), _MS_FIELDS, d)


# The limb repairs (joints/limb_repair.h) that the offsets were fitted after: capture applies
# the same ones.
LIMB_REPAIR_KEY = "limb_pairs"
_LP_FIELDS = ("enabled", "min_separation_m", "suppression_radius_m", "min_second_share", "feet_follow_knees",
              "elbow_reach_m", "wrist_reach_m", "min_forearm_m", "forearm_end_min_weight", "forearm_end_quantile")


def limb_repair_to_dict(c: "_core.LimbRepairConfig") -> dict:
    return {k: getattr(c, k) for k in _LP_FIELDS}


def limb_repair_from_dict(d: dict) -> "_core.LimbRepairConfig":
    """A config from a dict of its fields (missing ones: the engine's default; others
    ignored); ValueError for a bad value."""
    return _config_from_dict(_core.LimbRepairConfig(), _LP_FIELDS, d)


def limb_repair_of_model(model) -> "_core.LimbRepairConfig":
    """The limb repairs a model's offsets were fitted after (its provenance), or the engine's
    default for models from before they were recorded (read by pipeline/model_settings.h)."""
    return _core.pipeline_config_of_model(model.to_bytes()).limb_repair


def fused_mean_shift() -> "_core.MeanShiftConfig":
    """The mean shift that training fits the offsets with, and capture then uses."""
    c = _core.MeanShiftConfig()
    c.target_radius_m = FUSED_TARGET_RADIUS_M
    return c


def mean_shift_of_model(model) -> "_core.MeanShiftConfig":
    """The mean shift a model's offsets were fitted with (its provenance), or the engine's
    default for models from before it was recorded (read by pipeline/model_settings.h)."""
    return _core.pipeline_config_of_model(model.to_bytes()).mean_shift


# The joint each end or middle joint is pulled towards (the engine's table, kJointParent),
# and the one below each root or middle joint (its child: the limbs are chains).
PARENT_INDEX = np.array(_core.JOINT_PARENTS)
CHILD_INDEX = np.array([next((c for c, p in enumerate(PARENT_INDEX) if p == j), -1) for j in range(len(PARENT_INDEX))])


def _direction_to(modes: np.ndarray, j: int, k: int) -> np.ndarray | None:
    if k < 0 or not np.isfinite(modes[k]).all():
        return None
    d = modes[k] - modes[j]
    n = float(np.linalg.norm(d))
    return d / n if n > 1e-9 else None


HEAD, SHOULDERS = JOINT_NAMES.index("head"), (JOINT_NAMES.index("l_shoulder"), JOINT_NAMES.index("r_shoulder"))


def _direction_to_parent(modes: np.ndarray, j: int) -> np.ndarray | None:
    if j == HEAD:  # the neck, between the shoulders (skeleton_pipeline.cc's ParentPullTarget says why)
        neck = 0.5 * (modes[SHOULDERS[0]] + modes[SHOULDERS[1]])
        if not np.isfinite(neck).all():
            return None
        d = neck - modes[j]
        n = float(np.linalg.norm(d))
        return d / n if n > 1e-9 else None
    return _direction_to(modes, j, PARENT_INDEX[j])


def _direction_to_child(modes: np.ndarray, j: int) -> np.ndarray | None:
    return _direction_to(modes, j, CHILD_INDEX[j])


def pull_matrix(pull) -> np.ndarray:
    """A pull as a 3 x 3 matrix: a number is that many metres along the direction."""
    a = np.asarray(pull, dtype=np.float64)
    if a.shape == ():
        return np.diag(np.full(3, float(a)))
    if a.shape != (3, 3):
        raise ValueError(f"a pull is a number or 3 rows of 3 numbers, got {pull!r}")
    return a


def apply_joint_offsets(modes_m: np.ndarray, offsets: dict | None) -> np.ndarray:
    """Corrected joints (13, 3) of mean-shift modes (13, 3) in the turned frame; every pull
    is computed from the uncorrected modes. Missing joints (NaN) stay missing."""
    out = np.array(modes_m, dtype=np.float64, copy=True)
    if not offsets:
        return out
    for j, name in enumerate(JOINT_NAMES):
        o = offsets.get(name)
        if o is None or not np.isfinite(modes_m[j]).all():
            continue
        out[j] += np.asarray(o["constant_m"], dtype=np.float64)
        for u, pull in ((_direction_to_parent(modes_m, j), o["pull_m"]),
                        (_direction_to_child(modes_m, j), o.get("child_pull_m", 0.0))):
            if u is not None:
                out[j] += pull_matrix(pull) @ u
    return out


def _rounded(a: np.ndarray) -> list:
    return np.round(a, 5).tolist()


def fit_joint_offsets(modes: np.ndarray, truths: np.ndarray) -> dict:
    """The offsets of each joint from (F, 13, 3) modes and truths in the turned frame: only
    the joints where the fit lowers the median error (see the module docstring)."""
    offsets = {}
    eye = np.eye(3)
    for j, name in enumerate(JOINT_NAMES):
        rows, targets, before = [], [], []
        for m, t in zip(modes, truths):
            if not (np.isfinite(m[j]).all() and np.isfinite(t[j]).all()):
                continue
            r = t[j] - m[j]
            if np.linalg.norm(r) > INLIER_M:
                continue
            up, uc = _direction_to_parent(m, j), _direction_to_child(m, j)
            # Unknowns: the constant (3), then each pull's matrix row by row (9 + 9).
            rows.append(np.hstack([eye] + [np.kron(eye, (u if u is not None else np.zeros(3))[None]) for u in (up, uc)]))
            targets.append(r)
            before.append(float(np.linalg.norm(r)))
        if len(rows) < 20:
            continue
        a, b = np.vstack(rows), np.concatenate(targets)
        # A little ridge on the pulls: for a foot the pull (towards the knee, nearly vertical)
        # and the constant's z are close to collinear, and so are a straight limb's two pulls.
        ridge = np.r_[np.zeros(3), np.full(18, 1e-3 * len(rows))]
        x = np.linalg.solve(a.T @ a + np.diag(ridge), a.T @ b)
        after = np.linalg.norm((b - a @ x).reshape(-1, 3), axis=1)
        if np.median(after) < np.median(before):
            offsets[name] = {"constant_m": _rounded(x[:3]), "pull_m": _rounded(x[3:12].reshape(3, 3))}
            if CHILD_INDEX[j] >= 0:
                offsets[name]["child_pull_m"] = _rounded(x[12:21].reshape(3, 3))
    return offsets


def modes_of_frames(model, frames, mean_shift: _core.MeanShiftConfig | None = None,
                    max_frames: int = 200, limb_repair: _core.LimbRepairConfig | None = None
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Mean-shift modes and truths (F, 13, 3) of up to max_frames labelled frames (evenly
    spread), in the frames' own (turned) grids, with the knees and feet repaired as capture
    repairs them (limb_repair: the engine's default)."""
    config = mean_shift or _core.MeanShiftConfig()
    limb_repair = limb_repair or _core.LimbRepairConfig()
    pick = np.unique(np.linspace(0, len(frames) - 1, min(max_frames, len(frames))).astype(int)) if frames else []
    modes, truths = [], []
    for i in pick:
        f = frames[i]
        posteriors, _ = model.predict_carved(f.carved)
        modes.append(_core.estimate_joints(f.carved.centres_m, posteriors, config, limb_repair)["positions_m"])
        truths.append(f.joints_m)
    return np.array(modes).reshape(-1, len(JOINT_NAMES), 3), np.array(truths).reshape(-1, len(JOINT_NAMES), 3)


def offset_arrays(offsets: dict | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The offsets as the one-call pipeline takes them: constants (13, 3), pulls (13, 3, 3)
    and child pulls (13, 3, 3), zero for a joint without a correction (and a child pull for an
    entry without one). ValueError for an unknown joint or a bad entry."""
    n = len(JOINT_NAMES)
    constant, pull, child_pull = np.zeros((n, 3)), np.zeros((n, 3, 3)), np.zeros((n, 3, 3))
    for name, o in (offsets or {}).items():
        if name not in JOINT_NAMES:
            raise ValueError(f"joint offsets: unknown joint {name!r}")
        j = JOINT_NAMES.index(name)
        try:
            constant[j] = np.asarray(o["constant_m"], dtype=np.float64).reshape(3)
            pull[j] = pull_matrix(o["pull_m"])
            child_pull[j] = pull_matrix(o.get("child_pull_m", 0.0))
        except (AttributeError, KeyError, TypeError, ValueError) as e:
            raise ValueError(f"joint offsets of {name!r}: expected constant_m (3 numbers), pull_m and "
                             f"optionally child_pull_m (each a number or 3 rows of 3), got {o!r}") from e
    if not (np.isfinite(constant).all() and np.isfinite(pull).all() and np.isfinite(child_pull).all()):
        raise ValueError("joint offsets must be finite")
    return constant, pull, child_pull
