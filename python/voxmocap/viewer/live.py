"""Skeleton lines, as capture writes them, shown in rerun while capture runs (or saved as a
.rrd): the sensors' poses and frusta (from the rig, when there is one) and per frame set each
person's joints and bones on the `frame` and `time` timelines, the entity paths of
`voxmocap view` (world/sensors/<name>, world/skeleton/p<id>). A line's `missing_sensors`
is logged as text under world/status so that views from fewer sensors show as such."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from voxmocap import _core
from voxmocap.skeleton import JOINT_NAMES
from voxmocap.viewer.drawing import ESTIMATE_RGB
from voxmocap.viewer.recording import RigLogger, _rerun


def joints_of_person(person: dict) -> np.ndarray:
    """(13, 3) metres in JOINT_NAMES order, NaN where the line has null or no entry."""
    joints = person.get("joints") or {}
    out = np.full((len(JOINT_NAMES), 3), np.nan)
    for j, name in enumerate(JOINT_NAMES):
        value = joints.get(name)
        if value is not None and len(value) == 3:
            out[j] = value
    return out


class LiveSkeletonView:
    """Feed it lines (`line(text)`) from any one thread; `close()` when capture ends."""

    def __init__(self, rig: _core.Rig | None, save: str | Path | None = None, recording_id: str = "capture"):
        self.rr = _rerun()
        self.rec = self.rr.RecordingStream("voxmocap", recording_id=recording_id)
        self.save = save
        if save is not None:
            self.rec.save(str(save))
        else:
            self.rec.spawn()
        self.log = RigLogger(self.rec, rig)
        self.stats = self.log.stats

    def line(self, text: str) -> None:
        line = json.loads(text)
        self.log.set_frame(int(line.get("frame", self.stats.frames)), int(line.get("timestamp_us", 0)))
        missing = line.get("missing_sensors") or []
        self.log.text("world/status", "missing: " + ", ".join(missing) if missing else "every sensor")
        for person in line.get("persons", []):
            self.log.skeleton(f"world/skeleton/p{int(person.get('id', 0))}", joints_of_person(person), ESTIMATE_RGB)

    def close(self) -> None:
        self.log.finish()
        self.rec.flush()
        if self.save is not None:
            self.rec.disconnect()
