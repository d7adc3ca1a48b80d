"""A dataset (and what the pipeline makes of it) as a rerun recording (pip `rerun-sdk`).

Entities, in world coordinates (metres, Z up):

    world/sensors/<sensor>           each sensor's pose (world_from_camera), static
    world/sensors/<sensor>/camera    its pinhole (intrinsics), drawn as a frustum, static
    world/depth/<sensor>             per frame, its depth image back-projected (every k-th pixel)
    world/voxels/p<id>               per frame, the carved voxels, coloured by predicted part
    world/skeleton/p<id>             per frame, the estimated joints, and .../bones
    world/truth                      per frame, the true joints (joints.csv), and .../bones

on two timelines: `frame` (the frame number) and `time` (the frame set's timestamp).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from voxmocap import _core
from voxmocap.skeleton import JOINT_NAMES
from voxmocap.viewer.drawing import ESTIMATE_RGB, TRUTH_RGB, bone_segments, part_colours

SENSOR_RGB = ((230, 90, 90), (90, 200, 90), (90, 120, 240), (220, 180, 60), (200, 90, 220), (60, 200, 200))
FRUSTUM_DEPTH_M = 0.3


def _rerun():
    try:
        import rerun as rr
    except ImportError:
        raise RuntimeError("the viewer needs the rerun-sdk package (pip install 'voxmocap[viewer]')") from None
    return rr


def parse_frames(text: str | None, num_frames: int) -> range:
    """'A:B' (either end may be left out, B exclusive) as frames of a sequence."""
    if text is None:
        return range(num_frames)
    parts = text.split(":")
    if len(parts) != 2:
        raise ValueError(f"--frames must be A:B (for example 0:30), got {text!r}")
    try:
        start = int(parts[0]) if parts[0].strip() else 0
        stop = int(parts[1]) if parts[1].strip() else num_frames
    except ValueError:
        raise ValueError(f"--frames must be A:B with whole numbers, got {text!r}") from None
    if not 0 <= start < stop:
        raise ValueError(f"--frames {text}: need 0 <= A < B")
    if start >= num_frames:
        raise ValueError(f"--frames {text}: the sequence has {num_frames} frames")
    return range(start, min(stop, num_frames))


@dataclass
class ViewStats:
    frames: int = 0
    entities: set = field(default_factory=set)


class RigLogger:
    """Logs frames of one rig (None: skeletons only) into a rerun recording stream."""

    def __init__(self, rec, rig: _core.Rig | None, point_stride: int = 4):
        self.rr = _rerun()
        self.rec = rec
        self.rig = rig
        self.point_stride = max(1, int(point_stride))
        self.stats = ViewStats()
        self._shown: set[str] = set()
        self._shown_before: set[str] = set()
        self._log("world", self.rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        for i, s in enumerate(rig.sensors if rig is not None else []):  # no rig: no sensors drawn
            m = np.asarray(s.world_from_camera)
            k = s.intrinsics
            self._log(f"world/sensors/{s.name}", self.rr.Transform3D(translation=m[:3, 3], mat3x3=m[:3, :3]),
                      static=True)
            self._log(f"world/sensors/{s.name}/camera",
                      self.rr.Pinhole(image_from_camera=[[k.fx, 0, k.cx], [0, k.fy, k.cy], [0, 0, 1]],
                                      resolution=[k.width, k.height], camera_xyz=self.rr.ViewCoordinates.RDF,
                                      image_plane_distance=FRUSTUM_DEPTH_M, color=SENSOR_RGB[i % len(SENSOR_RGB)]),
                      static=True)

    def _log(self, path: str, what, static: bool = False) -> None:
        self.rec.log(path, what, static=static)
        self.stats.entities.add(path)
        if not static:
            self._shown.add(path)

    def _close_frame(self) -> None:
        # Persons come and go: what the last frame showed and this one did not is cleared.
        for path in sorted(self._shown_before - self._shown):
            self.rec.log(path, self.rr.Clear(recursive=False))
        self._shown_before, self._shown = self._shown, set()

    def set_frame(self, frame: int, timestamp_us: int) -> None:
        if self.stats.frames:
            self._close_frame()
        self.rec.set_time("frame", sequence=int(frame))
        self.rec.set_time("time", duration=float(timestamp_us) / 1e6)
        self.stats.frames += 1

    def finish(self) -> None:
        if self.stats.frames:
            self._close_frame()

    def depths(self, depths: list[np.ndarray]) -> None:
        step = self.point_stride
        for i, (s, d) in enumerate(zip(self.rig.sensors, depths)):
            if d is None:  # a sensor missing from the frame set
                continue
            sub = np.zeros_like(d)
            sub[::step, ::step] = d[::step, ::step]
            points = _core.back_project(s, np.ascontiguousarray(sub))
            self._log(f"world/depth/{s.name}",
                      self.rr.Points3D(points, colors=SENSOR_RGB[i % len(SENSOR_RGB)], radii=0.004))

    def voxels(self, person_id: int, centres_m: np.ndarray, voxel_size_m: float, parts: np.ndarray | None) -> None:
        colours = part_colours(parts) if parts is not None else np.full((len(centres_m), 3), 160, np.uint8)
        self._log(f"world/voxels/p{person_id}",
                  self.rr.Boxes3D(centers=centres_m, half_sizes=[0.5 * voxel_size_m] * 3, colors=colours,
                                  fill_mode=self.rr.components.FillMode.Solid))

    def keep(self, prefix: str) -> None:
        """What the last frame showed under prefix stays shown on this one (not cleared),
        for content drawn only every few frames."""
        self._shown |= {p for p in self._shown_before if p.startswith(prefix)}

    def text(self, path: str, message: str) -> None:
        """A line of text at path on this frame (a status: the sensors missing, a warning)."""
        self._log(path, self.rr.TextLog(message))

    def skeleton(self, path: str, joints_m: np.ndarray, rgb) -> None:
        ok = np.isfinite(joints_m).all(axis=1)
        self._log(path, self.rr.Points3D(joints_m[ok], colors=rgb, radii=0.025,
                                         labels=[n for n, k in zip(JOINT_NAMES, ok) if k]))
        segs = bone_segments(joints_m)
        self._log(f"{path}/bones", self.rr.LineStrips3D(segs, colors=rgb, radii=0.008))


def view_dataset(dataset_path: str | Path, model_path: str | Path | None = None, frames: str | None = None,
                 sequence: str | None = None, save: str | Path | None = None, point_stride: int = 4,
                 picture: str | Path | None = None, progress: bool = False) -> ViewStats:
    """Logs a dataset sequence (its first unless named) to rerun: saved to `save` (.rrd),
    else sent to a viewer spawned for it. With a model, the carved voxels by predicted part
    and the estimated skeletons; without, the carved voxels in grey. `picture`: the first
    of the frames also drawn with matplotlib as a PNG (for pages that cannot embed rerun)."""
    from voxmocap.tracking.skeleton_tracker import SkeletonTracker, follows
    from voxmocap.io.dataset import Dataset
    from voxmocap.io.model_file import load_forest
    from voxmocap.terminal import Progress
    from voxmocap.tracking.reconstruction import ReconstructionConfig, from_turned, reconstruct

    rr = _rerun()
    ds = Dataset(dataset_path)
    name = sequence or ds.sequence_names[0]
    seq = ds.sequence(name)
    picked = parse_frames(frames, seq.num_frames)
    tracker = None
    recon = ReconstructionConfig()
    if model_path is not None:
        tracker = SkeletonTracker(ds.rig, ds.backgrounds(), load_forest(model_path), keep_voxels=True)
        recon = tracker.reconstruction
    rec = rr.RecordingStream("voxmocap", recording_id=f"{Path(dataset_path).name}/{name}")
    if save is not None:
        rec.save(str(save))
    else:
        rec.spawn()
    log = RigLogger(rec, ds.rig, point_stride)
    bar = Progress(len(picked), "view", enabled=progress)
    truth = seq.joints_m
    earlier, previous_us = None, None   # the frame set the next one follows, as evaluation does
    for f in picked:
        depths = seq.depth(f)
        timestamp_us = int(seq.frame_times_us[f])
        log.set_frame(f, timestamp_us)
        log.depths(depths)
        shown = []   # (voxel centres, parts, joints) a person
        if tracker is not None:
            result = tracker.process(depths, earlier if follows(previous_us, timestamp_us) else None)
            earlier, previous_us = result, timestamp_us
            for s in result.skeletons:
                centres = parts = None
                if s.carved is not None:
                    centres = s.carved.centres_m.astype(np.float64)
                    if tracker.canonical_heading:
                        centres = from_turned(centres, s.yaw_rad, s.pivot_m)
                    parts = s.posteriors.argmax(axis=1)
                    log.voxels(s.person_id, centres, s.carved.grid.voxel_size_m, parts)
                log.skeleton(f"world/skeleton/p{s.person_id}", s.joints_m, ESTIMATE_RGB)
                shown.append((centres, parts, s.joints_m))
        else:
            for p in reconstruct(ds.rig, ds.backgrounds(), depths, recon).persons:
                log.voxels(p.person.id, p.carved.centres_m, p.carved.grid.voxel_size_m, None)
                shown.append((p.carved.centres_m.astype(np.float64), None, None))
        if truth is not None and np.isfinite(truth[f]).any():
            log.skeleton("world/truth", truth[f], TRUTH_RGB)
        if picture is not None and f == picked[0]:
            _picture(picture, ds, seq, f, depths, shown)
        bar.update()
    bar.close()
    log.finish()
    rec.flush()
    if save is not None:
        rec.disconnect()
    return log.stats


def _picture(path, ds, seq, frame: int, depths, shown) -> None:
    """The frame as a PNG: the person nearest the true pelvis (or the first), its voxels and
    skeleton, the true skeleton, and the depth points around it."""
    from voxmocap.viewer.drawing import save_frame_picture

    truth = seq.joints_m[frame] if seq.joints_m is not None else None
    if not shown:
        voxels = parts = estimate = None
    else:
        if truth is not None and np.isfinite(truth).any():
            target = np.nanmean(truth, axis=0)
            shown = sorted(shown, key=lambda p: np.linalg.norm(np.nanmean(p[0], axis=0)[:2] - target[:2])
                           if p[0] is not None else np.inf)
        voxels, parts, estimate = shown[0]
    points = np.concatenate([_core.back_project(s, np.ascontiguousarray(d)) for s, d in zip(ds.rig.sensors, depths)])
    if voxels is not None and len(voxels):
        lo, hi = voxels.min(axis=0) - 0.3, voxels.max(axis=0) + 0.3
        points = points[np.all((points >= lo) & (points <= hi), axis=1)]
    save_frame_picture(path, title=f"{seq.name}, frame {frame}" + (": voxels by predicted part" if parts is not None else ""),
                       voxels_m=voxels, parts=parts, estimate_m=estimate, truth_m=truth, points_m=points)


def read_recording(path: str | Path) -> dict[str, dict]:
    """What an .rrd holds, through rerun's own reader: per entity path its number of rows
    (log calls), the timelines, the components, and the number of instances (points,
    boxes, strips) summed over rows per component."""
    from rerun.chunk import RrdReader

    out: dict[str, dict] = {}
    store = RrdReader(str(path)).stream().collect()
    for chunk in store.stream():
        e = out.setdefault(chunk.entity_path, {"rows": 0, "static": chunk.is_static, "timelines": set(),
                                               "instances": {}})
        e["rows"] += chunk.num_rows
        e["timelines"].update(chunk.timeline_names)
        batch = chunk.to_record_batch()
        for name, column in zip(batch.schema.names, batch.columns):
            if ":" not in name or name in chunk.timeline_names:
                continue
            counts = column.value_lengths() if hasattr(column, "value_lengths") else None
            total = int(np.nansum(counts.to_numpy(zero_copy_only=False))) if counts is not None else len(column)
            e["instances"][name] = e["instances"].get(name, 0) + total
    return out
