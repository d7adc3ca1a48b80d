"""Retargeting of any loaded motion (BVH, DeepMimic) onto the anny body's ``cmu_mb`` rig.

How it works (per frame, vectorised over frames, one step per anny bone):

1. The motion is resampled (slerp of local rotations, linear translations) to ``fps``.
2. Its naming is recognised (:data:`NAMINGS`: CMU MotionBuilder, DAZ/Poser, HumanIK
   ``Character1_*``, DeepMimic humanoid3d, the 19-joint CMU skeleton; any other humanoid is
   mapped by structure, names and rest pose, with a user's bone map over that:
   :func:`auto_naming`, :mod:`voxmocap.studio.skeleton_map`) and each of anny's 31
   bones gets a source: a segment (start joint -> end joint) whose world direction the
   bone must take, plus the source joint whose rotation gives the bone's twist; or, for
   bones without a reliable segment (feet, toes, fingers, some heads and collars), it
   *follows*: it keeps the source joint's rotation relative to its parent.
3. The file's axes are found from its rest pose (up = ankles to head, snapped to the
   nearest axis; left = right hip to left hip) and turned into the world's (Z up, the body
   facing -Y with its left at +X, as anny's rest is); lengths are scaled by the ratio of
   the body's leg length to the source's (units need not be known; they are detected from
   the leg length, for information).
4. Each direction bone's world rotation is ``A = C(f) G(f) S``: ``S`` turns anny's rest bone
   direction onto the source's rest direction (the rest poses differ: A pose, T pose, arms
   down), ``G(f)`` is the source joint's world rotation since its rest, ``C(f)`` the swing that
   removes what is left between the bone and the source segment's direction (it is the
   identity when the segment is one source bone). The pelvis takes the source root's
   rotation. The bone's orientation for anny is ``A R_rest``,
   its head follows its parent (anny's ``"world-orient"`` pose parameterisation).
5. The root is put where the source's hip-joint midpoint is (scaled; as the root carries
   it, so hip joints that rotate of their own do not move it); then optionally a yaw
   about Z, the trajectory centred on ``center_xy`` and the clip lifted so that its lowest
   skin vertex over the clip touches z = 0.

Bone directions then match the source's to round-off for every direction bone (see
:func:`bone_direction_errors`); bone *lengths* are the body's own.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from voxmocap.io.bvh import Motion, matrix_to_quaternion, quaternion_to_matrix, read_bvh
from voxmocap.io.deepmimic import read_deepmimic
from voxmocap.studio.skeleton_map import SkeletonMapError, map_skeleton

__all__ = [
    "ANNY_BONES", "NAMINGS", "BoneSource", "AnnyBody", "Retargeted", "RetargetError",
    "load_motion", "detect_naming", "bone_sources", "resample", "retarget", "pose_anny",
    "bone_direction_errors", "axes_from_rest", "detect_units", "load_anny_model", "auto_naming",
    "mix_upper_body",
]

ANNY_BONES: tuple[str, ...] = (
    "Hips", "LHipJoint", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase", "LowerBack",
    "Spine", "Spine1", "LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand", "LThumb",
    "LeftFingerBase", "LeftHandFinger1", "Neck", "Neck1", "Head", "RightShoulder", "RightArm",
    "RightForeArm", "RightHand", "RThumb", "RightFingerBase", "RightHandFinger1", "RHipJoint",
    "RightUpLeg", "RightLeg", "RightFoot", "RightToeBase")


class RetargetError(ValueError):
    """A motion that cannot be retargeted (unknown naming, missing joints...)."""


@dataclasses.dataclass(frozen=True)
class BoneSource:
    """Where one anny bone takes its motion from (source joint names).

    ``start``/``end``: the segment whose direction the bone takes (None: the bone follows);
    ``twist``: the source joint whose rotation the bone takes (follow) or whose twist it
    takes (direction bones); None: rigid with its parent bone."""

    start: str | None = None
    end: str | None = None
    twist: str | None = None

    @property
    def is_direction(self) -> bool:
        return self.start is not None


def _d(start, end, twist=None):
    return BoneSource(start, end, start if twist is None else twist)


def _f(twist=None):
    return BoneSource(None, None, twist)


def _sided(table: Mapping[str, BoneSource], mirror) -> dict[str, BoneSource]:
    """Adds the right side from a table of the left side and the middle."""
    out = dict(table)
    for bone, src in table.items():
        rbone = _ANNY_MIRROR.get(bone)
        if rbone is None:
            continue
        out[rbone] = BoneSource(*(None if n is None else mirror(n) for n in
                                  (src.start, src.end, src.twist)))
    return out


_ANNY_MIRROR = {
    "LHipJoint": "RHipJoint", "LeftUpLeg": "RightUpLeg", "LeftLeg": "RightLeg",
    "LeftFoot": "RightFoot", "LeftToeBase": "RightToeBase", "LeftShoulder": "RightShoulder",
    "LeftArm": "RightArm", "LeftForeArm": "RightForeArm", "LeftHand": "RightHand",
    "LThumb": "RThumb", "LeftFingerBase": "RightFingerBase",
    "LeftHandFinger1": "RightHandFinger1"}


def _lr(name: str) -> str:
    for a, b in (("Left", "Right"), ("LHip", "RHip"), ("LThumb", "RThumb")):
        if a in name:
            return name.replace(a, b)
    return name


# Landmarks per naming: hip joints (pelvis side, root placement), legs for the scale (hip,
# knee, ankle each side), head for the up axis.
@dataclasses.dataclass(frozen=True)
class Naming:
    name: str
    bones: dict[str, BoneSource]
    lhip: str
    rhip: str
    lknee: str
    rknee: str
    lankle: str
    rankle: str
    spine: str
    head: str
    required: tuple[str, ...]
    # The joint whose rotation turns anny's pelvis; None: the hips' topmost ancestor.
    root: str | None = None


def _cmu_mb() -> Naming:
    t = {
        "LHipJoint": _d("LHipJoint", "LeftUpLeg"),
        "LeftUpLeg": _d("LeftUpLeg", "LeftLeg"),
        "LeftLeg": _d("LeftLeg", "LeftFoot"),
        "LeftFoot": _f("LeftFoot"), "LeftToeBase": _f("LeftToeBase"),
        "LowerBack": _d("LowerBack", "Spine"), "Spine": _d("Spine", "Spine1"),
        "Spine1": _d("Spine1", "Neck"),
        "Neck": _d("Neck", "Neck1"), "Neck1": _d("Neck1", "Head"), "Head": _d("Head", "Head_End"),
        "LeftShoulder": _d("LeftShoulder", "LeftArm"), "LeftArm": _d("LeftArm", "LeftForeArm"),
        "LeftForeArm": _d("LeftForeArm", "LeftHand"), "LeftHand": _d("LeftHand", "LeftFingerBase"),
        "LThumb": _f("LThumb"), "LeftFingerBase": _f("LeftFingerBase"),
        "LeftHandFinger1": _f("LeftHandIndex1"),
    }
    return Naming("cmu_mb", _sided(t, _lr), "LeftUpLeg", "RightUpLeg", "LeftLeg", "RightLeg",
                  "LeftFoot", "RightFoot", "Spine", "Head",
                  ("Hips", "LHipJoint", "LeftUpLeg", "LowerBack", "Spine1", "Neck1", "LeftForeArm"))


def _daz() -> Naming:
    def mirror(n):
        return "r" + n[1:] if n[:1] == "l" and n[1:2].isupper() else n
    t = {
        "LHipJoint": _d("hip", "lThigh"), "LeftUpLeg": _d("lThigh", "lShin"),
        "LeftLeg": _d("lShin", "lFoot"), "LeftFoot": _f("lFoot"), "LeftToeBase": _f(None),
        "LowerBack": _d("hip", "abdomen"), "Spine": _d("abdomen", "chest"),
        "Spine1": _d("chest", "neck"), "Neck": _d("neck", "head"), "Neck1": _d("neck", "head"),
        "Head": _f("head"),
        "LeftShoulder": _d("lCollar", "lShldr"), "LeftArm": _d("lShldr", "lForeArm"),
        "LeftForeArm": _d("lForeArm", "lHand"), "LeftHand": _d("lHand", "lMid1"),
        "LThumb": _f("lThumb1"), "LeftFingerBase": _f("lMid1"), "LeftHandFinger1": _f("lMid2"),
    }
    return Naming("daz", _sided(t, mirror), "lThigh", "rThigh", "lShin", "rShin", "lFoot",
                  "rFoot", "abdomen", "head",
                  ("hip", "abdomen", "chest", "lThigh", "rShin", "lForeArm", "rShldr"))


def _humanik(prefix: str = "Character1_") -> Naming:
    p = prefix
    t = {
        "LHipJoint": _d(p + "Hips", p + "LeftUpLeg"), "LeftUpLeg": _d(p + "LeftUpLeg", p + "LeftLeg"),
        "LeftLeg": _d(p + "LeftLeg", p + "LeftFoot"), "LeftFoot": _f(p + "LeftFoot"),
        "LeftToeBase": _f(p + "LeftToeBase"),
        "LowerBack": _d(p + "Hips", p + "Spine"), "Spine": _d(p + "Spine", p + "Spine1"),
        "Spine1": _d(p + "Spine1", p + "Neck"), "Neck": _d(p + "Neck", p + "Head"),
        "Neck1": _d(p + "Neck", p + "Head"), "Head": _f(p + "Head"),
        "LeftShoulder": _d(p + "LeftShoulder", p + "LeftArm"),
        "LeftArm": _d(p + "LeftArm", p + "LeftForeArm"),
        "LeftForeArm": _d(p + "LeftForeArm", p + "LeftHand"), "LeftHand": _f(p + "LeftHand"),
        "LThumb": _f(None), "LeftFingerBase": _f(None), "LeftHandFinger1": _f(None),
    }
    return Naming("humanik", _sided(t, _lr), p + "LeftUpLeg", p + "RightUpLeg", p + "LeftLeg",
                  p + "RightLeg", p + "LeftFoot", p + "RightFoot", p + "Spine", p + "Head",
                  tuple(p + n for n in ("Hips", "Spine", "LeftUpLeg", "RightLeg", "LeftForeArm",
                                        "Neck", "Head")))


def _cmu19() -> Naming:
    t = {
        "LHipJoint": _d("Hips", "LeftHip"), "LeftUpLeg": _d("LeftHip", "LeftKnee"),
        "LeftLeg": _d("LeftKnee", "LeftAnkle"), "LeftFoot": _f("LeftAnkle"), "LeftToeBase": _f(None),
        "LowerBack": _d("Hips", "Chest"), "Spine": _d("Chest", "CS_BVH"),
        "Spine1": _d("CS_BVH", "Neck"), "Neck": _d("Neck", "Head"), "Neck1": _d("Neck", "Head"),
        "Head": _d("Head", "Head_End"),
        "LeftShoulder": _d("LeftCollar", "LeftShoulder"),
        "LeftArm": _d("LeftShoulder", "LeftElbow"), "LeftForeArm": _d("LeftElbow", "LeftWrist"),
        "LeftHand": _d("LeftWrist", "LeftWrist_End"),
        "LThumb": _f(None), "LeftFingerBase": _f(None), "LeftHandFinger1": _f(None),
    }
    return Naming("cmu19", _sided(t, _lr), "LeftHip", "RightHip", "LeftKnee", "RightKnee",
                  "LeftAnkle", "RightAnkle", "Chest", "Head",
                  ("Hips", "LeftHip", "RightKnee", "LeftAnkle", "Chest", "CS_BVH", "LeftElbow",
                   "RightWrist", "LeftCollar"))


def _deepmimic() -> Naming:
    t = {
        "LHipJoint": _d("root", "left_hip"), "LeftUpLeg": _d("left_hip", "left_knee"),
        "LeftLeg": _d("left_knee", "left_ankle"), "LeftFoot": _f("left_ankle"),
        "LeftToeBase": _f(None),
        "LowerBack": _d("root", "chest"), "Spine": _d("chest", "neck"),
        "Spine1": _d("chest", "neck"), "Neck": _d("neck", "head"), "Neck1": _d("neck", "head"),
        "Head": _f(None),
        # The clavicle: DeepMimic's chest -> shoulder segment starts at the chest's centre,
        # far below anny's collar bone; the collar stays rigid with the chest.
        "LeftShoulder": _f("chest"),
        "LeftArm": _d("left_shoulder", "left_elbow"),
        "LeftForeArm": _d("left_elbow", "left_wrist"), "LeftHand": _f("left_wrist"),
        "LThumb": _f(None), "LeftFingerBase": _f(None), "LeftHandFinger1": _f(None),
    }
    return Naming("deepmimic", _sided(t, lambda n: n.replace("left_", "right_")), "left_hip",
                  "right_hip", "left_knee", "right_knee", "left_ankle", "right_ankle", "chest",
                  "head", ("root", "chest", "neck", "left_hip", "right_knee", "left_elbow",
                           "right_wrist"))


NAMINGS: dict[str, Naming] = {n.name: n for n in (_cmu_mb(), _daz(), _humanik(), _cmu19(),
                                                   _deepmimic())}


def detect_naming(names: Sequence[str]) -> str:
    """The naming (a key of NAMINGS) whose required joints are all present; the best match
    by the share of the bone sources' joints present otherwise. RetargetError if none fits."""
    have = set(names)
    # HumanIK files may use another character prefix than Character1_.
    prefixes = {n[: n.index("Hips")] for n in names if n.endswith("Hips") and n != "Hips"}
    candidates = dict(NAMINGS)
    for p in prefixes:
        if p != "Character1_":
            candidates[f"humanik:{p}"] = dataclasses.replace(_humanik(p), name=f"humanik:{p}")
    best, best_score = None, 0.0
    for key, naming in candidates.items():
        if not all(r in have for r in naming.required):
            continue
        used = {n for s in naming.bones.values() for n in (s.start, s.end, s.twist) if n}
        score = len(used & have) / len(used)
        if score > best_score:
            best, best_score = key, score
    if best is None:
        raise RetargetError("unknown skeleton naming; known: " + ", ".join(NAMINGS)
                            + f" (joints: {', '.join(list(names)[:12])}...)")
    if best not in NAMINGS:
        NAMINGS[best] = candidates[best]
    return best


