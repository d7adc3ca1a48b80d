"""The dataset folder: what the studio writes and every later stage reads.

    dataset.json                      format, sensors, frame rate, joints, sequences, provenance
    rig.json                          the calibration (voxmocap.io.rig)
    background/<sensor>/NNNNNN.png    frames of the empty scene (16-bit PNG, mm)
    <sequence>/depth/<sensor>/NNNNNN.png
    <sequence>/labels/<sensor>/NNNNNN.png   optional per-pixel body-part ids (8-bit PNG)
    <sequence>/joints.csv             frame,timestamp_us,joint,x_m,y_m,z_m  (world metres)
    <sequence>/timestamps.csv         frame,sensor,timestamp_us

Outside data comes in by writing this layout (depth PNGs and a rig are enough; joints.csv
is needed for training and evaluation). dataset.json is written last, so a folder without
it is an unfinished dataset and is refused.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from voxmocap import _core
from voxmocap.io.files import check_plain_name, read_text_limited, write_json_atomic, write_text_atomic
from voxmocap.io.rig import load_rig
from voxmocap.skeleton import JOINT_NAMES

FORMAT = "voxmocap-dataset"
FORMAT_VERSION = 1


class DatasetError(ValueError):
    """A dataset folder that is incomplete or inconsistent; the message names the file."""


# Beyond these a file is broken, not big: dataset.json lists sequences (a few kB each at most);
# a sequence of 10^7 frames is four days at 30 Hz.
MAX_META_BYTES = 64 << 20
MAX_FRAMES = 10_000_000


def _count_files(folder: Path) -> int:
    try:
        with os.scandir(folder) as it:
            return sum(1 for _ in it)
    except OSError:
        return 0


def _int_field(value, where: str, lo: int, hi: int) -> int:
    """value as an int in [lo, hi]: a JSON integer, not 12.7, "13" or true."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise DatasetError(f"{where}: expected an integer, got {value!r}")
    if not lo <= value <= hi:
        raise DatasetError(f"{where}: {value} is outside {lo}..{hi}")
    return value


@contextlib.contextmanager
def _csv_reader(path: Path):
    """A CSV reader whose errors (bytes that are not UTF-8, NUL, oversized fields) name the file."""
    def rows(reader):
        try:
            yield from reader
        except UnicodeDecodeError as e:
            raise DatasetError(f"{path}: not UTF-8 text (byte {e.start})") from None
        except csv.Error as e:
            raise DatasetError(f"{path}: not a CSV file ({e})") from None

    with path.open(newline="", encoding="utf-8") as f:
        yield rows(csv.reader(f))


def frame_name(frame: int) -> str:
    return f"{frame:06d}.png"


@dataclass
class SequenceInfo:
    name: str
    num_frames: int
    has_labels: bool = False
    provenance: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"name": self.name, "num_frames": self.num_frames, "has_labels": self.has_labels,
                "provenance": self.provenance}


