"""DeepMimic humanoid3d motion clips (JSON), read into the same :class:`Motion` as BVH.

A clip is ``{"Loop": ..., "Frames": [[...], ...]}``; each frame is, in order: its duration
(s), the root position (m, DeepMimic's world is Y up), the root rotation (w, x, y, z) and
then, joint by joint in the character's order, a quaternion (w, x, y, z) for a spherical
joint or one angle (rad, about the joint's local Z) for a revolute one (knees, elbows);
fixed joints (wrists) take nothing. Each quaternion is the joint's local rotation.

The humanoid3d skeleton (15 joints; ``character_humanoid3d.txt`` of DeepMimic gives it) is
embedded below, so clips load without that file, e.g. those pip's pybullet ships in
``pybullet_data/data/motions/``. Its axes: X forward, Y up, Z to the character's right;
metres. Three End Sites are added for directions the clip implies but the joints lack:
``head`` (head centre above the neck), ``right_toe`` and ``left_toe`` (front of the foot box).
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np

from .bvh import Motion, quaternion_to_matrix, _axis_rotation

__all__ = ["DeepMimicError", "read_deepmimic", "parse_deepmimic", "HUMANOID3D_JOINTS",
           "pybullet_motions_dir", "load_character"]


class DeepMimicError(ValueError):
    """A malformed DeepMimic clip or character file."""


# A clip beyond this is broken, not long (the longest shipped clips are ~100 kB).
MAX_CLIP_BYTES = 256 << 20


# name, parent, joint type, offset from the parent (AttachX, AttachY, AttachZ), metres.
# From DeepMimic's character_humanoid3d.txt (Skeleton.Joints).
HUMANOID3D_JOINTS: tuple[tuple[str, int, str, tuple[float, float, float]], ...] = (
    ("root", -1, "none", (0.0, 0.0, 0.0)),
    ("chest", 0, "spherical", (0.0, 0.236151, 0.0)),
    ("neck", 1, "spherical", (0.0, 0.223894, 0.0)),
    ("right_hip", 0, "spherical", (0.0, 0.0, 0.084887)),
    ("right_knee", 3, "revolute", (0.0, -0.421546, 0.0)),
    ("right_ankle", 4, "spherical", (0.0, -0.40987, 0.0)),
    ("right_shoulder", 1, "spherical", (-0.02405, 0.2435, 0.18311)),
    ("right_elbow", 6, "revolute", (0.0, -0.274788, 0.0)),
    ("right_wrist", 7, "fixed", (0.0, -0.258947, 0.0)),
    ("left_hip", 0, "spherical", (0.0, 0.0, -0.084887)),
    ("left_knee", 9, "revolute", (0.0, -0.421546, 0.0)),
    ("left_ankle", 10, "spherical", (0.0, -0.40987, 0.0)),
    ("left_shoulder", 1, "spherical", (-0.02405, 0.2435, -0.18311)),
    ("left_elbow", 12, "revolute", (0.0, -0.274788, 0.0)),
    ("left_wrist", 13, "fixed", (0.0, -0.258947, 0.0)),
)

# End Sites: the head sphere's centre (BodyDefs "neck", AttachY 0.175) and the front of
# each foot box (BodyDefs "*_ankle": centre (0.045, -0.0225, 0), 0.177 long).
_END_SITES = (("head", "neck", (0.0, 0.175, 0.0)),
              ("right_toe", "right_ankle", (0.1335, -0.0225, 0.0)),
              ("left_toe", "left_ankle", (0.1335, -0.0225, 0.0)))

_PARAMS = {"none": 0, "spherical": 4, "revolute": 1, "fixed": 0}


def load_character(path: str | os.PathLike):
    """The skeleton of a DeepMimic character file, in HUMANOID3D_JOINTS' form."""
    try:
        with open(path, "r", encoding="utf-8") as f:
            data = json.load(f)
        joints = data["Skeleton"]["Joints"]
        out = []
        for k, j in enumerate(sorted(joints, key=lambda j: int(j["ID"]))):
            if int(j["ID"]) != k or int(j["Parent"]) >= k:
                raise DeepMimicError(f"{path}: joint {j.get('Name')!r}: IDs must count up, "
                                     "parents first")
            out.append((str(j["Name"]), int(j["Parent"]), str(j["Type"]),
                        (float(j["AttachX"]), float(j["AttachY"]), float(j["AttachZ"]))))
    except (KeyError, TypeError, json.JSONDecodeError) as exc:
        raise DeepMimicError(f"{path}: not a DeepMimic character file ({exc})") from exc
    for name, _, kind, _ in out:
        if kind not in _PARAMS:
            raise DeepMimicError(f"{path}: joint {name!r} has unknown type {kind!r}")
    return tuple(out)


def pybullet_motions_dir() -> Path | None:
    """pybullet_data's folder of DeepMimic clips, or None when pybullet is not installed."""
    try:
        import pybullet_data  # type: ignore[import-not-found]
    except ImportError:
        return None
    path = Path(pybullet_data.getDataPath()) / "data" / "motions"
    return path if path.is_dir() else None