def auto_naming(motion: Motion, bone_map: Mapping[str, str] | None = None) -> Naming:
    """A Naming for any humanoid skeleton, from its structure, names and rest pose
    (:mod:`voxmocap.studio.skeleton_map`), with a user's ``bone_map`` (landmark or anny bone
    -> joint name) over them. RetargetError names what could not be placed."""
    try:
        sm = map_skeleton(motion.names, motion.parents, motion.rest_positions(), bone_map,
                          motion.end_site, motion.source)
    except SkeletonMapError as e:
        raise RetargetError(str(e)) from None
    lm = sm.landmarks
    bones = {bone: BoneSource(*src) for bone, src in sm.sources().items()}
    return Naming("bone map" if bone_map else "auto", bones, lm["l_hip"], lm["r_hip"],
                  lm["l_knee"], lm["r_knee"], lm["l_ankle"], lm["r_ankle"], sm.spine[-1], lm["head"],
                  (), root=sm.root)


def _naming(naming: "str | Naming | None", names: Sequence[str]) -> Naming:
    if isinstance(naming, Naming):
        return naming
    return NAMINGS[detect_naming(names) if naming is None else naming]


def bone_sources(names: Sequence[str], naming: "str | Naming | None" = None) -> dict[str, BoneSource]:
    """Each anny bone's source in a skeleton with these joint names (missing joints make a
    bone follow or, missing twist joints, rigid with its parent). Hips is the pelvis frame."""
    table = _naming(naming, names).bones
    have = set(names)
    out = {}
    for bone in ANNY_BONES[1:]:
        src = table.get(bone, BoneSource())
        twist = src.twist if src.twist in have else None
        if src.is_direction and src.start in have and src.end in have:
            out[bone] = BoneSource(src.start, src.end, twist)
        else:
            out[bone] = BoneSource(None, None, twist)
    return out


