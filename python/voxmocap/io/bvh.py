"""BVH motion files: a reader for any hierarchy, and the skeletal motion they hold.

A BVH file has a HIERARCHY section (nested ROOT / JOINT / End Site blocks, each with an
OFFSET and, except End Sites, a CHANNELS line) and a MOTION section (a frame count, a frame
time and one line of channel values per frame). This reader takes any channel order, 3 or
6 channels (or any subset of the six) on any joint, several ROOT blocks, and any unit.

Conventions of the result (:class:`Motion`), which the DeepMimic reader shares:

- Joints are in file order (depth first); ``parents[j] < j``, -1 for a root. Every End
  Site becomes a joint of its own (``end_site[j]`` is True, named ``<parent>_End``, or
  ``<parent>_End2``... when a joint has several), with no channels: its rotation is the
  identity and its translation its offset.
- ``rotations[f, j]`` is joint j's local rotation matrix (parent frame from joint frame)
  in frame f; rotation channels are degrees and compose in the listed order
  (``Zrotation Yrotation Xrotation`` gives ``Rz @ Ry @ Rx``), as BVH writers intend.
- ``translations[f, j]`` is joint j's local translation: its OFFSET, with every axis that
  has a position channel replaced by that channel's value (for a root with position
  channels that is its position in the file's world; the OFFSET of such a root is ignored
  on those axes, which is what MotionBuilder, Blender and CMU's converters agree on).
- Lengths stay in the file's units and axes stay the file's axes (most BVH files are Y up):
  :mod:`voxmocap.studio.retarget` detects both.

Malformed input raises :class:`BvhError` (a ValueError) whose message names the line.
"""

from __future__ import annotations

import dataclasses
import math
import os
from pathlib import Path

import numpy as np

__all__ = ["BvhError", "Motion", "read_bvh", "parse_bvh", "euler_to_matrix",
           "matrix_to_quaternion", "quaternion_to_matrix"]


# Beyond these a file is broken, not a capture: a skeleton of a few hundred joints takes a few
# tens of kB, frame times are 1/24 to 1/480 s, and a 512 MB file is hours at 120 fps.
MAX_HIERARCHY_CHARS = 4 << 20
MAX_FRAME_TIME_S = 1.0
MAX_BVH_BYTES = 512 << 20


class BvhError(ValueError):
    """A malformed BVH file; ``line`` is the 1-based line number the problem was found at."""

    def __init__(self, message: str, line: int | None = None, source: str | None = None):
        where = f"{source}: " if source else ""
        if line is not None:
            where += f"line {line}: "
        super().__init__(where + message)
        self.line = line
        self.source = source


_AXES = {"X": 0, "Y": 1, "Z": 2}
_CHANNELS = {f"{a}{kind}": (kind, i) for a, i in _AXES.items() for kind in ("position", "rotation")}


# ----------------------------------------------------------------------------------------
# Rotation helpers (numpy, vectorised over leading dimensions)

def _axis_rotation(axis: int, angle_rad: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) about coordinate axis 0/1/2 by the given angles."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    out = np.zeros(angle_rad.shape + (3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    out[..., axis, axis] = 1.0
    out[..., i, i] = c
    out[..., j, j] = c
    out[..., i, j] = -s
    out[..., j, i] = s
    return out


def euler_to_matrix(angles_deg: np.ndarray, order: str) -> np.ndarray:
    """Rotation matrices for angles (..., len(order)) in degrees, composed in ``order``.

    ``order`` is a string of axes such as ``"ZYX"``: the result is ``Rz @ Ry @ Rx``
    (BVH's convention for ``Zrotation Yrotation Xrotation``)."""
    angles = np.deg2rad(np.asarray(angles_deg, dtype=np.float64))
    out = np.broadcast_to(np.eye(3), angles.shape[:-1] + (3, 3)).copy()
    for k, axis in enumerate(order):
        out = out @ _axis_rotation(_AXES[axis.upper()], angles[..., k])
    return out