def parse_deepmimic(data: dict, source: str = "<deepmimic>", joints=HUMANOID3D_JOINTS) -> Motion:
    """A Motion from a parsed clip (the JSON object); raises DeepMimicError."""
    if not isinstance(data, dict) or "Frames" not in data:
        raise DeepMimicError(f"{source}: no 'Frames' in the clip")
    if not isinstance(data["Frames"], list) or not all(
            isinstance(f, list) and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in f)
            for f in data["Frames"]):
        raise DeepMimicError(f"{source}: 'Frames' must be a list of frames of numbers")
    try:
        frames = np.asarray(data["Frames"], dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as exc:
        raise DeepMimicError(f"{source}: frames are not all numbers of one length ({exc})") \
            from exc
    width = 1 + 3 + 4 + sum(_PARAMS[t] for _, p, t, _ in joints if p >= 0)
    if frames.ndim != 2 or frames.shape[0] == 0 or frames.shape[1] != width:
        raise DeepMimicError(f"{source}: frames have shape {frames.shape}, "
                             f"expected (F, {width}) for this character")
    if not np.all(np.isfinite(frames)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(frames), axis=1))[0])
        raise DeepMimicError(f"{source}: non-finite value in frame {bad}")

    n_frames = frames.shape[0]
    names = [j[0] for j in joints] + [e[0] for e in _END_SITES]
    parents = [j[1] for j in joints] + [names.index(e[1]) for e in _END_SITES]
    offsets = np.array([j[3] for j in joints] + [e[2] for e in _END_SITES], dtype=np.float64)
    n_joints = len(names)
    rotations = np.broadcast_to(np.eye(3), (n_frames, n_joints, 3, 3)).copy()
    translations = np.broadcast_to(offsets, (n_frames, n_joints, 3)).copy()
    translations[:, 0] = frames[:, 1:4]
    rotations[:, 0] = quaternion_to_matrix(_checked_quat(frames[:, 4:8], source, "root"))
    col = 8
    channels: list[tuple[str, ...]] = [("position", "quaternion")]
    for j, (name, parent, kind, _) in enumerate(joints):
        if parent < 0:
            continue
        if kind == "spherical":
            rotations[:, j] = quaternion_to_matrix(_checked_quat(frames[:, col:col + 4], source, name))
            channels.append(("quaternion",))
        elif kind == "revolute":
            rotations[:, j] = _axis_rotation(2, frames[:, col])
            channels.append(("angle_z",))
        else:
            channels.append(())
        col += _PARAMS[kind]
    channels += [()] * len(_END_SITES)

    durations = frames[:, 0]
    steps = durations[:-1] if n_frames > 1 else durations
    frame_time = float(np.median(steps)) if steps.size else 0.0
    if not (frame_time > 0 and math.isfinite(frame_time)):
        raise DeepMimicError(f"{source}: frame durations must be positive")
    end_site = np.zeros(n_joints, dtype=bool)
    end_site[len(joints):] = True
    return Motion(names=names, parents=np.asarray(parents, dtype=np.int64), offsets=offsets,
                  rotations=rotations, translations=translations, frame_time=frame_time,
                  end_site=end_site, channels=channels, source=source, kind="deepmimic",
                  info={"loop": data.get("Loop"), "durations_s": durations,
                        "times_s": np.concatenate([[0.0], np.cumsum(durations[:-1])]),
                        "uniform": bool(np.allclose(steps, frame_time, rtol=1e-3, atol=1e-6)),
                        "units_m": 1.0, "up_axis": "Y"})


def _checked_quat(q: np.ndarray, source: str, name: str) -> np.ndarray:
    norm = np.linalg.norm(q, axis=-1)
    if np.any(norm < 1e-6):
        bad = int(np.flatnonzero(norm < 1e-6)[0])
        raise DeepMimicError(f"{source}: zero quaternion for joint {name!r} in frame {bad}")
    return q


def read_deepmimic(path: str | os.PathLike, character: str | os.PathLike | None = None) -> Motion:
    """Read a DeepMimic clip. ``character``: a character file whose skeleton replaces the
    embedded humanoid3d one (its End Sites are added only when it has the same joints)."""
    path = Path(path)
    size = path.stat().st_size
    if size > MAX_CLIP_BYTES:
        raise DeepMimicError(f"{path}: {size} bytes, more than the limit of {MAX_CLIP_BYTES}")
    try:
        with open(path, "r", encoding="utf-8") as f:
            data = json.load(f)
    except json.JSONDecodeError as exc:
        raise DeepMimicError(f"{path}: not JSON: {exc}") from exc
    except ValueError as exc:  # not UTF-8, or an integer of thousands of digits
        raise DeepMimicError(f"{path}: not a JSON text ({exc})") from exc
    joints = HUMANOID3D_JOINTS if character is None else load_character(character)
    if [j[0] for j in joints] != [j[0] for j in HUMANOID3D_JOINTS]:
        raise DeepMimicError(f"{character}: only the humanoid3d joint set is supported")
    return parse_deepmimic(data, source=str(path), joints=joints)