# ----------------------------------------------------------------------------------------
# Loading and resampling

def load_motion(path: str | os.PathLike) -> Motion:
    """A BVH file (``.bvh``) or a DeepMimic clip (JSON: ``.txt``/``.json``)."""
    path = Path(path)
    if path.suffix.lower() == ".bvh":
        return read_bvh(path)
    with open(path, "r", encoding="utf-8", errors="replace") as f:
        head = f.read(64).lstrip()
    if head.upper().startswith("HIERARCHY"):
        return read_bvh(path)
    return read_deepmimic(path)


def _slerp(q0: np.ndarray, q1: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Slerp of unit quaternions (..., 4) with weights t broadcast to (..., 1)."""
    dot = np.sum(q0 * q1, axis=-1, keepdims=True)
    q1 = np.where(dot < 0, -q1, q1)
    dot = np.abs(dot)
    theta = np.arccos(np.clip(dot, -1.0, 1.0))
    sin = np.sin(theta)
    small = sin < 1e-6
    safe = np.where(small, 1.0, sin)
    w0 = np.where(small, 1.0 - t, np.sin((1.0 - t) * theta) / safe)
    w1 = np.where(small, t, np.sin(t * theta) / safe)
    out = w0 * q0 + w1 * q1
    return out / np.linalg.norm(out, axis=-1, keepdims=True)


def resample(motion: Motion, fps: float = 30.0) -> Motion:
    """The motion at ``fps`` over the same time span: slerp for rotations, linear for
    translations. Uses the frames' times (``info['times_s']``) when the source has them."""
    if not (fps > 0 and math.isfinite(fps)):
        raise ValueError(f"fps must be positive, got {fps}")
    n = motion.num_frames
    times = motion.info.get("times_s")
    src_t = np.asarray(times, dtype=np.float64) if times is not None and len(times) == n \
        else np.arange(n) * motion.frame_time
    if n < 2:
        return dataclasses.replace(motion, frame_time=1.0 / fps, info=dict(motion.info))
    count = int(math.floor((src_t[-1] - src_t[0]) * fps + 1e-6)) + 1
    new_t = src_t[0] + np.arange(count) / fps
    i1 = np.clip(np.searchsorted(src_t, new_t, side="right"), 1, n - 1)
    i0 = i1 - 1
    span = np.maximum(src_t[i1] - src_t[i0], 1e-12)
    w = np.clip((new_t - src_t[i0]) / span, 0.0, 1.0)
    q = matrix_to_quaternion(motion.rotations)
    rot = quaternion_to_matrix(_slerp(q[i0], q[i1], w[:, None, None]))
    trans = motion.translations[i0] + w[:, None, None] * (motion.translations[i1] - motion.translations[i0])
    info = dict(motion.info)
    info.pop("times_s", None)
    info["resampled_from_fps"] = motion.fps
    return dataclasses.replace(motion, rotations=rot, translations=trans, frame_time=1.0 / fps,
                               info=info)


# ----------------------------------------------------------------------------------------
# Geometry helpers

def _unit(v: np.ndarray, eps: float = 1e-12) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), eps)


