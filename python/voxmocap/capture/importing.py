"""A recording folder (one .oni a sensor) turned into a dataset folder that training and
evaluation read: each frame set's depth as 16-bit PNGs, the devices' timestamps in
timestamps.csv, background frames from an empty-room recording or the take's first frame
sets, and joints.csv only when given.

A frame set without some sensor (lost, dropped) keeps its number; the absent sensor's PNG is
not written, so readers skip that frame and list it. A damaged .oni (cut off, a flipped bit
in a record header) is refused, naming the file and what it still holds; recover=True
imports its sound prefix (every whole frame before the damage) instead."""

from __future__ import annotations

import contextlib
import csv
import io
import json
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from voxmocap import _core
from voxmocap.capture.sources import require_capture, source_kind
from voxmocap.io.dataset import Dataset, DatasetWriter, SequenceInfo, frame_name
from voxmocap.io.files import check_plain_name, write_text_atomic

# A checked file plays to its end record; a long silence is a loaded machine decoding, not
# an end (the default second would cut a file short on two busy cores).
_PLAYBACK = _core.SourceOptions(lost_timeout_ms=15000) if hasattr(_core, "SourceOptions") else None

JOINTS_HEADER = ["frame", "timestamp_us", "joint", "x_m", "y_m", "z_m"]


@dataclass
class ImportResult:
    dataset: Path
    sequence: str
    frames: int                       # frame sets in the sequence
    background_frames: int
    incomplete_frames: list[int] = field(default_factory=list)  # sequence frames missing a sensor
    joints_rows: int = 0
    joints_rows_dropped: int = 0      # rows of frames the recording does not hold
    recovered: dict[str, dict] = field(default_factory=dict)    # per damaged file: what was kept
    messages: list[str] = field(default_factory=list)


