"""One person's track out of a skeleton stream, and its resampling to a constant rate
(BVH and C3D hold frames at one frame time; a stream holds them when they came)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from voxmocap.export.stream import SkeletonFrame
from voxmocap.skeleton import JOINT_NAMES, NUM_JOINTS


class ExportError(ValueError):
    """Input an exporter cannot write; the message says what to change."""


@dataclass
class Track:
    """One person over the frame sets that saw them, in time order."""

    person_id: int
    sequence: str | None
    timestamps_us: np.ndarray     # (N,) int64
    frames: np.ndarray            # (N,) the stream's frame numbers
    joints_m: np.ndarray          # (N, 13, 3), NaN where missing
    confidence: np.ndarray        # (N, 13)


@dataclass
class Resampled:
    """A track on a constant time grid: grid frame k is at start_us + k * frame_time_us."""

    track: Track
    frame_time_us: float
    timestamps_us: np.ndarray     # (K,) float, the grid's times
    source: np.ndarray            # (K,) index into the track's samples, -1 where no sample fell

    @property
    def num_frames(self) -> int:
        return len(self.source)

    @property
    def filled(self) -> np.ndarray:
        """(K,) True for grid frames no frame set fell on (a gap in the stream)."""
        return self.source < 0

    def joints_m(self, fill: bool) -> np.ndarray:
        """(K, 13, 3): the sample on each grid frame; with fill, gaps and missing joints
        interpolated linearly in time from the joint's own samples (held at the ends),
        without, left NaN."""
        t = self.track
        out = np.full((self.num_frames, NUM_JOINTS, 3), np.nan)
        have = self.source >= 0
        out[have] = t.joints_m[self.source[have]]
        if not fill:
            return out
        for j in range(NUM_JOINTS):
            ok = ~np.isnan(t.joints_m[:, j]).any(axis=1)
            if not ok.any():
                continue
            need = np.isnan(out[:, j]).any(axis=1)
            if need.any():
                for c in range(3):
                    out[need, j, c] = np.interp(self.timestamps_us[need], t.timestamps_us[ok], t.joints_m[ok, j, c])
        return out

    def confidence(self) -> np.ndarray:
        """(K, 13): each grid frame's confidences, 0 on gaps."""
        out = np.zeros((self.num_frames, NUM_JOINTS))
        have = self.source >= 0
        out[have] = self.track.confidence[self.source[have]]
        return out


def select_sequence(frames: list[SkeletonFrame], sequence: str | None) -> tuple[list[SkeletonFrame], str | None]:
    """The frames of one sequence: the one named, or the only one there is."""
    names = list(dict.fromkeys(f.sequence for f in frames))
    if sequence is not None:
        picked = [f for f in frames if f.sequence == sequence]
        if not picked:
            raise ExportError(f"no frames of sequence '{sequence}' (the stream has: "
                              f"{', '.join(str(n) for n in names) or 'none'})")
        return picked, sequence
    if len(names) > 1:
        raise ExportError(f"the stream holds {len(names)} sequences ({', '.join(str(n) for n in names)}): "
                          "choose one (--sequence)")
    return frames, names[0] if names else None


def track_of(frames: list[SkeletonFrame], person_id: int | None = None) -> Track:
    """One person's track (the person seen in most frame sets when no id is given)."""
    if not frames:
        raise ExportError("the stream holds no frame sets")
    counts: dict[int, int] = {}
    for f in frames:
        for p in f.persons:
            counts[p.id] = counts.get(p.id, 0) + 1
    if not counts:
        raise ExportError("nobody was seen in any frame set: there is no skeleton to export")
    if person_id is None:
        person_id = max(counts, key=lambda k: (counts[k], -k))
    elif person_id not in counts:
        raise ExportError(f"no person {person_id} in the stream (persons: {', '.join(map(str, sorted(counts)))})")
    rows = sorted(((f.timestamp_us, f.frame, f.person(person_id)) for f in frames if f.person(person_id)),
                  key=lambda r: (r[0], r[1]))
    times = np.array([r[0] for r in rows], dtype=np.int64)
    if np.any(np.diff(times) == 0):
        dup = int(times[np.flatnonzero(np.diff(times) == 0)[0]])
        raise ExportError(f"person {person_id} appears twice at timestamp_us {dup}")
    return Track(person_id, frames[0].sequence, times, np.array([r[1] for r in rows], dtype=np.int64),
                 np.stack([r[2].joints_m for r in rows]), np.stack([r[2].confidence for r in rows]))


def resample(track: Track, rate_hz: float | None = None) -> Resampled:
    """The track on a constant grid from its first to its last sample; the frame time is
    1 / rate_hz, or the median step between samples. A grid frame takes the sample within
    half a frame time of it, if any."""
    times = track.timestamps_us.astype(np.float64)
    if rate_hz is not None:
        if not rate_hz > 0:
            raise ExportError(f"the frame rate must be > 0, got {rate_hz}")
        dt = 1e6 / rate_hz
    elif len(times) > 1:
        dt = float(np.median(np.diff(times)))
    else:
        dt = 1e6 / 30.0
    count = int(round((times[-1] - times[0]) / dt)) + 1
    grid = times[0] + dt * np.arange(count)
    source = np.full(count, -1, dtype=np.int64)
    nearest = np.clip(np.searchsorted(times, grid), 1, max(1, len(times) - 1))
    for cand in (nearest - 1, np.minimum(nearest, len(times) - 1)):
        gap = np.abs(times[cand] - grid)
        better = (gap <= dt / 2) & ((source < 0) | (gap < np.abs(times[np.maximum(source, 0)] - grid)))
        source[better] = cand[better]
    return Resampled(track, dt, grid, source)


def check_joint_names(names) -> None:
    unknown = [n for n in names if n not in JOINT_NAMES]
    if unknown:
        raise ExportError(f"unknown joint name(s) {', '.join(unknown)} (known: {', '.join(JOINT_NAMES)})")