def _min_rotation(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotations (..., 3, 3) taking unit vectors a onto unit vectors b."""
    a, b = np.broadcast_arrays(_unit(a), _unit(b))
    v = np.cross(a, b)
    c = np.sum(a * b, axis=-1)
    k = np.zeros(a.shape[:-1] + (3, 3))
    k[..., 0, 1], k[..., 0, 2], k[..., 1, 2] = -v[..., 2], v[..., 1], -v[..., 0]
    k[..., 1, 0], k[..., 2, 0], k[..., 2, 1] = v[..., 2], -v[..., 1], v[..., 0]
    opposite = c < -1.0 + 1e-9
    factor = 1.0 / np.where(opposite, 1.0, 1.0 + c)
    out = np.eye(3) + k + (k @ k) * factor[..., None, None]
    if np.any(opposite):
        ao = a[opposite]
        helper = np.eye(3)[np.argmin(np.abs(ao), axis=-1)]
        n = _unit(np.cross(ao, helper))
        out[opposite] = 2.0 * n[..., :, None] * n[..., None, :] - np.eye(3)
    return out


def _frame(left: np.ndarray, up: np.ndarray) -> np.ndarray:
    """Right-handed frames (..., 3, 3), columns x = left, z ~ up, y = z x x."""
    x = _unit(left)
    z = _unit(up - np.sum(up * x, axis=-1, keepdims=True) * x)
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=-1)


def _rot_z(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def axes_from_rest(motion: Motion, naming: "str | Naming | None" = None) -> np.ndarray:
    """The rotation (3, 3) from the file's axes to the world's: the rest pose's up (ankles to
    head, snapped to the nearest axis when within 30 degrees of it) goes to +Z and its left
    (right hip to left hip) to +X, so the rest pose faces -Y like anny's."""
    nm = _naming(naming, motion.names)
    rest = motion.rest_positions()
    idx = motion.index
    up = rest[idx(nm.head)] - 0.5 * (rest[idx(nm.lankle)] + rest[idx(nm.rankle)])
    up = _unit(up)
    k = int(np.argmax(np.abs(up)))
    if abs(up[k]) > math.cos(math.radians(30)):
        up = np.eye(3)[k] * np.sign(up[k])
    left = rest[idx(nm.lhip)] - rest[idx(nm.rhip)]
    return _frame(left, up).T