class Sequence:
    """One sequence of a dataset: frames are read lazily, joints and timestamps at once."""

    def __init__(self, dataset: "Dataset", info: SequenceInfo):
        self.dataset = dataset
        self.info = info
        self.name = info.name
        self.num_frames = info.num_frames
        self.path = dataset.path / info.name
        self.joints_m, self.frame_times_us = self._read_joints()
        self.timestamps_us = self._read_timestamps()

    def __len__(self) -> int:
        return self.num_frames

    def _read_joints(self) -> tuple[np.ndarray | None, np.ndarray]:
        """(F, 13, 3) world joints with NaN where a joint is missing, and frame times."""
        path = self.path / "joints.csv"
        times = np.arange(self.num_frames, dtype=np.int64) * int(round(1e6 / self.dataset.frame_rate_hz))
        if not path.exists():
            return None, times
        joints = np.full((self.num_frames, len(JOINT_NAMES), 3), np.nan)
        index = {name: i for i, name in enumerate(JOINT_NAMES)}
        seen = np.zeros((self.num_frames, len(JOINT_NAMES)), dtype=bool)
        with _csv_reader(path) as reader:
            header = next(reader, None)
            if header != ["frame", "timestamp_us", "joint", "x_m", "y_m", "z_m"]:
                raise DatasetError(f"{path}: header must be frame,timestamp_us,joint,x_m,y_m,z_m, got {header}")
            for line, row in enumerate(reader, start=2):
                if len(row) != 6:
                    raise DatasetError(f"{path}: line {line}: expected 6 fields, got {len(row)}")
                try:
                    frame, stamp = int(row[0]), int(row[1])
                    xyz = [float(v) for v in row[3:]]
                except ValueError:
                    raise DatasetError(f"{path}: line {line}: not a number") from None
                if not 0 <= frame < self.num_frames:
                    raise DatasetError(f"{path}: line {line}: frame {frame} outside 0..{self.num_frames - 1}")
                if row[2] not in index:
                    raise DatasetError(f"{path}: line {line}: unknown joint '{row[2]}'")
                if not np.all(np.isfinite(xyz)):
                    raise DatasetError(f"{path}: line {line}: non-finite position")
                if seen[frame, index[row[2]]]:
                    raise DatasetError(f"{path}: line {line}: joint '{row[2]}' of frame {frame} given twice")
                seen[frame, index[row[2]]] = True
                joints[frame, index[row[2]]] = xyz
                times[frame] = stamp
        return joints, times

    def _read_timestamps(self) -> np.ndarray:
        """(F, num_sensors) sensor frame times in microseconds (frame times when absent)."""
        sensors = self.dataset.sensors
        stamps = np.repeat(self.frame_times_us[:, None], len(sensors), axis=1)
        path = self.path / "timestamps.csv"
        if not path.exists():
            return stamps
        column = {name: i for i, name in enumerate(sensors)}
        seen = np.zeros(stamps.shape, dtype=bool)
        with _csv_reader(path) as reader:
            header = next(reader, None)
            if header != ["frame", "sensor", "timestamp_us"]:
                raise DatasetError(f"{path}: header must be frame,sensor,timestamp_us, got {header}")
            for line, row in enumerate(reader, start=2):
                try:
                    frame, sensor, stamp = int(row[0]), row[1], int(row[2])
                except (ValueError, IndexError):
                    raise DatasetError(f"{path}: line {line}: expected frame,sensor,timestamp_us") from None
                if sensor not in column or not 0 <= frame < self.num_frames:
                    raise DatasetError(f"{path}: line {line}: unknown sensor or frame ({sensor}, {frame})")
                if len(row) != 3:
                    raise DatasetError(f"{path}: line {line}: expected 3 fields, got {len(row)}")
                if seen[frame, column[sensor]]:
                    raise DatasetError(f"{path}: line {line}: frame {frame} of sensor '{sensor}' given twice")
                seen[frame, column[sensor]] = True
                stamps[frame, column[sensor]] = stamp
        return stamps

    def depth(self, frame: int) -> list[np.ndarray]:
        """Per sensor the (H, W) uint16 depth of `frame`, checked against the rig."""
        return [self._read(frame, "depth", s, _core.read_png16) for s in range(len(self.dataset.sensors))]

    def sensor_depth(self, frame: int, sensor: int) -> np.ndarray:
        """One sensor's (H, W) uint16 depth of `frame` (DatasetError when its file is missing or
        damaged: a recording whose sensor dropped out lacks that sensor's frames)."""
        return self._read(frame, "depth", sensor, _core.read_png16)

    def labels(self, frame: int) -> list[np.ndarray] | None:
        """Per sensor the (H, W) uint8 body-part ids of `frame`, or None without labels."""
        if not self.info.has_labels:
            return None
        return [self._read(frame, "labels", s, _core.read_png8) for s in range(len(self.dataset.sensors))]

    def _read(self, frame: int, kind: str, sensor: int, reader) -> np.ndarray:
        if not 0 <= frame < self.num_frames:
            raise IndexError(f"{self.name}: frame {frame} outside 0..{self.num_frames - 1}")
        name = self.dataset.sensors[sensor]
        path = self.path / kind / name / frame_name(frame)
        k = self.dataset.rig.sensors[sensor].intrinsics
        try:
            image = reader(str(path), k.width, k.height)
        except (ValueError, RuntimeError) as e:
            raise DatasetError(str(e)) from None
        k = self.dataset.rig.sensors[sensor].intrinsics
        if image.shape != (k.height, k.width):
            raise DatasetError(f"{path}: image is {image.shape[1]}x{image.shape[0]}, "
                               f"sensor '{name}' is {k.width}x{k.height}")
        return image