def matrix_to_quaternion(matrix: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4) as (w, x, y, z), w >= 0, from rotation matrices (..., 3, 3)."""
    m = np.asarray(matrix, dtype=np.float64)
    m00, m11, m22 = m[..., 0, 0], m[..., 1, 1], m[..., 2, 2]
    # Four times the squares of w, x, y, z; divide by the largest for stability.
    cand = np.stack([1 + m00 + m11 + m22, 1 + m00 - m11 - m22,
                     1 - m00 + m11 - m22, 1 - m00 - m11 + m22], axis=-1)
    best = np.argmax(cand, axis=-1)
    r = np.sqrt(np.maximum(np.take_along_axis(cand, best[..., None], -1)[..., 0], 1e-300))
    inv = 0.5 / r
    a, b, c = (m[..., 2, 1] - m[..., 1, 2]) * inv, (m[..., 0, 2] - m[..., 2, 0]) * inv, \
        (m[..., 1, 0] - m[..., 0, 1]) * inv
    d, e, g = (m[..., 0, 1] + m[..., 1, 0]) * inv, (m[..., 0, 2] + m[..., 2, 0]) * inv, \
        (m[..., 1, 2] + m[..., 2, 1]) * inv
    h = 0.5 * r
    cases = [best == 0, best == 1, best == 2, best == 3]
    q = np.stack([np.select(cases, [h, a, b, c]), np.select(cases, [a, h, d, e]),
                  np.select(cases, [b, d, h, g]), np.select(cases, [c, e, g, h])], axis=-1)
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., :1] < 0, -q, q)


def quaternion_to_matrix(quat: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) from quaternions (..., 4) as (w, x, y, z); normalises."""
    q = np.asarray(quat, dtype=np.float64)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    out = np.empty(q.shape[:-1] + (3, 3))
    out[..., 0, 0] = 1 - 2 * (y * y + z * z)
    out[..., 0, 1] = 2 * (x * y - w * z)
    out[..., 0, 2] = 2 * (x * z + w * y)
    out[..., 1, 0] = 2 * (x * y + w * z)
    out[..., 1, 1] = 1 - 2 * (x * x + z * z)
    out[..., 1, 2] = 2 * (y * z - w * x)
    out[..., 2, 0] = 2 * (x * z - w * y)
    out[..., 2, 1] = 2 * (y * z + w * x)
    out[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return out


# ----------------------------------------------------------------------------------------
# The motion structure

@dataclasses.dataclass
class Motion:
    """Skeletal motion: a joint hierarchy and per-frame local transforms (numpy, copies).

    Attributes:
        names: joint names, J of them (End Sites included, see ``end_site``).
        parents: (J,) int, parent index or -1; ``parents[j] < j``.
        offsets: (J, 3) rest offsets from the parent joint, in the file's units.
        rotations: (F, J, 3, 3) local rotation matrices (parent from joint).
        translations: (F, J, 3) local translations (offset, or the position channels).
        frame_time: seconds between frames.
        end_site: (J,) bool, True for End Sites (no channels).
        channels: per joint, the channel names as in the file (empty for End Sites).
        source: where the motion came from (a path or a description).
        kind: "bvh" or "deepmimic"; readers may add facts in ``info``.
    """

    names: list[str]
    parents: np.ndarray
    offsets: np.ndarray
    rotations: np.ndarray
    translations: np.ndarray
    frame_time: float
    end_site: np.ndarray
    channels: list[tuple[str, ...]] = dataclasses.field(default_factory=list)
    source: str = ""
    kind: str = "bvh"
    info: dict = dataclasses.field(default_factory=dict)

    @property
    def num_frames(self) -> int:
        return int(self.rotations.shape[0])

    @property
    def num_joints(self) -> int:
        return len(self.names)

    @property
    def fps(self) -> float:
        return 1.0 / self.frame_time

    @property
    def duration_s(self) -> float:
        return max(self.num_frames - 1, 0) * self.frame_time

    @property
    def root_translation(self) -> np.ndarray:
        """(F, 3) local translation of the first root: its position in the file's world."""
        return self.translations[:, 0]

    def quaternions(self) -> np.ndarray:
        """(F, J, 4) local rotations as unit quaternions (w, x, y, z), w >= 0."""
        return matrix_to_quaternion(self.rotations)

    def index(self, name: str) -> int:
        """Index of the first joint of that name; KeyError if none."""
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(f"no joint named {name!r} in {self.source or 'motion'}") from None

    def children(self, j: int) -> list[int]:
        return [int(c) for c in np.flatnonzero(self.parents == j)]

    def global_transforms(self, frames=None) -> tuple[np.ndarray, np.ndarray]:
        """Forward kinematics: world rotations (F, J, 3, 3) and positions (F, J, 3).

        Positions are in the file's units and axes. ``frames`` selects frames (an index
        array or slice) before the computation."""
        rot = self.rotations if frames is None else self.rotations[frames]
        trans = self.translations if frames is None else self.translations[frames]
        return _forward_kinematics(self.parents, rot, trans)

    def global_positions(self, frames=None) -> np.ndarray:
        """(F, J, 3) world joint positions in the file's units (see global_transforms)."""
        return self.global_transforms(frames)[1]

    def rest_positions(self) -> np.ndarray:
        """(J, 3) joint positions of the rest pose (all rotations identity, offsets)."""
        pos = np.zeros((self.num_joints, 3))
        for j, p in enumerate(self.parents):
            pos[j] = self.offsets[j] + (pos[p] if p >= 0 else 0.0)
        return pos

    def select_frames(self, frames) -> "Motion":
        """A copy holding only the given frames (frame_time unchanged)."""
        return dataclasses.replace(self, rotations=self.rotations[frames].copy(),
                                   translations=self.translations[frames].copy(),
                                   info=dict(self.info))


def _forward_kinematics(parents: np.ndarray, rot: np.ndarray, trans: np.ndarray):
    """Vectorised over frames; one step per joint in hierarchy order."""
    glob_r = np.empty_like(rot)
    glob_p = np.empty_like(trans)
    for j, p in enumerate(parents):
        if p < 0:
            glob_r[:, j] = rot[:, j]
            glob_p[:, j] = trans[:, j]
        else:
            glob_r[:, j] = glob_r[:, p] @ rot[:, j]
            glob_p[:, j] = glob_p[:, p] + np.einsum("fab,fb->fa", glob_r[:, p], trans[:, j])
    return glob_r, glob_p


# ----------------------------------------------------------------------------------------
# Parsing

class _Tokens:
    """The hierarchy's tokens with their line numbers."""

    def __init__(self, lines: list[str], start: int, source: str):
        self.items: list[tuple[str, int]] = []
        self.source = source
        self.last_line = start
        for n, line in enumerate(lines, start=1):
            if n < start:
                continue
            self.last_line = n
            for tok in line.replace("{", " { ").replace("}", " } ").split():
                self.items.append((tok, n))
        self.pos = 0

    def error(self, message: str, line: int | None = None) -> BvhError:
        return BvhError(message, line if line is not None else self.line(), self.source)

    def line(self) -> int:
        if self.pos < len(self.items):
            return self.items[self.pos][1]
        return self.last_line

    def peek(self) -> str | None:
        return self.items[self.pos][0] if self.pos < len(self.items) else None

    def next(self, what: str) -> tuple[str, int]:
        if self.pos >= len(self.items):
            raise self.error(f"unexpected end of file, expected {what}")
        tok = self.items[self.pos]
        self.pos += 1
        return tok

    def expect(self, word: str) -> int:
        tok, line = self.next(repr(word))
        if tok.upper() != word.upper():
            raise self.error(f"expected {word!r}, found {tok!r}", line)
        return line

    def number(self, what: str) -> float:
        tok, line = self.next(what)
        try:
            value = float(tok)
        except ValueError:
            raise self.error(f"bad number {tok!r} for {what}", line) from None
        if not math.isfinite(value):
            raise self.error(f"non-finite {what} {tok!r}", line)
        return value


def parse_bvh(text: str, source: str = "<string>") -> Motion:
    """Parse BVH text (see the module docstring); raises BvhError on malformed input."""
    lines = text.splitlines()
    # Locate the sections.
    first = next((n for n, l in enumerate(lines, 1) if l.strip()), None)
    if first is None:
        raise BvhError("empty file", 1, source)
    if lines[first - 1].split()[0].upper() != "HIERARCHY":
        raise BvhError(f"expected HIERARCHY, found {lines[first - 1].strip()[:40]!r}", first, source)
    motion_line = next((n for n, l in enumerate(lines, 1)
                        if l.strip().upper().startswith("MOTION")), None)
    hier_lines = lines if motion_line is None else lines[: motion_line - 1]
    hier_chars = sum(len(l) for l in hier_lines)
    if hier_chars > MAX_HIERARCHY_CHARS:
        raise BvhError(f"the HIERARCHY is {hier_chars} characters long, more than the limit of "
                       f"{MAX_HIERARCHY_CHARS}", first, source)
    toks = _Tokens(hier_lines, first + 1, source)

    names: list[str] = []
    parents: list[int] = []
    offsets: list[tuple[float, float, float]] = []
    channels: list[tuple[str, ...]] = []
    end_site: list[bool] = []

    def parse_offset() -> tuple[float, float, float]:
        toks.expect("OFFSET")
        return tuple(toks.number("OFFSET value") for _ in range(3))  # type: ignore[return-value]

    def parse_joint(name: str, parent: int) -> None:
        index = len(names)
        names.append(name)
        parents.append(parent)
        end_site.append(False)
        toks.expect("{")
        offsets.append(parse_offset())
        chans: tuple[str, ...] = ()
        if (toks.peek() or "").upper() == "CHANNELS":
            _, line = toks.next("CHANNELS")
            tok, cline = toks.next("channel count")
            try:
                count = int(tok)
            except ValueError:
                raise toks.error(f"bad channel count {tok!r}", cline) from None
            if count < 0 or count > 6:
                raise toks.error(f"channel count {count} is not in 0..6", cline)
            got = []
            for _ in range(count):
                ch, chl = toks.next("a channel name")
                key = ch[0].upper() + ch[1:].lower() if ch else ch
                if key not in _CHANNELS:
                    raise toks.error(f"unknown channel {ch!r} (joint {name!r})", chl)
                if key in got:
                    raise toks.error(f"channel {ch!r} repeated (joint {name!r})", chl)
                if chl != line:
                    raise toks.error(f"CHANNELS {count} of joint {name!r} lists fewer channels", line)
                got.append(key)
            chans = tuple(got)
        channels.append(chans)
        n_end = 0
        while True:
            tok, line = toks.next("'}' closing joint " + repr(name))
            upper = tok.upper()
            if tok == "}":
                return
            if upper == "JOINT":
                child, _ = _name_after(toks, line)
                parse_joint(child, index)
            elif upper == "END":
                word, wl = toks.next("'Site'")
                if word.upper() != "SITE":
                    raise toks.error(f"expected 'End Site', found 'End {word}'", wl)
                n_end += 1
                names.append(f"{name}_End" + (str(n_end) if n_end > 1 else ""))
                parents.append(index)
                end_site.append(True)
                channels.append(())
                toks.expect("{")
                offsets.append(parse_offset())
                toks.expect("}")
            else:
                raise toks.error(f"unexpected {tok!r} in joint {name!r}", line)

    while toks.peek() is not None:
        tok, line = toks.next("ROOT")
        if tok.upper() != "ROOT":
            raise toks.error(f"expected ROOT, found {tok!r}", line)
        name, _ = _name_after(toks, line)
        parse_joint(name, -1)
    if not names:
        raise BvhError("no ROOT in HIERARCHY", toks.line(), source)
    if motion_line is None:
        raise BvhError("no MOTION section (file truncated?)", len(lines) or 1, source)

    # MOTION header.
    n = motion_line + 1
    n_frames, n = _header_value(lines, n, "Frames", source, int)
    frame_time, n = _header_value(lines, n, "Frame Time", source, float)
    if not (math.isfinite(frame_time) and 0 < frame_time <= MAX_FRAME_TIME_S):
        raise BvhError(f"Frame Time must be in (0, {MAX_FRAME_TIME_S:g}] s, got {frame_time}", n - 1, source)
    if n_frames < 0:
        raise BvhError(f"negative frame count {n_frames}", n - 2, source)

    n_channels = sum(len(c) for c in channels)
    # The frame lines are counted first and the array sized by them, not by the declared
    # count; each line is parsed into its row (no list of every token: a 100 MB file of
    # tokens took 5 GB that way).
    data_lines = [k + 1 for k in range(n - 1, len(lines)) if lines[k].strip()]
    if len(data_lines) > n_frames:
        raise BvhError(f"more frame lines than the {n_frames} declared", data_lines[n_frames], source)
    if len(data_lines) < n_frames:
        raise BvhError(f"truncated MOTION: {n_frames} frames declared, {len(data_lines)} found",
                       len(lines), source)
    data = np.empty((n_frames, n_channels), dtype=np.float64)
    for f, ln in enumerate(data_lines):
        parts = lines[ln - 1].split()
        if len(parts) != n_channels:
            raise BvhError(f"frame {f} has {len(parts)} values, "
                           f"the hierarchy has {n_channels} channels", ln, source)
        try:
            data[f] = [float(tok) for tok in parts]
        except ValueError:
            tok = next(t for t in parts if not _is_number(t))
            raise BvhError(f"bad number {tok!r} in frame {f}", ln, source) from None
    if not np.all(np.isfinite(data)):
        f = int(np.flatnonzero(~np.all(np.isfinite(data), axis=1))[0])
        raise BvhError(f"non-finite value in frame {f}", data_lines[f], source)

    return _build_motion(names, parents, offsets, channels, end_site, data, frame_time, source)


def _is_number(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def _name_after(toks: _Tokens, line: int) -> tuple[str, int]:
    """The joint name: the rest of the ROOT/JOINT line up to an opening brace."""
    parts = []
    while toks.pos < len(toks.items) and toks.items[toks.pos][1] == line \
            and toks.items[toks.pos][0] != "{":
        parts.append(toks.items[toks.pos][0])
        toks.pos += 1
    if not parts:
        raise toks.error("joint without a name", line)
    return " ".join(parts), line


def _header_value(lines, n, key, source, cast):
    while n <= len(lines) and not lines[n - 1].strip():
        n += 1
    if n > len(lines):
        raise BvhError(f"truncated MOTION: missing '{key}:'", len(lines), source)
    line = lines[n - 1].strip()
    head, sep, value = line.partition(":")
    if not sep or " ".join(head.split()).upper() != key.upper():
        raise BvhError(f"expected '{key}:', found {line[:40]!r}", n, source)
    try:
        return cast(value.strip()), n + 1
    except ValueError:
        raise BvhError(f"bad {key} value {value.strip()!r}", n, source) from None


def _build_motion(names, parents, offsets, channels, end_site, data, frame_time, source) -> Motion:
    n_frames, n_joints = data.shape[0], len(names)
    offsets_a = np.asarray(offsets, dtype=np.float64).reshape(n_joints, 3)
    rotations = np.broadcast_to(np.eye(3), (n_frames, n_joints, 3, 3)).copy()
    translations = np.broadcast_to(offsets_a, (n_frames, n_joints, 3)).copy()
    col = 0
    for j, chans in enumerate(channels):
        rot_axes, rot_cols = "", []
        for c, ch in enumerate(chans):
            kind, axis = _CHANNELS[ch]
            if kind == "position":
                translations[:, j, axis] = data[:, col + c]
            else:
                rot_axes += "XYZ"[axis]
                rot_cols.append(col + c)
        if rot_axes:
            rotations[:, j] = euler_to_matrix(data[:, rot_cols], rot_axes)
        col += len(chans)
    return Motion(names=list(names), parents=np.asarray(parents, dtype=np.int64),
                  offsets=offsets_a, rotations=rotations, translations=translations,
                  frame_time=float(frame_time), end_site=np.asarray(end_site, dtype=bool),
                  channels=list(channels), source=source, kind="bvh")


def read_bvh(path: str | os.PathLike) -> Motion:
    """Read a BVH file (see the module docstring). Raises BvhError, or OSError."""
    path = Path(path)
    size = path.stat().st_size
    if size > MAX_BVH_BYTES:
        raise BvhError(f"{size} bytes, more than the limit of {MAX_BVH_BYTES}", 1, str(path))
    with open(path, "r", encoding="utf-8", errors="replace") as f:
        text = f.read()
    return parse_bvh(text, source=str(path))