def _leg_length(pos: np.ndarray, motion_index, nm: Naming) -> float:
    total = 0.0
    for a, b, c in ((nm.lhip, nm.lknee, nm.lankle), (nm.rhip, nm.rknee, nm.rankle)):
        pa, pb, pc = (pos[motion_index(n)] for n in (a, b, c))
        total += np.linalg.norm(pb - pa) + np.linalg.norm(pc - pb)
    return 0.5 * total


_UNITS = {"m": 1.0, "dm": 0.1, "cm": 0.01, "mm": 0.001, "inch": 0.0254, "foot": 0.3048,
          "cmu": 0.0254 / 0.45}


def detect_units(motion: Motion, naming: "str | Naming | None" = None) -> tuple[str, float]:
    """The unit (name, metres per unit) that makes the rest leg (hip to knee to ankle) the
    nearest to 0.8 m, on a log scale."""
    nm = _naming(naming, motion.names)
    leg = _leg_length(motion.rest_positions(), motion.index, nm)
    if not leg > 0:
        raise RetargetError(f"{motion.source}: zero leg length in the rest pose")
    name = min(_UNITS, key=lambda u: abs(math.log(leg * _UNITS[u] / 0.8)))
    return name, _UNITS[name]


# ----------------------------------------------------------------------------------------
# The body

@functools.lru_cache(maxsize=2)
def load_anny_model(rig: str = "cmu_mb"):
    """anny's model (CPU torch, float64), built once per process: the first build on a
    machine fills anny's cache (~/.cache/anny) and takes a minute or more."""
    from voxmocap.terminal import library_output_to_log, verbose

    # anny skins on Warp, which prints a banner when it starts (once per process: every
    # studio worker) and a line each time it loads a kernel module.
    with library_output_to_log("anny"):
        try:
            import warp  # noqa: PLC0415

            warp.config.quiet = not verbose()
            if not verbose() and hasattr(warp, "LOG_WARNING"):
                warp.config.log_level = warp.LOG_WARNING  # its kernel-module load timings are INFO
        except ImportError:
            pass
        import anny  # noqa: PLC0415 - heavy, optional

        model = anny.Anny(rig=rig)
    if tuple(model.bone_labels) != ANNY_BONES and rig == "cmu_mb":
        raise RetargetError(f"anny's cmu_mb bones changed: {model.bone_labels}")
    return model


@dataclasses.dataclass
class AnnyBody:
    """anny with one phenotype, and its rest pose (numpy copies, metres, Z up, the body
    facing -Y, hips at the origin)."""

    model: object
    phenotype: dict
    rest_heads: np.ndarray      # (B, 3)
    rest_tails: np.ndarray      # (B, 3)
    rest_orientations: np.ndarray  # (B, 3, 3) bone frames (local Y along the bone)
    rest_floor_z: float         # lowest rest vertex
    height_m: float             # rest vertex extent along Z
    _rest: dict = dataclasses.field(repr=False, default_factory=dict)

    @classmethod
    def create(cls, phenotype: Mapping[str, float] | None = None, model=None) -> "AnnyBody":
        """``phenotype``: anny's phenotype values in [0, 1] (gender, age, muscle, weight,
        height, proportions; 0.5 each by default)."""
        import torch  # noqa: PLC0415

        model = load_anny_model() if model is None else model
        phenotype = dict(phenotype or {})
        with torch.no_grad():
            kwargs = {k: torch.tensor([float(v)], dtype=model.dtype) for k, v in phenotype.items()}
            out = model(None, phenotype_kwargs=kwargs or None, return_bone_ends=True)
        verts = out["rest_vertices"][0].numpy()
        rest = {k: out[k] for k in ("rest_bone_poses",)}
        return cls(model=model, phenotype=phenotype,
                   rest_heads=out["rest_bone_heads"][0].numpy().copy(),
                   rest_tails=out["rest_bone_tails"][0].numpy().copy(),
                   rest_orientations=out["rest_bone_poses"][0, :, :3, :3].numpy().copy(),
                   rest_floor_z=float(verts[:, 2].min()),
                   height_m=float(verts[:, 2].max() - verts[:, 2].min()), _rest=rest)

    @property
    def bone_names(self) -> tuple[str, ...]:
        return tuple(self.model.bone_labels)

    @property
    def parents(self) -> list[int]:
        return list(self.model.bone_parents)

    def leg_length_m(self) -> float:
        h, i = self.rest_heads, self.bone_names.index
        return 0.5 * sum(np.linalg.norm(h[i(k)] - h[i(u)]) + np.linalg.norm(h[i(a)] - h[i(k)])
                         for u, k, a in (("LeftUpLeg", "LeftLeg", "LeftFoot"),
                                         ("RightUpLeg", "RightLeg", "RightFoot")))


