"""The skeleton stream: JSON Lines, one line per frame set, what capture and
`voxmocap evaluate --save-skeletons` write and every exporter reads.

One line (a JSON object) per frame set, in time order:

    {"timestamp_us": 33333, "frame": 1, "sequence": "seq000", "sensors": ["xtion1", "xtion2"],
     "persons": [{"id": 1,
                  "joints": {"head": [0.01, -0.02, 1.62], ..., "l_foot": null},
                  "confidence": {"head": 0.93, ..., "l_foot": 0.0}}]}

- timestamp_us (int): the frame set's time in microseconds; frame (int): its index.
- sequence (str, optional): the sequence the frame set belongs to (datasets have several).
- sensors: the names of the sensors whose images made the frame set.
- persons: per person seen, its id and its 13 joints by name (voxmocap.skeleton.JOINT_NAMES),
  each [x, y, z] in world metres (Z up) or null where the joint was not found, and each
  joint's confidence in [0, 1] (the share of its weight in mean shift's final window).
  A person may leave joints out: they read as missing.

A capture killed mid-write leaves a last line without its end: the reader returns every
complete frame set and says how the file ended (StreamContents.truncated). Any other bad
line is an error naming the line.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Iterable

import numpy as np

from voxmocap.skeleton import JOINT_NAMES, NUM_JOINTS

_JOINT_INDEX = {name: i for i, name in enumerate(JOINT_NAMES)}


class StreamError(ValueError):
    """A malformed skeleton stream; the message names the file and the line."""


@dataclass
class PersonSkeleton:
    id: int
    joints_m: np.ndarray                  # (13, 3) world metres, NaN where missing
    confidence: np.ndarray                # (13,) in [0, 1], 0 where missing

    @property
    def found(self) -> np.ndarray:
        return ~np.isnan(self.joints_m).any(axis=1)


@dataclass
class SkeletonFrame:
    timestamp_us: int
    frame: int
    persons: list[PersonSkeleton] = field(default_factory=list)
    sensors: list[str] = field(default_factory=list)
    sequence: str | None = None

    def person(self, person_id: int) -> PersonSkeleton | None:
        return next((p for p in self.persons if p.id == person_id), None)


@dataclass
class StreamContents:
    frames: list[SkeletonFrame]
    truncated: bool = False               # the last line was cut (and left out)
    truncated_line: int | None = None     # its 1-based line number
    path: str | None = None

    @property
    def message(self) -> str | None:
        """What to tell the user about a cut file, None for a complete one."""
        if not self.truncated:
            return None
        return (f"{self.path}: line {self.truncated_line} is cut short (a capture stopped mid-write); "
                f"read the {len(self.frames)} complete frame sets before it")

    def sequences(self) -> list[str | None]:
        seen: dict[str | None, None] = {}
        for f in self.frames:
            seen.setdefault(f.sequence)
        return list(seen)

    def person_ids(self) -> list[int]:
        return sorted({p.id for f in self.frames for p in f.persons})


def person_from_arrays(person_id: int, joints_m: np.ndarray, confidence: np.ndarray | None = None,
                       found: np.ndarray | None = None) -> PersonSkeleton:
    """A person from the pipeline's arrays: (13, 3) positions, (13,) confidences and, optionally,
    which joints were found (the others become missing)."""
    joints = np.array(joints_m, dtype=np.float64).reshape(NUM_JOINTS, 3)
    conf = np.zeros(NUM_JOINTS) if confidence is None else np.array(confidence, dtype=np.float64).reshape(NUM_JOINTS)
    if found is not None:
        joints[~np.asarray(found, dtype=bool)] = np.nan
    missing = np.isnan(joints).any(axis=1)
    joints[missing] = np.nan
    conf = np.where(missing | ~np.isfinite(conf), 0.0, conf)
    return PersonSkeleton(int(person_id), joints, conf)


# ----------------------------------------------------------------------------------------
# Writing

def _round(v: float, digits: int) -> float:
    return float(round(float(v), digits))


def frame_to_dict(frame: SkeletonFrame, digits: int = 6) -> dict:
    out: dict = {"timestamp_us": int(frame.timestamp_us), "frame": int(frame.frame)}
    if frame.sequence is not None:
        out["sequence"] = str(frame.sequence)
    out["sensors"] = [str(s) for s in frame.sensors]
    persons = []
    for p in frame.persons:
        joints, conf = {}, {}
        for j, name in enumerate(JOINT_NAMES):
            xyz = p.joints_m[j]
            if np.all(np.isfinite(xyz)):
                joints[name] = [_round(v, digits) for v in xyz]
                c = float(p.confidence[j])
                conf[name] = _round(c, 4) if math.isfinite(c) else 0.0
            else:
                joints[name] = None
                conf[name] = 0.0
        persons.append({"id": int(p.id), "joints": joints, "confidence": conf})
    out["persons"] = persons
    return out


def frame_to_line(frame: SkeletonFrame) -> str:
    return json.dumps(frame_to_dict(frame), separators=(",", ":")) + "\n"


class SkeletonStreamWriter:
    """Appends frame sets to a JSON Lines file, one flushed line each, so that a reader
    (or a capture stopped at any moment) finds whole lines and at most one cut one."""

    def __init__(self, path: str | os.PathLike | IO[str]):
        if hasattr(path, "write"):
            self._file, self._own = path, False
            self.path = getattr(path, "name", "<stream>")
        else:
            self.path = str(path)
            self._file, self._own = open(path, "w", encoding="utf-8", newline="\n"), True
        self.frames_written = 0

    def write(self, frame: SkeletonFrame) -> None:
        self._file.write(frame_to_line(frame))
        self._file.flush()
        self.frames_written += 1

    def close(self) -> None:
        if self._own:
            self._file.close()

    def __enter__(self) -> "SkeletonStreamWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def write_skeleton_stream(path: str | os.PathLike, frames: Iterable[SkeletonFrame]) -> int:
    with SkeletonStreamWriter(path) as w:
        for f in frames:
            w.write(f)
        return w.frames_written


# ----------------------------------------------------------------------------------------
# Reading

def _number(value, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{what} must be a number, got {value!r}")
    return float(value)


def frame_from_dict(d: dict) -> SkeletonFrame:
    """A frame set from the parsed form of one line; ValueError names the bad field."""
    if not isinstance(d, dict):
        raise ValueError("a line must be a JSON object")
    for key in ("timestamp_us", "frame", "persons"):
        if key not in d:
            raise ValueError(f"missing key '{key}'")
    for key in ("timestamp_us", "frame"):
        if isinstance(d[key], bool) or not isinstance(d[key], int):
            raise ValueError(f"{key} must be an integer, got {d[key]!r}")
    sequence = d.get("sequence")
    if sequence is not None and not isinstance(sequence, str):
        raise ValueError(f"sequence must be a string, got {sequence!r}")
    sensors = d.get("sensors", [])
    if not isinstance(sensors, list) or not all(isinstance(s, str) for s in sensors):
        raise ValueError("sensors must be a list of names")
    if not isinstance(d["persons"], list):
        raise ValueError("persons must be a list")
    persons = []
    for i, p in enumerate(d["persons"]):
        where = f"persons[{i}]"
        if not isinstance(p, dict) or "id" not in p or "joints" not in p:
            raise ValueError(f"{where} needs an id and joints")
        if isinstance(p["id"], bool) or not isinstance(p["id"], int):
            raise ValueError(f"{where}.id must be an integer, got {p['id']!r}")
        joints = np.full((NUM_JOINTS, 3), np.nan)
        conf = np.zeros(NUM_JOINTS)
        if not isinstance(p["joints"], dict):
            raise ValueError(f"{where}.joints must be an object of joint name -> [x, y, z] or null")
        for name, xyz in p["joints"].items():
            if name not in _JOINT_INDEX:
                raise ValueError(f"{where}.joints: unknown joint '{name}' (known: {', '.join(JOINT_NAMES)})")
            if xyz is None:
                continue
            if not isinstance(xyz, list) or len(xyz) != 3:
                raise ValueError(f"{where}.joints.{name} must be [x, y, z] or null")
            v = [_number(c, f"{where}.joints.{name}") for c in xyz]
            if not all(math.isfinite(c) for c in v):
                raise ValueError(f"{where}.joints.{name} must be finite")
            joints[_JOINT_INDEX[name]] = v
        c_in = p.get("confidence", {})
        if not isinstance(c_in, dict):
            raise ValueError(f"{where}.confidence must be an object of joint name -> number")
        for name, c in c_in.items():
            if name not in _JOINT_INDEX:
                raise ValueError(f"{where}.confidence: unknown joint '{name}' (known: {', '.join(JOINT_NAMES)})")
            c = _number(c, f"{where}.confidence.{name}")
            if not 0.0 <= c <= 1.0:
                raise ValueError(f"{where}.confidence.{name} must lie in [0, 1], got {c}")
            conf[_JOINT_INDEX[name]] = c
        conf[np.isnan(joints).any(axis=1)] = 0.0
        persons.append(PersonSkeleton(int(p["id"]), joints, conf))
    return SkeletonFrame(int(d["timestamp_us"]), int(d["frame"]), persons, list(sensors), sequence)


def parse_skeleton_stream(text: str, source: str = "<string>") -> StreamContents:
    lines = text.split("\n")
    # A file that ends with its newline splits into a last empty piece: nothing was cut.
    ends_clean = lines[-1] == ""
    if ends_clean:
        lines = lines[:-1]
    frames: list[SkeletonFrame] = []
    for n, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        last = n == len(lines)
        try:
            parsed = json.loads(line)
        except json.JSONDecodeError as e:
            if last and not ends_clean:
                return StreamContents(frames, True, n, source)
            raise StreamError(f"{source}: line {n}: not valid JSON ({e})") from None
        try:
            frames.append(frame_from_dict(parsed))
        except ValueError as e:
            raise StreamError(f"{source}: line {n}: {e}") from None
    # A line cut anywhere but after its closing brace is not JSON; one that parses whole
    # but lacks its newline is complete.
    return StreamContents(frames, False, None, source)


def read_skeleton_stream(path: str | os.PathLike) -> StreamContents:
    """Every complete frame set of a JSON Lines file (see the module's docstring)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise StreamError(f"{path}: not a text file") from None
    return parse_skeleton_stream(text, str(path))