class Dataset:
    """A dataset folder, validated on opening."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        meta_path = self.path / "dataset.json"
        if not meta_path.exists():
            raise DatasetError(f"{self.path}: no dataset.json (not a dataset, or an unfinished one)")
        try:
            meta = json.loads(read_text_limited(meta_path, MAX_META_BYTES))
        except json.JSONDecodeError as e:
            raise DatasetError(f"{meta_path}: not valid JSON ({e})") from None
        except ValueError as e:  # not UTF-8, too large, a directory, an integer of 5000 digits
            raise DatasetError(f"{meta_path}: {e}" if str(meta_path) not in str(e) else str(e)) from None
        if not isinstance(meta, dict):
            raise DatasetError(f"{meta_path}: expected a JSON object, got {type(meta).__name__}")
        if meta.get("format") != FORMAT:
            raise DatasetError(f"{meta_path}: format must be '{FORMAT}', got {meta.get('format')!r}")
        if meta.get("format_version") != FORMAT_VERSION:
            raise DatasetError(f"{meta_path}: this build reads format_version {FORMAT_VERSION}, "
                               f"got {meta.get('format_version')!r}")
        for key in ("sensors", "frame_rate_hz", "sequences"):
            if key not in meta:
                raise DatasetError(f"{meta_path}: missing key '{key}'")
        self.meta = meta
        self.rig = load_rig(self.path / "rig.json")
        if not isinstance(meta["sensors"], list):
            raise DatasetError(f"{meta_path}: sensors must be a list of names")
        self.sensors: list[str] = list(meta["sensors"])
        rig_names = [s.name for s in self.rig.sensors]
        if self.sensors != rig_names:
            raise DatasetError(f"{meta_path}: sensors {self.sensors} do not match rig.json's {rig_names}")
        rate = meta["frame_rate_hz"]
        if isinstance(rate, bool) or not isinstance(rate, (int, float)) or not 0 < rate <= 10000:
            raise DatasetError(f"{meta_path}: frame_rate_hz must be a number in (0, 10000], got {rate!r}")
        self.frame_rate_hz = float(rate)
        joint_names = meta.get("joint_names", list(JOINT_NAMES))
        if not isinstance(joint_names, list) or joint_names != list(JOINT_NAMES):
            raise DatasetError(f"{meta_path}: joint_names {joint_names} differ from voxmocap's {list(JOINT_NAMES)}")
        self.provenance = meta.get("provenance", {})
        self.num_background_frames = _int_field(meta.get("background_frames", 0), f"{meta_path}: background_frames",
                                                0, MAX_FRAMES)
        if not isinstance(meta["sequences"], list):
            raise DatasetError(f"{meta_path}: sequences must be a list")
        self.infos = []
        names = set()
        for i, s in enumerate(meta["sequences"]):
            where = f"{meta_path}: sequences[{i}]"
            if not isinstance(s, dict) or "name" not in s or "num_frames" not in s:
                raise DatasetError(f"{where} needs a name and num_frames")
            try:
                name = check_plain_name(s["name"], f"{where}.name")
            except ValueError as e:
                raise DatasetError(str(e)) from None
            if name in names:
                raise DatasetError(f"{where}: sequence '{name}' is listed twice")
            names.add(name)
            num_frames = _int_field(s["num_frames"], f"{where}.num_frames", 0, MAX_FRAMES)
            has_labels = s.get("has_labels", False)
            if not isinstance(has_labels, bool):
                raise DatasetError(f"{where}.has_labels: expected true or false, got {has_labels!r}")
            provenance = s.get("provenance", {})
            info = SequenceInfo(name, num_frames, has_labels, provenance if isinstance(provenance, dict) else {})
            depth = self.path / info.name / "depth"
            if not depth.is_dir():
                raise DatasetError(f"{self.path / info.name}: sequence folder has no depth/")
            # The frame count against the files present, before anything is sized by it. A few
            # missing frames are left to the readers (evaluation and training skip and list
            # them); a count far beyond the files is a broken file.
            present = max(_count_files(depth / sensor) for sensor in self.sensors)
            if num_frames > present + max(16, present // 10):
                raise DatasetError(f"{where}: {num_frames} frames declared, {depth} holds at most {present} a sensor")
            self.infos.append(info)
        present = max(_count_files(self.path / "background" / sensor) for sensor in self.sensors)
        if self.num_background_frames > present + max(16, present // 10):
            raise DatasetError(f"{meta_path}: {self.num_background_frames} background frames declared, "
                               f"{self.path / 'background'} holds at most {present} a sensor")
        self._backgrounds: list[np.ndarray] | None = None

    @property
    def sequence_names(self) -> list[str]:
        return [i.name for i in self.infos]

    def sequence(self, name: str) -> Sequence:
        for info in self.infos:
            if info.name == name:
                return Sequence(self, info)
        raise KeyError(f"{self.path}: no sequence '{name}' (has {self.sequence_names})")

    def sequences(self) -> list[Sequence]:
        return [Sequence(self, info) for info in self.infos]

    def backgrounds(self) -> list[np.ndarray]:
        """Per sensor the background model (median of the empty-scene frames, 0 = unknown)."""
        if self._backgrounds is None:
            if self.num_background_frames < 1:
                raise DatasetError(f"{self.path}: no background frames: segmentation needs the empty scene")
            out = []
            for s, name in enumerate(self.sensors):
                k = self.rig.sensors[s].intrinsics
                model = _core.BackgroundModel(k.width, k.height)
                for f in range(self.num_background_frames):
                    path = self.path / "background" / name / frame_name(f)
                    try:
                        model.add(_core.read_png16(str(path), k.width, k.height))
                    except (ValueError, RuntimeError) as e:
                        raise DatasetError(str(e)) from None
                model.finalize(0.5)
                out.append(np.array(model.depth_mm))
            self._backgrounds = out
        return self._backgrounds


class DatasetWriter:
    """Writes a dataset folder; dataset.json comes last, in close()."""

    def __init__(self, path: str | Path, rig: _core.Rig, frame_rate_hz: float = 30.0,
                 provenance: dict | None = None, overwrite: bool = False):
        self.path = Path(path)
        if (self.path / "dataset.json").exists() and not overwrite:
            raise FileExistsError(f"{self.path}: a dataset is already there (use overwrite)")
        self.path.mkdir(parents=True, exist_ok=True)
        self.rig = rig
        self.frame_rate_hz = frame_rate_hz
        self.provenance = provenance or {}
        self.sequences: list[SequenceInfo] = []
        self.num_background_frames = 0
        rig.save(str(self.path / "rig.json"))

    def write_background(self, frame: int, depths: list[np.ndarray]) -> None:
        for sensor, depth in zip(self.rig.sensors, depths):
            folder = self.path / "background" / sensor.name
            folder.mkdir(parents=True, exist_ok=True)
            _core.write_png16(str(folder / frame_name(frame)), depth)
        self.num_background_frames = max(self.num_background_frames, frame + 1)

    def add_sequence(self, info: SequenceInfo) -> None:
        """Registers a sequence whose files were written (possibly by another process)."""
        check_plain_name(info.name, "sequence name")
        if any(s.name == info.name for s in self.sequences):
            raise ValueError(f"{self.path}: sequence '{info.name}' added twice")
        self.sequences.append(info)

    def close(self) -> Path:
        meta = {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "sensors": [s.name for s in self.rig.sensors],
            "frame_rate_hz": self.frame_rate_hz,
            "depth_unit": "mm",
            "joint_names": list(JOINT_NAMES),
            "background_frames": self.num_background_frames,
            "sequences": [s.to_dict() for s in sorted(self.sequences, key=lambda s: s.name)],
            "provenance": self.provenance,
        }
        return write_json_atomic(self.path / "dataset.json", meta)


class SequenceWriter:
    """Writes the frames of one sequence into <dataset>/<name>/."""

    def __init__(self, dataset_path: str | Path, name: str, sensor_names: list[str], with_labels: bool):
        self.name = check_plain_name(name, "sequence name")
        self.path = Path(dataset_path) / name
        self.sensor_names = sensor_names
        self.with_labels = with_labels
        for s in sensor_names:
            (self.path / "depth" / s).mkdir(parents=True, exist_ok=True)
            if with_labels:
                (self.path / "labels" / s).mkdir(parents=True, exist_ok=True)
        self.joint_rows: list[tuple] = []
        self.stamp_rows: list[tuple] = []
        self.num_frames = 0

    def write_frame(self, frame: int, depths: list[np.ndarray], labels: list[np.ndarray] | None,
                    joints_m: np.ndarray | None, timestamp_us: int,
                    sensor_timestamps_us: list[int] | None = None) -> None:
        for s, name in enumerate(self.sensor_names):
            _core.write_png16(str(self.path / "depth" / name / frame_name(frame)), depths[s])
            if self.with_labels:
                _core.write_png8(str(self.path / "labels" / name / frame_name(frame)), labels[s])
            stamp = sensor_timestamps_us[s] if sensor_timestamps_us else timestamp_us
            self.stamp_rows.append((frame, name, int(stamp)))
        if joints_m is not None:
            for j, joint in enumerate(JOINT_NAMES):
                if np.all(np.isfinite(joints_m[j])):
                    x, y, z = joints_m[j]
                    self.joint_rows.append((frame, int(timestamp_us), joint, f"{x:.6f}", f"{y:.6f}", f"{z:.6f}"))
        self.num_frames = max(self.num_frames, frame + 1)

    def close(self, provenance: dict | None = None) -> SequenceInfo:
        for name, header, rows in (("joints.csv", ["frame", "timestamp_us", "joint", "x_m", "y_m", "z_m"],
                                    self.joint_rows),
                                   ("timestamps.csv", ["frame", "sensor", "timestamp_us"], self.stamp_rows)):
            text = io.StringIO()
            w = csv.writer(text, lineterminator="\n")
            w.writerow(header)
            w.writerows(rows)
            write_text_atomic(self.path / name, text.getvalue())
        return SequenceInfo(self.name, self.num_frames, self.with_labels, provenance or {})