# ----------------------------------------------------------------------------------------
# Retargeting

@dataclasses.dataclass
class Retargeted:
    """A motion retargeted onto anny: per frame what anny needs to pose itself.

    ``orientations[f, b]`` is bone b's world orientation (its frame, local Y along the bone)
    and ``root_position_m[f]`` the Hips head, both in the world frame (metres, Z up):
    :meth:`delta_transforms` packs them as anny's ``"world-orient"`` pose parameters.
    ``source_positions_m`` are the source's joints moved exactly as the body was (axes,
    scale, yaw, placement): the directions the body's bones follow.
    """

    bone_names: tuple[str, ...]
    orientations: np.ndarray        # (F, B, 3, 3)
    root_position_m: np.ndarray     # (F, 3)
    fps: float
    source: str
    naming: str
    sources: dict[str, BoneSource]
    source_names: list[str]
    source_positions_m: np.ndarray  # (F, J, 3)
    scale: float                    # source units -> body metres
    units: tuple[str, float]        # detected unit of the file, metres per unit
    world_from_file: np.ndarray     # (3, 3) axes change, before the yaw
    yaw_rad: float
    translation_m: np.ndarray       # (3,) placement shift applied last
    phenotype: dict = dataclasses.field(default_factory=dict)

    @property
    def num_frames(self) -> int:
        return int(self.orientations.shape[0])

    def delta_transforms(self) -> np.ndarray:
        """(F, B, 4, 4) float64: anny's pose parameters for ``pose_parameterization=
        "world-orient"`` (rotation = bone orientation; root translation = Hips head)."""
        out = np.zeros(self.orientations.shape[:2] + (4, 4))
        out[..., :3, :3] = self.orientations
        out[..., 3, 3] = 1.0
        out[:, 0, :3, 3] = self.root_position_m
        return out

    def select_frames(self, frames) -> "Retargeted":
        return dataclasses.replace(self, orientations=self.orientations[frames],
                                   root_position_m=self.root_position_m[frames],
                                   source_positions_m=self.source_positions_m[frames])


