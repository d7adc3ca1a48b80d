"""BVH from a skeleton stream: a humanoid hierarchy over the 13 joints, one rigid skeleton
a person, rotations solved from the joint positions each frame.

The hierarchy (BVH axes, Y up, the rest pose a T-pose facing +Z, lengths in centimetres):

    Hips (root, the pelvis: the hips' midpoint; 3 position + 3 rotation channels)
      Spine (at the pelvis) - Chest (the shoulders' midpoint) - Neck (there) - Head (head) - End Site
                                Chest - RightArm (r_shoulder) - RightForeArm (r_elbow) - RightHand (r_wrist) - End Site
                                Chest - LeftArm ... LeftHand
      RightUpLeg (r_hip) - RightLeg (r_knee) - RightFoot (r_foot) - End Site
      LeftUpLeg ... LeftFoot

Bone lengths are fixed per person: the median over the frames that found both ends. Each
frame, every joint's frame has its first bone axis exactly along the bone (swing) and is
turned about it (twist) by the adjacent joints: the hips' line for the pelvis, the
shoulders' line for the spine and chest, the bend plane of the limb (its hinge: the upper
and lower bone's cross product) for the arms and legs, falling back to the parent's axis
when the limb is straight. The positions BVH reproduces are therefore the rigid skeleton
that fits the stream: exactly the stream's joints when the bone lengths are constant
(the studio's), within the noise of the lengths on a real capture (see fit residual).

Frames are resampled to a constant frame time (the median step between frame sets); grid
frames that no frame set fell on, and joints not found, are interpolated in time, and a
side file <out>.frames.csv says which (bvh_frame, timestamp_us, source_frame, filled).
"""

from __future__ import annotations

import csv
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from voxmocap.export.timeline import ExportError, Resampled
from voxmocap.skeleton import JOINT_NAMES

CM_PER_M = 100.0
HEAD_TOP_M = 0.10     # End Site lengths: they carry no data, only the last bone's look
HAND_END_M = 0.08
TOE_M = 0.10
# Lengths used for a bone whose two ends never appear together in the stream.
DEFAULT_LENGTHS_M = {"hip_half": 0.09, "torso": 0.50, "neck": 0.25, "shoulder_half": 0.18,
                     "r_upper_arm": 0.29, "r_forearm": 0.26, "l_upper_arm": 0.29, "l_forearm": 0.26,
                     "r_thigh": 0.43, "r_shin": 0.42, "l_thigh": 0.43, "l_shin": 0.42}

# The BVH joint each voxmocap joint is.
BVH_JOINT_OF = {"head": "Head", "r_shoulder": "RightArm", "r_elbow": "RightForeArm", "r_wrist": "RightHand",
                "l_shoulder": "LeftArm", "l_elbow": "LeftForeArm", "l_wrist": "LeftHand",
                "r_hip": "RightUpLeg", "r_knee": "RightLeg", "r_foot": "RightFoot",
                "l_hip": "LeftUpLeg", "l_knee": "LeftLeg", "l_foot": "LeftFoot"}
assert set(BVH_JOINT_OF) == set(JOINT_NAMES)

_J = {n: i for i, n in enumerate(JOINT_NAMES)}
# Limb joints by the joint above them and their bone, top down.
_LIMB_PARENT = {f"{s}_{j}": (f"{s}_{p}", f"{s}_{b}") for s in ("r", "l")
                for j, p, b in (("elbow", "shoulder", "upper_arm"), ("wrist", "elbow", "forearm"),
                                ("knee", "hip", "thigh"), ("foot", "knee", "shin"))}
ROTATION_ORDER = "ZYX"      # channels Zrotation Yrotation Xrotation: R = Rz @ Ry @ Rx


def world_to_bvh(points_m: np.ndarray) -> np.ndarray:
    """World metres (Z up) to BVH centimetres (Y up): (x, y, z) -> 100 (x, z, -y)."""
    p = np.asarray(points_m, dtype=np.float64)
    return CM_PER_M * np.stack([p[..., 0], p[..., 2], -p[..., 1]], axis=-1)


def bvh_to_world(points_cm: np.ndarray) -> np.ndarray:
    p = np.asarray(points_cm, dtype=np.float64) / CM_PER_M
    return np.stack([p[..., 0], -p[..., 2], p[..., 1]], axis=-1)


@dataclass
class _Joint:
    name: str
    parent: int
    offset: np.ndarray          # cm, in the parent's frame (rest)
    end_site: np.ndarray | None = None


@dataclass
class BvhExport:
    path: Path
    person_id: int
    num_frames: int
    frame_time_s: float
    filled_frames: int                  # grid frames no frame set fell on
    filled_joints: int                  # joints interpolated on frames that were there
    lengths_m: dict = field(default_factory=dict)
    fit_residual_mm: dict = field(default_factory=dict)   # exported vs stream joints, found ones
    marks_path: Path | None = None
    hung_joints: list = field(default_factory=list)   # never found: hanging from the joint above


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 1e-12, n, 1.0)