def read_recording_meta(recording: Path) -> dict:
    """recording.json, its sensors' files checked to be plain names inside the folder (they are
    read, checked and repaired there); ValueError naming the file otherwise."""
    where = recording / "recording.json"
    try:
        meta = json.loads(where.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise ValueError(f"{where}: not a recording.json ({e})") from None
    sensors = meta.get("sensors") if isinstance(meta, dict) else None
    if not isinstance(sensors, list) or not all(isinstance(s, dict) and "file" in s for s in sensors):
        raise ValueError(f"{where}: expected an object whose 'sensors' list names each sensor's file")
    for i, sensor in enumerate(sensors):
        check_plain_name(sensor["file"], f"{where}: sensors[{i}].file")
    return meta


def damaged_files(recording: Path) -> dict[str, dict]:
    """The recording's .oni files that InspectOniFile does not find sound, with its report."""
    meta = read_recording_meta(recording)
    out = {}
    for sensor in meta["sensors"]:
        path = recording / sensor["file"]
        if not path.is_file():
            out[sensor["file"]] = {"sound": False, "frames": 0, "problem": "missing", "sound_bytes": 0, "file_bytes": 0}
            continue
        check = _core.inspect_oni_file(str(path))
        if not check["sound"]:
            out[sensor["file"]] = check
    return out


def refusal(recording: Path, damaged: dict[str, dict]) -> str:
    parts = [f"{recording / name}: {c['problem']}; {c['frames']} whole frames before it" for name, c in damaged.items()]
    return "damaged recording: " + "; ".join(parts) + " (--recover imports the whole frames)"


@contextlib.contextmanager
def _repaired(recording: Path, damaged: dict[str, dict]):
    """A copy of the recording whose damaged files are cut to their sound prefix and closed
    with an end record (the undamaged files are linked)."""
    empty = [name for name, c in damaged.items() if c["frames"] < 1]
    if empty:
        raise RuntimeError(f"{recording}: nothing to recover from {', '.join(empty)} (no whole frame)")
    with tempfile.TemporaryDirectory(prefix="voxmocap-recovered-") as tmp:
        copy = Path(tmp)
        for item in recording.iterdir():
            if item.is_file() and item.name not in damaged:
                (copy / item.name).symlink_to(item.resolve())
        for name in damaged:
            _core.write_oni_sound_prefix(str(recording / name), str(copy / name))
        yield copy


def _background_depths(recording: Path, limit: int | None = None):
    """Complete frame sets of a recording (the first `limit` of them), in order."""
    with _core.open_recording(str(recording), _PLAYBACK) as source:
        for frame_set in source:
            if limit is not None and limit <= 0:
                break
            if frame_set.complete:
                yield frame_set.depth
                if limit is not None:
                    limit -= 1


def _copy_joints(joints: Path, out: Path, num_frames: int, result: ImportResult) -> None:
    """joints.csv for the sequence: the rows of frames it holds (checked by the reader after)."""
    text = io.StringIO()
    writer = csv.writer(text, lineterminator="\n")
    with joints.open(newline="", encoding="utf-8") as f:
        reader = csv.reader(f)
        header = next(reader, None)
        if header != JOINTS_HEADER:
            raise ValueError(f"{joints}: header must be {','.join(JOINTS_HEADER)}, got {header}")
        writer.writerow(header)
        for line, row in enumerate(reader, start=2):
            try:
                frame = int(row[0])
            except (ValueError, IndexError):
                raise ValueError(f"{joints}: line {line}: expected a frame number first") from None
            if 0 <= frame < num_frames:
                writer.writerow(row)
                result.joints_rows += 1
            else:
                result.joints_rows_dropped += 1
    write_text_atomic(out, text.getvalue())


def import_recording(recording: str | Path, out: str | Path, *, joints: str | Path | None = None,
                     background: str | Path | int | None = None, sequence: str | None = None,
                     recover: bool = False, overwrite: bool = False) -> ImportResult:
    """Writes the dataset folder `out` from `recording`. background: a recording folder of
    the empty room (its complete frame sets), or N (the take's first N frame sets, the
    sequence then starting after them). joints: a joints.csv whose frame numbers are the
    sequence's. sequence: its name (default: the recording folder's name)."""
    require_capture()
    recording = Path(recording)
    if source_kind(recording) != "recording":
        raise ValueError(f"{recording}: not a recording folder (no recording.json)")
    original = recording
    name = check_plain_name(sequence or recording.resolve().name, "sequence name")
    if name == "background":
        raise ValueError("the sequence cannot be named 'background' (the dataset's background/ folder)")
    skip = 0
    if isinstance(background, int) and not isinstance(background, bool):
        if background < 1:
            raise ValueError(f"--background {background}: the number of background frame sets must be >= 1")
        skip = background
    elif background is not None:
        background = Path(background)
        if source_kind(background) != "recording":
            raise ValueError(f"{background}: the background is a recording folder or a number of frame sets")
    result = ImportResult(Path(out), name, 0, 0)
    with contextlib.ExitStack() as stack:
        damaged = damaged_files(recording)
        if damaged and not recover:
            raise RuntimeError(refusal(recording, damaged))
        if damaged:
            result.recovered = damaged
            result.messages += [f"{recording / n}: {c['problem']}; imported its {c['frames']} whole frames"
                                for n, c in damaged.items()]
            recording = stack.enter_context(_repaired(recording, damaged))
        meta = read_recording_meta(recording)
        if not meta.get("complete", False):
            result.messages.append(f"{recording}/recording.json: the recording was cut off (not complete)")
        with _core.open_recording(str(recording), _PLAYBACK) as source:
            rig = source.rig
            writer = DatasetWriter(out, rig, frame_rate_hz=float(meta["frame_rate_hz"]), overwrite=overwrite,
                                   provenance={"imported_from": str(original.resolve()),
                                               "recording_start_time_utc": meta.get("start_time_utc"),
                                               "serials": {s["name"]: s["serial"] for s in meta["sensors"]}})
            names = [s.name for s in rig.sensors]
            folders = [writer.path / name / "depth" / n for n in names]
            for folder in folders:
                if folder.parent.parent.exists() and overwrite:
                    shutil.rmtree(folder.parent.parent)
                folder.mkdir(parents=True)
            stamps = ["frame,sensor,timestamp_us"]
            for frame_set in source:
                if result.background_frames < skip:
                    if frame_set.complete:
                        writer.write_background(result.background_frames, frame_set.depth)
                        result.background_frames += 1
                    continue
                f = result.frames
                for s, depth in enumerate(frame_set.depth):
                    if depth is None:
                        continue
                    _core.write_png16(str(folders[s] / frame_name(f)), depth)
                    stamps.append(f"{f},{names[s]},{frame_set.device_timestamps_us[s]}")
                if not frame_set.complete:
                    result.incomplete_frames.append(f)
                result.frames += 1
            events = [e for e in source.events() if e["kind"] in ("lost", "error")]
        result.messages += [f"sensor {e['sensor']} {e['kind']}: {e['detail']}" for e in events]
        if skip and result.background_frames < skip:
            raise ValueError(f"{recording}: {result.background_frames} complete frame sets, fewer than the "
                             f"{skip} background frame sets asked for")
        if isinstance(background, Path):
            for depths in _background_depths(background):
                writer.write_background(result.background_frames, depths)
                result.background_frames += 1
        write_text_atomic(writer.path / name / "timestamps.csv", "\n".join(stamps) + "\n")
        if joints is not None:
            _copy_joints(Path(joints), writer.path / name / "joints.csv", result.frames, result)
        writer.add_sequence(SequenceInfo(name, result.frames, False, {"recording": meta.get("start_time_utc")}))
        writer.close()
    Dataset(out).sequence(name)  # what train and evaluate will read, checked now (joints.csv included)
    return result