def retarget(motion: Motion, body: AnnyBody | None = None, *, fps: float | None = 30.0,
             naming: str | None = None, yaw_rad: float | None = None,
             rng: np.random.Generator | None = None, center_xy: Sequence[float] | None = (0.0, 0.0),
             on_floor: bool = True, bone_map: Mapping[str, str] | None = None) -> Retargeted:
    """Retarget ``motion`` onto ``body`` (the default anny body when None).

    Args:
        fps: resample to this rate first (None: keep the motion's frames).
        naming: a key of NAMINGS, or "auto" for the mapping of any humanoid by structure,
            names and rest pose (:func:`auto_naming`); when None, a known naming detected
            from the joint names, else "auto".
        yaw_rad: a rotation about Z of the whole motion; with ``rng`` (a numpy Generator)
            and no yaw_rad, a uniform random yaw drawn from it.
        center_xy: put the middle of the root trajectory's bounding box here (None: keep).
        on_floor: lift the clip so that the body's lowest vertex over the clip is at z = 0.
        bone_map: landmark (or anny bone) -> joint name, over what "auto" finds
            (:mod:`voxmocap.studio.skeleton_map`); implies "auto".
    """
    body = AnnyBody.create() if body is None else body
    if fps is not None:
        motion = resample(motion, fps)
    if bone_map or naming == "auto":
        nm = auto_naming(motion, bone_map)
    elif naming is not None:
        nm = NAMINGS[naming]
    else:
        try:
            nm = NAMINGS[detect_naming(motion.names)]
        except RetargetError:
            nm = auto_naming(motion)
    key = nm.name
    sources = bone_sources(motion.names, nm)
    idx = motion.index
    for n in (nm.lhip, nm.rhip):
        idx(n)

    m_axes = axes_from_rest(motion, nm)
    rest = motion.rest_positions()
    leg = _leg_length(rest, idx, nm)
    sources = _extend_degenerate(motion, sources, rest, 1e-3 * leg)
    scale = body.leg_length_m() / leg
    if yaw_rad is None:
        yaw_rad = float(rng.uniform(0.0, 2.0 * math.pi)) if rng is not None else 0.0
    rz = _rot_z(yaw_rad)

    glob_r, glob_p = motion.global_transforms()
    world = rz @ m_axes
    pos = scale * glob_p @ world.T                                   # (F, J, 3)
    rot = world @ glob_r @ m_axes.T                                  # (F, J, 3, 3)
    rest_w = scale * rest @ m_axes.T                                 # (J, 3), no yaw

    names = body.bone_names
    parents = body.parents
    u_rest = _unit(body.rest_tails - body.rest_heads)               # (B, 3)
    n_frames = motion.num_frames
    a = np.empty((n_frames, len(names), 3, 3))
    calib = np.empty((len(names), 3, 3))
    twist_of: list[int | None] = [None] * len(names)

    # Pelvis: the rotation of the source's root joint (the hips' topmost ancestor).
    li, ri = idx(nm.lhip), idx(nm.rhip)
    root_j = li
    while motion.parents[root_j] >= 0:
        root_j = int(motion.parents[root_j])
    if nm.root is not None:
        root_j = idx(nm.root)
    a[:, 0] = rot[:, root_j]
    calib[0] = np.eye(3)
    twist_of[0] = root_j

    for b in range(1, len(names)):
        src = sources[names[b]]
        p = parents[b]
        tw = idx(src.twist) if src.twist is not None else None
        twist_of[b] = tw
        seg_rest = None
        if src.is_direction:
            s0, s1 = idx(src.start), idx(src.end)
            seg_rest = rest_w[s1] - rest_w[s0]
            if np.linalg.norm(u_rest[b]) < 0.5:  # a zero-length anny bone
                seg_rest = None
                sources[names[b]] = BoneSource(None, None, src.twist)
        if seg_rest is not None:
            s = _min_rotation(u_rest[b], _unit(seg_rest))
            calib[b] = s
            q = (rot[:, tw] if tw is not None else a[:, p] @ calib[p].T) @ s
            target = pos[:, s1] - pos[:, s0]
            a[:, b] = _min_rotation(np.einsum("fij,j->fi", q, u_rest[b]), _unit(target)) @ q
        else:
            calib[b] = calib[p]
            tp = twist_of[p]
            if tw is None:
                delta = np.eye(3)
            elif tp is None:
                delta = rot[:, tw]
                delta = np.swapaxes(a[:, p] @ calib[p].T, -1, -2) @ delta
            else:
                delta = np.swapaxes(rot[:, tp], -1, -2) @ rot[:, tw]
            a[:, b] = a[:, p] @ calib[p].T @ delta @ calib[p]
            if tw is None:
                twist_of[b] = tp

    orient = a @ body.rest_orientations[None]
    # Root: anny's hip-joint midpoint onto the source's.
    h = body.rest_heads
    anny_mid = 0.5 * (h[names.index("LeftUpLeg")] + h[names.index("RightUpLeg")])
    src_mid_rest = 0.5 * (rest_w[li] + rest_w[ri])
    root = pos[:, root_j] + np.einsum("fij,j->fi", a[:, 0],
                                      h[0] - anny_mid + src_mid_rest - rest_w[root_j])

    result = Retargeted(bone_names=tuple(names), orientations=orient, root_position_m=root,
                        fps=1.0 / motion.frame_time, source=motion.source, naming=key,
                        sources=sources, source_names=list(motion.names), source_positions_m=pos,
                        scale=scale, units=detect_units(motion, nm), world_from_file=m_axes,
                        yaw_rad=float(yaw_rad), translation_m=np.zeros(3),
                        phenotype=dict(body.phenotype))
    shift = np.zeros(3)
    if center_xy is not None:
        lo, hi = root[:, :2].min(0), root[:, :2].max(0)
        shift[:2] = np.asarray(center_xy, dtype=np.float64) - 0.5 * (lo + hi)
    if on_floor:
        shift[2] = -_lowest_point(body, result)
    _translate(result, shift)
    return result


UPPER_BODY_ROOT = "LowerBack"


def mix_upper_body(lower: Retargeted, upper: Retargeted, body: AnnyBody, *, on_floor: bool = True) -> Retargeted:
    """The hips and legs of ``lower`` with the trunk, arms and head of ``upper``, frame by frame.

    The upper body keeps its pose relative to its own hips, carried onto ``lower``'s: a
    punch over a walk, a dance's arms over a kick. Poses no single clip holds, so the forest
    sees upper and lower bodies in combinations the clips do not make. ``upper`` is held at
    its last frame when shorter. The result is lifted back onto the floor (``on_floor``)."""
    if lower.bone_names != upper.bone_names:
        raise ValueError("mix_upper_body: the two poses are of different skeletons")
    names, parents = lower.bone_names, body.parents
    hips = names.index("Hips")
    in_upper = np.zeros(len(names), dtype=bool)
    for b, name in enumerate(names):       # parents come before their children
        in_upper[b] = name == UPPER_BODY_ROOT or (parents[b] >= 0 and in_upper[parents[b]])
    frames = np.minimum(np.arange(lower.num_frames), upper.num_frames - 1)
    up = upper.orientations[frames]
    carry = lower.orientations[:, hips] @ np.swapaxes(up[:, hips], -1, -2)   # upper's hips -> lower's
    orient = lower.orientations.copy()
    orient[:, in_upper] = carry[:, None] @ up[:, in_upper]
    result = dataclasses.replace(lower, orientations=orient, source=f"{lower.source} + upper body of {upper.source}",
                                 source_positions_m=lower.source_positions_m.copy())
    if on_floor:
        _translate(result, np.array([0.0, 0.0, -_lowest_point(body, result)]))
    return result