def _orth(v: np.ndarray, axis: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """v made perpendicular to the unit axis and unit; fallback (perpendicularised) where v
    runs along the axis."""
    w = v - np.sum(v * axis, axis=-1, keepdims=True) * axis
    f = fallback - np.sum(fallback * axis, axis=-1, keepdims=True) * axis
    small = np.linalg.norm(w, axis=-1, keepdims=True) < 1e-9
    return _unit(np.where(small, f, w))


def _frame(bone: np.ndarray, side: np.ndarray, rest_bone, rest_side) -> np.ndarray:
    """(F, 3, 3) rotations taking rest_bone to bone and rest_side to side (side is made
    perpendicular to bone first)."""
    b = _unit(bone)
    s = _orth(side, b, np.cross(b, [0.0, 0.0, 1.0]) + np.cross(b, [1.0, 0.0, 0.0]) * 1e-3)
    cur = np.stack([b, s, np.cross(b, s)], axis=-1)
    b0, s0 = np.asarray(rest_bone, float), np.asarray(rest_side, float)
    rest = np.stack([b0, s0, np.cross(b0, s0)], axis=-1)
    return cur @ rest.T


def _median_length(a: np.ndarray, b: np.ndarray, key: str, scale: float = 1.0) -> float:
    d = np.linalg.norm(a - b, axis=-1) * scale
    d = d[np.isfinite(d)]
    return float(np.median(d)) if len(d) else DEFAULT_LENGTHS_M[key]


def bone_lengths(joints_m: np.ndarray) -> dict[str, float]:
    """Per bone the median length (metres) over the frames that have both ends."""
    j = lambda n: joints_m[:, _J[n]]  # noqa: E731
    pelvis = 0.5 * (j("r_hip") + j("l_hip"))
    chest = 0.5 * (j("r_shoulder") + j("l_shoulder"))
    out = {"hip_half": _median_length(j("r_hip"), j("l_hip"), "hip_half", 0.5),
           "torso": _median_length(chest, pelvis, "torso"),
           "neck": _median_length(j("head"), chest, "neck"),
           "shoulder_half": _median_length(j("r_shoulder"), j("l_shoulder"), "shoulder_half", 0.5)}
    for s in ("r", "l"):
        out[f"{s}_upper_arm"] = _median_length(j(f"{s}_elbow"), j(f"{s}_shoulder"), f"{s}_upper_arm")
        out[f"{s}_forearm"] = _median_length(j(f"{s}_wrist"), j(f"{s}_elbow"), f"{s}_forearm")
        out[f"{s}_thigh"] = _median_length(j(f"{s}_knee"), j(f"{s}_hip"), f"{s}_thigh")
        out[f"{s}_shin"] = _median_length(j(f"{s}_foot"), j(f"{s}_knee"), f"{s}_shin")
    return out


def _hierarchy(lengths_m: dict[str, float]) -> list[_Joint]:
    L = {k: v * CM_PER_M for k, v in lengths_m.items()}
    z = np.zeros(3)
    joints: list[_Joint] = []

    def add(name, parent, offset, end=None):
        joints.append(_Joint(name, parent, np.asarray(offset, float), None if end is None else np.asarray(end, float)))
        return len(joints) - 1

    hips = add("Hips", -1, z)
    spine = add("Spine", hips, z)
    chest = add("Chest", spine, [0, L["torso"], 0])
    neck = add("Neck", chest, z)
    add("Head", neck, [0, L["neck"], 0], [0, HEAD_TOP_M * CM_PER_M, 0])
    for side, sign in (("Right", -1.0), ("Left", 1.0)):
        s = side[0].lower()
        arm = add(f"{side}Arm", chest, [sign * L["shoulder_half"], 0, 0])
        fore = add(f"{side}ForeArm", arm, [sign * L[f"{s}_upper_arm"], 0, 0])
        add(f"{side}Hand", fore, [sign * L[f"{s}_forearm"], 0, 0], [sign * HAND_END_M * CM_PER_M, 0, 0])
    for side, sign in (("Right", -1.0), ("Left", 1.0)):
        s = side[0].lower()
        up = add(f"{side}UpLeg", hips, [sign * L["hip_half"], 0, 0])
        leg = add(f"{side}Leg", up, [0, -L[f"{s}_thigh"], 0])
        add(f"{side}Foot", leg, [0, -L[f"{s}_shin"], 0], [0, 0, TOE_M * CM_PER_M])
    return joints


def _global_frames(p: np.ndarray) -> dict[str, np.ndarray]:
    """Per BVH joint the (F, 3, 3) global rotation, from (F, 13, 3) positions in BVH axes."""
    j = lambda n: p[:, _J[n]]  # noqa: E731
    pelvis = 0.5 * (j("r_hip") + j("l_hip"))
    chest_p = 0.5 * (j("r_shoulder") + j("l_shoulder"))
    ex, ey = np.array([1.0, 0, 0]), np.array([0, 1.0, 0])
    hip_line = j("l_hip") - j("r_hip")
    shoulder_line = j("l_shoulder") - j("r_shoulder")
    up = chest_p - pelvis
    g = {}
    # Pelvis: x along the hips' line (to the subject's left), y towards the chest.
    g["Hips"] = _frame(hip_line, up, ex, ey)
    # Spine: y along pelvis -> chest, turned by the shoulders' line; Chest: x along that line.
    g["Spine"] = _frame(up, shoulder_line, ey, ex)
    g["Chest"] = _frame(shoulder_line, up, ex, ey)
    g["Neck"] = _frame(j("head") - chest_p, g["Chest"][..., 0], ey, ex)
    g["Head"] = g["Neck"]
    for side, sign in (("Right", -1.0), ("Left", 1.0)):
        s = side[0].lower()
        upper = _unit(j(f"{s}_elbow") - j(f"{s}_shoulder"))
        lower = _unit(j(f"{s}_wrist") - j(f"{s}_elbow"))
        # Elbow hinge at rest (T-pose, forearm bent forward): +Y for the right arm, -Y for the left.
        hinge_rest = np.array([0, -sign, 0.0])
        fallback = g["Chest"] @ hinge_rest
        hinge = np.cross(upper, lower) + 0.1 * fallback
        bone_rest = np.array([sign, 0, 0.0])
        g[f"{side}Arm"] = _frame(upper, hinge, bone_rest, hinge_rest)
        g[f"{side}ForeArm"] = _frame(lower, hinge, bone_rest, hinge_rest)
        g[f"{side}Hand"] = g[f"{side}ForeArm"]
    for side in ("Right", "Left"):
        s = side[0].lower()
        upper = _unit(j(f"{s}_knee") - j(f"{s}_hip"))
        lower = _unit(j(f"{s}_foot") - j(f"{s}_knee"))
        # Knee hinge at rest (legs down, shin bent back): +X for both legs.
        fallback = g["Hips"] @ ex
        hinge = np.cross(upper, lower) + 0.1 * fallback
        g[f"{side}UpLeg"] = _frame(upper, hinge, -ey, ex)
        g[f"{side}Leg"] = _frame(lower, hinge, -ey, ex)
        g[f"{side}Foot"] = g[f"{side}Leg"]
    return g


def matrix_to_euler_zyx(r: np.ndarray) -> np.ndarray:
    """(..., 3) angles in degrees (z, y, x) with r = Rz @ Ry @ Rx."""
    sy = -r[..., 2, 0]
    y = np.arcsin(np.clip(sy, -1.0, 1.0))
    cy = np.sqrt(r[..., 0, 0] ** 2 + r[..., 1, 0] ** 2)
    lock = cy < 1e-9
    z = np.where(lock, np.arctan2(-r[..., 0, 1], r[..., 1, 1]), np.arctan2(r[..., 1, 0], r[..., 0, 0]))
    x = np.where(lock, 0.0, np.arctan2(r[..., 2, 1], r[..., 2, 2]))
    return np.rad2deg(np.stack([z, y, x], axis=-1))


def forward_kinematics(joints: list[_Joint], root_cm: np.ndarray, local: np.ndarray) -> np.ndarray:
    """(F, J, 3) global positions (cm) of the hierarchy from root positions and local rotations."""
    n = len(joints)
    pos = np.zeros((len(root_cm), n, 3))
    rot = np.zeros((len(root_cm), n, 3, 3))
    for i, jt in enumerate(joints):
        if jt.parent < 0:
            pos[:, i], rot[:, i] = root_cm, local[:, i]
        else:
            rot[:, i] = rot[:, jt.parent] @ local[:, i]
            pos[:, i] = pos[:, jt.parent] + rot[:, jt.parent] @ jt.offset
    return pos


def solve(resampled: Resampled) -> tuple[list[_Joint], np.ndarray, np.ndarray, dict]:
    """The hierarchy, root positions (K, 3) cm and local rotations (K, J, 3, 3) of a track."""
    lengths = bone_lengths(resampled.track.joints_m)
    joints = _hierarchy(lengths)
    filled = resampled.joints_m(fill=True)
    never = np.isnan(filled).any(axis=(0, 2))
    # A limb joint never found hangs straight down from the joint above it, at the default
    # length (its bone has no rotation to solve); the torso's joints cannot be made up.
    hung = []
    for name, (parent, bone) in _LIMB_PARENT.items():
        if never[_J[name]] and not np.isnan(filled[:, _J[parent]]).any():
            filled[:, _J[name]] = filled[:, _J[parent]] + [0.0, 0.0, -lengths[bone]]
            never[_J[name]] = False
            hung.append(name)
    if never.any():
        raise ExportError(f"person {resampled.track.person_id} never shows joint(s) "
                          + ", ".join(np.array(JOINT_NAMES)[never]) + ": BVH needs every joint at least once")
    p = world_to_bvh(filled)
    g = _global_frames(p)
    index = {jt.name: i for i, jt in enumerate(joints)}
    local = np.zeros((len(p), len(joints), 3, 3))
    for jt in joints:
        i = index[jt.name]
        local[:, i] = g[jt.name] if jt.parent < 0 else np.swapaxes(g[joints[jt.parent].name], -1, -2) @ g[jt.name]
    root = 0.5 * (p[:, _J["r_hip"]] + p[:, _J["l_hip"]])
    return joints, root, local, lengths, hung


def _format_hierarchy(joints: list[_Joint]) -> list[str]:
    children = {i: [k for k, c in enumerate(joints) if c.parent == i] for i in range(len(joints))}
    rot = " ".join(f"{a}rotation" for a in ROTATION_ORDER)
    out = ["HIERARCHY"]

    def emit(i: int, depth: int) -> None:
        jt, pad = joints[i], "  " * depth
        out.append(f"{pad}{'ROOT' if jt.parent < 0 else 'JOINT'} {jt.name}")
        out.append(pad + "{")
        out.append(f"{pad}  OFFSET {jt.offset[0]:.6f} {jt.offset[1]:.6f} {jt.offset[2]:.6f}")
        out.append(f"{pad}  CHANNELS 6 Xposition Yposition Zposition {rot}" if jt.parent < 0
                   else f"{pad}  CHANNELS 3 {rot}")
        for c in children[i]:
            emit(c, depth + 1)
        if jt.end_site is not None:
            e = jt.end_site
            out.extend([f"{pad}  End Site", pad + "  {", f"{pad}    OFFSET {e[0]:.6f} {e[1]:.6f} {e[2]:.6f}", pad + "  }"])
        out.append(pad + "}")

    emit(0, 0)
    return out


def joint_positions_m(joints: list[_Joint], root_cm: np.ndarray, local: np.ndarray) -> np.ndarray:
    """(K, 13, 3) world positions of voxmocap's joints in the solved skeleton."""
    pos = forward_kinematics(joints, root_cm, local)
    index = {jt.name: i for i, jt in enumerate(joints)}
    return bvh_to_world(pos[:, [index[BVH_JOINT_OF[n]] for n in JOINT_NAMES]])


def write_bvh(resampled: Resampled, path: str | os.PathLike, marks: bool = True) -> BvhExport:
    """Writes one person's track as BVH (and, with marks, the side file of filled frames)."""
    path = Path(path)
    joints, root, local, lengths, hung = solve(resampled)
    angles = matrix_to_euler_zyx(local)
    # Continuous angles over time (a turn through 180 degrees keeps counting).
    angles = np.rad2deg(np.unwrap(np.deg2rad(angles), axis=0))
    lines = _format_hierarchy(joints)
    lines += ["MOTION", f"Frames: {len(root)}", f"Frame Time: {resampled.frame_time_us / 1e6:.9f}"]
    for k in range(len(root)):
        values = list(root[k]) + list(angles[k].reshape(-1))
        lines.append(" ".join(f"{v:.6f}" for v in values))
    path.write_text("\n".join(lines) + "\n")

    exported = joint_positions_m(joints, root, local)
    measured = resampled.joints_m(fill=False)
    d = np.linalg.norm(exported - measured, axis=-1) * 1e3
    residual = {}
    if np.isfinite(d).any():
        residual = {"median": float(np.nanmedian(d)), "p95": float(np.nanpercentile(d, 95)), "max": float(np.nanmax(d))}
    have = ~resampled.filled
    filled_joints = int(np.isnan(measured[have]).any(axis=-1).sum())
    marks_path = None
    if marks:
        marks_path = path.with_name(path.name + ".frames.csv")
        write_marks(resampled, marks_path)
    return BvhExport(path, resampled.track.person_id, len(root), resampled.frame_time_us / 1e6,
                     int(resampled.filled.sum()), filled_joints, lengths, residual, marks_path, hung)


def write_marks(resampled: Resampled, path: Path) -> None:
    """Which grid frames came from a frame set and which were filled."""
    t = resampled.track
    with path.open("w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["bvh_frame", "timestamp_us", "source_frame", "filled"])
        for k, (stamp, src) in enumerate(zip(resampled.timestamps_us, resampled.source)):
            w.writerow([k, int(round(stamp)), int(t.frames[src]) if src >= 0 else "", int(src < 0)])
