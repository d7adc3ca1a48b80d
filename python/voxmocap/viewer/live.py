"""Live capture shown in rerun while it runs (or saved as a .rrd), with the entity paths of
`voxmocap view`: the sensors' poses and frusta (from the rig, when there is one) and per frame
set each person's joints and bones (world/skeleton/p<id>) on the `frame` and `time` timelines,
the sensors missing from it as text under world/status, and, from the frame sets the pipeline
hands over (`frame_set`), each sensor's depth as a point cloud (world/depth/<name>) and each
person's carved voxels coloured by their most likely part (world/voxels/p<id>). Skeleton lines
alone (`line`, as capture writes them) give the skeletons and the status."""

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
    """Feed it frame sets (`frame_set`) or lines (`line(text)`) from one thread; `close()` when
    capture ends."""

    def __init__(self, rig: _core.Rig | None, save: str | Path | None = None, recording_id: str = "capture",
                 detail_every: int = 1):
        if detail_every < 1:
            raise ValueError(f"detail_every must be >= 1, got {detail_every}")
        self.detail_every = detail_every
        self.frame_sets = 0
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

    def frame_set(self, frame: int, timestamp_us: int, depths: list, persons: list[dict]) -> None:
        """A frame set as run_capture's on_frame_set hands it (called on the pipeline's thread;
        use either this or `line`, from one thread). Depths and voxels are drawn on every
        `detail_every`-th frame set, skeletons on each."""
        self.log.set_frame(int(frame), int(timestamp_us))
        names = [s.name for s in self.log.rig.sensors] if self.log.rig is not None else []
        missing = [names[i] if i < len(names) else str(i) for i, d in enumerate(depths) if d is None]
        self.log.text("world/status", "missing: " + ", ".join(missing) if missing else "every sensor")
        detail = self.frame_sets % self.detail_every == 0
        self.frame_sets += 1
        if not detail:  # the last drawn depths and voxels stay until the next are drawn
            self.log.keep("world/depth/")
            self.log.keep("world/voxels/")
        if detail and self.log.rig is not None and len(depths) == len(names):
            self.log.depths(depths)
        for p in persons:
            joints = np.where(np.asarray(p["found"])[:, None], p["joints_m"], np.nan)
            self.log.skeleton(f"world/skeleton/p{int(p['id'])}", joints, ESTIMATE_RGB)
            if detail and p.get("voxel_centres_m") is not None:
                self.log.voxels(int(p["id"]), p["voxel_centres_m"], float(p["voxel_size_m"]), p["voxel_parts"])

    def close(self) -> None:
        self.log.finish()
        self.rec.flush()
        if self.save is not None:
            self.rec.disconnect()