def _extend_degenerate(motion: Motion, sources: dict[str, BoneSource], rest: np.ndarray,
                       tol: float) -> dict[str, BoneSource]:
    """Segments of zero rest length (CMU's Spine1 -> Neck, LeftHand -> LeftFingerBase) are
    lengthened down the chain (first child) until they have a length; else the bone follows."""
    out = {}
    for bone, src in sources.items():
        if src.is_direction:
            s0, s1 = motion.index(src.start), motion.index(src.end)
            while np.linalg.norm(rest[s1] - rest[s0]) < tol:
                kids = motion.children(s1)
                if not kids:
                    s1 = -1
                    break
                s1 = kids[0]
            src = BoneSource(src.start, motion.names[s1], src.twist) if s1 >= 0 \
                else BoneSource(None, None, src.twist)
        out[bone] = src
    return out


def _translate(result: Retargeted, shift: np.ndarray) -> None:
    result.root_position_m = result.root_position_m + shift
    result.source_positions_m = result.source_positions_m + shift
    result.translation_m = result.translation_m + shift


def _lowest_point(body: AnnyBody, result: Retargeted, candidates: int = 4) -> float:
    """The lowest skin vertex over the clip: bones pick the lowest frames, skin decides."""
    bones = pose_anny(body, result)
    low = np.minimum(bones["heads"][..., 2], bones["tails"][..., 2]).min(axis=1)
    frames = np.argsort(low)[: min(candidates, len(low))]
    verts = pose_anny(body, result.select_frames(frames), vertices=True)["vertices"]
    return float(verts[..., 2].min())


def pose_anny(body: AnnyBody, pose: Retargeted | np.ndarray, *, batch_size: int = 256,
              vertices: bool = False) -> dict[str, np.ndarray]:
    """Pose anny in batches. ``pose``: a Retargeted, or (F, B, 4, 4) world-orient deltas.

    Returns numpy float64 arrays, metres, Z up: ``heads`` and ``tails`` (F, B, 3), the bone
    ends (a bone's head is its joint); ``vertices`` (F, V, 3) too when asked (skinning is
    most of the cost: bones alone skip it)."""
    import torch  # noqa: PLC0415

    deltas = pose.delta_transforms() if isinstance(pose, Retargeted) else np.asarray(pose)
    model = body.model
    rest_poses = body._rest["rest_bone_poses"]
    offs = torch.as_tensor(body.rest_tails - body.rest_heads, dtype=model.dtype)
    rest_r = torch.as_tensor(body.rest_orientations, dtype=model.dtype)
    local_tail = torch.einsum("bji,bj->bi", rest_r, offs)          # R_rest^T (tail - head)
    heads, tails, verts = [], [], []
    kwargs = {k: torch.tensor([float(v)], dtype=model.dtype) for k, v in body.phenotype.items()}
    with torch.no_grad():
        for start in range(0, deltas.shape[0], batch_size):
            d = torch.as_tensor(deltas[start:start + batch_size], dtype=model.dtype)
            if vertices:
                out = model(d, phenotype_kwargs=kwargs or None, pose_parameterization="world-orient")
                poses = out["bone_poses"]
                verts.append(out["vertices"].numpy())
            else:
                _, poses = model.get_bone_transforms(d, rest_poses, pose_parameterization="world-orient")
            hd = poses[..., :3, 3]
            heads.append(hd.numpy())
            tails.append((hd + torch.einsum("fbij,bj->fbi", poses[..., :3, :3], local_tail)).numpy())
    out = {"heads": np.concatenate(heads) if heads else np.zeros((0, len(ANNY_BONES), 3)),
           "tails": np.concatenate(tails) if tails else np.zeros((0, len(ANNY_BONES), 3))}
    if vertices:
        out["vertices"] = np.concatenate(verts)
    return out


def bone_direction_errors(result: Retargeted, posed: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Per direction bone, the angle (degrees, (F,)) between the posed body's bone (head to
    tail) and its source segment."""
    out = {}
    src_index = {n: i for i, n in reversed(list(enumerate(result.source_names)))}
    for b, name in enumerate(result.bone_names):
        src = result.sources.get(name)
        if src is None or not src.is_direction:
            continue
        body_dir = _unit(posed["tails"][:, b] - posed["heads"][:, b])
        p = result.source_positions_m
        seg = _unit(p[:, src_index[src.end]] - p[:, src_index[src.start]])
        cos = np.clip(np.sum(body_dir * seg, axis=-1), -1.0, 1.0)
        out[name] = np.degrees(np.arccos(cos))
    return out
