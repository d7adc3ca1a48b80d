"""What users take away: the skeleton stream (JSON Lines) and its exports to BVH, C3D
and CSV. `export_stream` is what `voxmocap export` runs."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

from voxmocap.export.stream import (PersonSkeleton, SkeletonFrame, SkeletonStreamWriter, StreamContents,
                                    StreamError, person_from_arrays, read_skeleton_stream, write_skeleton_stream)
from voxmocap.export.timeline import ExportError, resample, select_sequence, track_of

FORMATS = ("bvh", "c3d", "csv", "jsonl")

__all__ = ["FORMATS", "ExportError", "ExportResult", "PersonSkeleton", "SkeletonFrame", "SkeletonStreamWriter",
           "StreamContents", "StreamError", "export_stream", "person_from_arrays", "read_skeleton_stream",
           "write_skeleton_stream"]


@dataclass
class ExportResult:
    path: Path
    format: str
    frames_read: int
    messages: list[str] = field(default_factory=list)   # what the user should be told
    details: object = None                               # the writer's own summary


def export_stream(source: str | os.PathLike, fmt: str, out: str | os.PathLike, sequence: str | None = None,
                  person: int | None = None, rate_hz: float | None = None) -> ExportResult:
    """Reads a skeleton stream and writes it as `fmt` (bvh, c3d, csv, jsonl). BVH holds one
    person (the one seen most, unless `person`); C3D every person; CSV and JSON Lines every
    frame set. BVH, C3D and CSV need one sequence: the only one, or `sequence`."""
    fmt = fmt.lower()
    if fmt not in FORMATS:
        raise ExportError(f"unknown format '{fmt}' (known: {', '.join(FORMATS)})")
    contents = read_skeleton_stream(source)
    messages = [contents.message] if contents.truncated else []
    frames = contents.frames
    if not frames:
        raise ExportError(f"{source}: no complete frame set to export")
    if fmt == "jsonl":
        if sequence is not None:
            frames, _ = select_sequence(frames, sequence)
        from voxmocap.export.tables import write_jsonl

        write_jsonl(frames, out)
        return ExportResult(Path(out), fmt, len(contents.frames), messages)
    frames, _ = select_sequence(frames, sequence)
    if fmt == "csv":
        from voxmocap.export.tables import write_csv

        rows = write_csv(frames, out)
        return ExportResult(Path(out), fmt, len(contents.frames), messages, rows)
    if fmt == "bvh":
        from voxmocap.export.bvh import write_bvh

        track = track_of(frames, person)
        others = sorted({p.id for f in frames for p in f.persons} - {track.person_id})
        if others:
            messages.append(f"BVH holds one person: wrote person {track.person_id}; "
                            f"also in the stream: {', '.join(map(str, others))} (--person)")
        details = write_bvh(resample(track, rate_hz), out)
        if details.hung_joints:
            messages.append(f"person {details.person_id} never shows {', '.join(details.hung_joints)}: "
                            "written hanging from the joint above, at a default length")
        if details.filled_frames or details.filled_joints:
            messages.append(f"{details.filled_frames} frames filled in gaps and {details.filled_joints} missing "
                            f"joints interpolated (marked in {details.marks_path})")
        return ExportResult(Path(out), fmt, len(contents.frames), messages, details)
    from voxmocap.export.c3d import write_c3d

    ids = [person] if person is not None else sorted({p.id for f in frames for p in f.persons})
    if not ids:
        raise ExportError("nobody was seen in any frame set: there is no skeleton to export")
    first = resample(track_of(frames, ids[0]), rate_hz)
    rate = rate_hz or 1e6 / first.frame_time_us
    tracks = [first] + [resample(track_of(frames, i), rate) for i in ids[1:]]
    details = write_c3d(tracks, out)
    if details.empty_frames:
        messages.append(f"{details.empty_frames} frames of the constant-rate grid had no frame set: "
                        "their points are invalid")
    return ExportResult(Path(out), fmt, len(contents.frames), messages, details)
