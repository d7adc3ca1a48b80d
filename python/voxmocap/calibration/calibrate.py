"""`calibrate`: a rig.json from a dataset folder of a ball waved through the capture volume.

    1. per sensor and frame: the ball's centre in the camera frame (foreground against the
       background frames, RANSAC sphere of the known radius, least-squares refinement);
    2. every sensor's track registered to the reference sensor's frame and clock (closed
       form, then one joint refinement of all poses, time offsets and the fused track, with
       outlier rejection);
    3. the floor of the empty scene (background frames of all sensors, in the reference's
       frame) gives Z up and height 0; x is the reference's view on the floor; the origin
       lies under the centre of the ball's track.

The report says, per sensor, how far its centres lie from the fused track, how many frames
it used, its time offset, and warns where the residual or the coverage is poor.
"""

from __future__ import annotations

import json
import logging
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

log = logging.getLogger(__name__)

# Warnings in the report.
MAX_GOOD_RMS_MM = 10.0      # residual of the centres against the fused track
MIN_GOOD_FRAMES = 30        # frames with the ball used
MIN_GOOD_SPREAD_M = 0.20    # the centres' spread off a line (second principal std)
RADIUS_WARNING = 0.07       # the fitted radius against the given one: a warning beyond this share,
RADIUS_ERROR = 0.15         # and no calibration beyond this one
MIN_FRAMES = 8              # below this a sensor cannot be calibrated at all
CHUNK_FRAMES = 32           # frames per detection call (memory: 32 x 640 x 480 x 2 bytes)


class CalibrationError(ValueError):
    """Input that cannot give a calibration; the message names the sensor and what is missing."""


@dataclass
class CalibrationResult:
    rig: object                      # _core.Rig, in the world frame of the floor
    report: dict = field(default_factory=dict)

    @property
    def warnings(self) -> list[str]:
        return list(self.report.get("warnings", []))


def save_rig_atomic(rig, path: str | Path) -> Path:
    """Writes rig.json through a temporary file in the same folder and a rename, so that a
    reader never sees half a file and a failed write leaves the old one."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        tmp.write_text(rig.to_json() + "\n")
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def _open_dataset(source):
    from voxmocap.io.dataset import Dataset

    if isinstance(source, Dataset):
        return source
    path = Path(source)
    if path.suffix.lower() == ".oni":
        raise CalibrationError(f"{path}: .oni recordings are read by the capture package; import the "
                               "recording into a dataset folder first")
    return Dataset(path)


def _spread_off_line(points: np.ndarray) -> float:
    if len(points) < 3:
        return 0.0
    eig = np.sort(np.linalg.eigvalsh(np.cov(points.T)))
    return float(math.sqrt(max(eig[1], 0.0)))


def _is_identity_rig(rig) -> bool:
    return all(np.allclose(np.array(s.world_from_camera), np.eye(4)) for s in rig.sensors)


def detect_tracks(dataset, radius_m: float, sequences: list[str] | None = None, detector=None,
                  progress: bool = False) -> list[dict]:
    """Per sensor {name, timestamps_us, centres_m, found, fitted_radius_m, frames}: the ball's
    centres (camera frame) in every frame of the chosen sequences, on the sensor's clock.
    Sequences after the first are moved 10 s past the previous one's end, so that tracks
    of different sequences never meet in time."""
    from voxmocap import _core
    from voxmocap.io.dataset import DatasetError
    from voxmocap.terminal import Progress

    config = detector or _core.BallDetectorConfig()
    config.radius_m = radius_m
    config.validate()
    seqs = dataset.sequences() if sequences is None else [dataset.sequence(n) for n in sequences]
    if not seqs:
        raise CalibrationError(f"{dataset.path}: no sequences to calibrate from")
    backgrounds = dataset.backgrounds()
    names = dataset.sensors
    per = [{"name": n, "timestamps_us": [], "centres_m": [], "found": [], "fitted_radius_m": [], "frames": 0,
            "unreadable": 0} for n in names]
    shift = 0
    bar = Progress(sum(len(s) for s in seqs), "calibrate: finding the ball", enabled=progress)
    for seq in seqs:
        stamps = seq.timestamps_us.astype(np.int64) + shift
        for start in range(0, len(seq), CHUNK_FRAMES):
            frames = range(start, min(len(seq), start + CHUNK_FRAMES))
            for s, name in enumerate(names):
                k = dataset.rig.sensors[s].intrinsics
                # A frame a sensor lacks (it dropped out while recording) or cannot be read
                # counts as one where it did not see the ball; calibrate() says how many.
                images = []
                for f in frames:
                    try:
                        images.append(seq.sensor_depth(f, s))
                    except DatasetError:
                        per[s]["unreadable"] += 1
                        images.append(np.zeros((k.height, k.width), dtype=np.uint16))
                stack = np.ascontiguousarray(np.stack(images))
                det = _core.detect_balls(k, stack, backgrounds[s], config)
                for j, f in enumerate(frames):
                    per[s]["frames"] += 1
                    per[s]["found"].append(bool(det["found"][j]))
                    if det["found"][j]:
                        per[s]["timestamps_us"].append(int(stamps[f, s]))
                        per[s]["centres_m"].append(det["centre_m"][j])
                        per[s]["fitted_radius_m"].append(float(det["fitted_radius_m"][j]))
            bar.update(len(frames))
        shift = int(stamps.max()) + 10_000_000
    bar.close()
    for t in per:
        t["timestamps_us"] = np.array(t["timestamps_us"], dtype=np.int64)
        t["centres_m"] = np.array(t["centres_m"], dtype=np.float64).reshape(-1, 3)
        t["fitted_radius_m"] = np.array(t["fitted_radius_m"])
    return per


def calibrate(source, target_radius_m: float, reference: str | None = None, *, sequences: list[str] | None = None,
              out: str | Path | None = None, report_dir: str | Path | None = None,
              estimate_time_offsets: bool = True, max_time_offset_us: float = 100_000,
              detector=None, registration=None, progress: bool = False) -> CalibrationResult:
    """Calibrates the rig of a dataset folder (or a Dataset) from a ball of radius
    target_radius_m. `reference` names the sensor whose frame and clock the others are
    registered to (default: the dataset's first). Writes rig.json to `out` (atomically) and the
    report (report.json, tracks_top.png) into `report_dir` when given.

    CalibrationError names the sensor that never saw the ball, saw it too rarely, has no common
    view with the reference, or the radius that does not match the ball seen."""
    from voxmocap import _core

    dataset = _open_dataset(source)
    nominal = dataset.rig
    names = dataset.sensors
    if len(names) < 2:
        raise CalibrationError(f"{dataset.path}: calibration needs at least 2 sensors, the rig has {len(names)}")
    ref_name = reference or names[0]
    if ref_name not in names:
        raise CalibrationError(f"reference sensor '{ref_name}' is not in the rig (sensors: {names})")
    ref = names.index(ref_name)

    tracks = detect_tracks(dataset, target_radius_m, sequences, detector, progress)
    warnings: list[str] = [f"sensor '{t['name']}': {t['unreadable']} of {t['frames']} frames missing or unreadable "
                           "(left out)" for t in tracks if t["unreadable"]]
    # Radius: the free-radius fits against the given one, on the sensors that found the ball.
    # Centres fitted with the wrong radius sit off the true ones along each view: poses
    # computed from them would look plausible and be wrong.
    wrong = []
    for t in tracks:
        if len(t["fitted_radius_m"]) >= MIN_FRAMES:
            fitted = float(np.median(t["fitted_radius_m"]))
            t["median_fitted_radius_m"] = fitted
            line = f"sensor '{t['name']}': the ball it sees has a radius of {fitted:.3f} m, not the {target_radius_m:.3f} m given"
            if abs(fitted - target_radius_m) > RADIUS_ERROR * target_radius_m:
                wrong.append(line)
            elif abs(fitted - target_radius_m) > RADIUS_WARNING * target_radius_m:
                warnings.append(line + " (check --target)")
    if wrong:
        raise CalibrationError("; ".join(wrong) + ": give the ball's true radius (--target sphere:RADIUS_M)")
    missing = [t for t in tracks if len(t["timestamps_us"]) < MIN_FRAMES]
    if missing:
        lines = [f"sensor '{t['name']}' found the ball in {len(t['timestamps_us'])} of {t['frames']} frames"
                 for t in missing]
        raise CalibrationError(
            "; ".join(lines) + f" (need at least {MIN_FRAMES}): it never saw the ball, or the ball is not a "
            f"sphere of radius {target_radius_m:.3f} m (check --target), or its background frames show the ball")

    config = registration or _core.TrackRegistrationConfig()
    config.reference = ref
    config.frame_period_us = 1e6 / dataset.frame_rate_hz
    config.estimate_time_offsets = estimate_time_offsets
    config.max_time_offset_us = max_time_offset_us
    config.min_common = max(config.min_common, MIN_FRAMES)
    try:
        reg = _core.register_tracks([(t["name"], t["timestamps_us"], t["centres_m"]) for t in tracks], config)
    except ValueError as e:
        raise CalibrationError(str(e)) from None

    # The floor, from every sensor's empty scene mapped into the reference's frame.
    ref_from_camera = [np.array(s.reference_from_camera) for s in reg.sensors]
    if _is_identity_rig(nominal):
        up_hint = np.array([0.0, -1.0, 0.0])  # image up: the sensor stands roughly upright
    else:
        up_hint = np.array(nominal.sensors[ref].world_from_camera)[:3, :3].T @ np.array([0.0, 0.0, 1.0])
    try:
        floor = _core.fit_floor_plane(dataset.backgrounds(), [s.intrinsics for s in nominal.sensors],
                                      ref_from_camera, up_hint, _core.FloorConfig())
    except ValueError as e:
        raise CalibrationError(f"floor: {e}") from None
    mapped = []
    for t, s, m in zip(tracks, reg.sensors, ref_from_camera):
        used = np.asarray(s.used)
        mapped.append(t["centres_m"] @ m[:3, :3].T + m[:3, 3])
        mapped[-1] = mapped[-1][used]
    centre = np.concatenate(mapped).mean(axis=0)
    world_from_ref = np.array(_core.world_from_floor(floor, np.array([0.0, 0.0, 1.0]), centre))

    ref_offset = nominal.sensors[ref].time_offset_us
    sensors = []
    for s, (sensor, r) in enumerate(zip(nominal.sensors, reg.sensors)):
        offset = int(round(ref_offset + r.time_offset_us)) if estimate_time_offsets else sensor.time_offset_us
        sensors.append(_core.Sensor(sensor.name, sensor.intrinsics, np.ascontiguousarray(world_from_ref @ ref_from_camera[s]), offset))
    rig = _core.Rig(sensors)

    report = _report(dataset, tracks, reg, floor, world_from_ref, rig, ref, target_radius_m, warnings)
    for w in report["warnings"]:
        log.warning("calibrate: %s", w)
    if out is not None:
        save_rig_atomic(rig, out)
        report["rig_json"] = str(out)
    if report_dir is not None:
        write_report(report, tracks, reg, world_from_ref, rig, report_dir)
    return CalibrationResult(rig, report)


def _report(dataset, tracks, reg, floor, world_from_ref, rig, ref, radius_m, warnings) -> dict:
    per_sensor = []
    for s, (t, r) in enumerate(zip(tracks, reg.sensors)):
        used = np.asarray(r.used)
        m = world_from_ref @ np.array(r.reference_from_camera)
        world = (t["centres_m"] @ m[:3, :3].T + m[:3, 3])[used]
        spread = _spread_off_line(world)
        entry = {
            "sensor": t["name"],
            "frames": t["frames"],
            "frames_with_ball": int(len(t["timestamps_us"])),
            "frames_used": int(r.num_used),
            "outliers": int(r.num_observations - r.num_used),
            "residual_rms_mm": round(1e3 * r.rms_m, 2),
            "residual_median_mm": round(1e3 * r.median_m, 2),
            "time_offset_us": int(rig.sensors[s].time_offset_us),
            "fitted_radius_m": (round(t["median_fitted_radius_m"], 4) if "median_fitted_radius_m" in t else None),
            "spread_m": round(spread, 3),
            "camera_height_m": round(float(np.array(rig.sensors[s].world_from_camera)[2, 3]), 4),
            "reference": s == ref,
        }
        if entry["residual_rms_mm"] > MAX_GOOD_RMS_MM:
            warnings.append(f"sensor '{t['name']}': its centres lie {entry['residual_rms_mm']:.1f} mm (rms) from "
                            f"the fused track (over {MAX_GOOD_RMS_MM:.0f} mm): poor calibration")
        if r.num_used < MIN_GOOD_FRAMES:
            warnings.append(f"sensor '{t['name']}': used only {r.num_used} frames with the ball "
                            f"(fewer than {MIN_GOOD_FRAMES}): poor coverage")
        if spread < MIN_GOOD_SPREAD_M:
            warnings.append(f"sensor '{t['name']}': saw the ball in few places (spread {spread:.2f} m off a line, "
                            f"less than {MIN_GOOD_SPREAD_M:.2f} m): move it through the whole volume")
        per_sensor.append(entry)
    return {
        "dataset": str(dataset.path),
        "target_radius_m": radius_m,
        "reference": tracks[ref]["name"],
        "sensors": per_sensor,
        "floor": {"inliers": int(floor.num_inliers), "rms_mm": round(1e3 * floor.rms_m, 2)},
        "iterations": int(reg.iterations),
        "outlier_rounds": int(reg.outlier_rounds),
        "warnings": warnings,
    }


def write_report(report: dict, tracks, reg, world_from_ref, rig, folder: str | Path) -> Path:
    """report.json and tracks_top.png (the tracks seen from above) into `folder`."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(7, 7))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    times = np.asarray(reg.track_times_us)
    track = np.asarray(reg.track_m) @ world_from_ref[:3, :3].T + world_from_ref[:3, 3]
    seen = np.zeros(len(times), dtype=bool)
    for t, r in zip(tracks, reg.sensors):
        if len(t["timestamps_us"]):
            k = np.clip(np.round((t["timestamps_us"] + r.time_offset_us - times[0]) / (times[1] - times[0])),
                        0, len(times) - 1).astype(int)
            seen[k] = True
    ax.plot(track[seen, 0], track[seen, 1], color="0.6", lw=1, label="fused track", zorder=1)
    for s, (t, r) in enumerate(zip(tracks, reg.sensors)):
        c = colours[s % len(colours)]
        m = world_from_ref @ np.array(r.reference_from_camera)
        world = t["centres_m"] @ m[:3, :3].T + m[:3, 3]
        used = np.asarray(r.used)
        ax.scatter(world[used, 0], world[used, 1], s=6, color=c, label=f"{t['name']} ({used.sum()} used)", zorder=2)
        if (~used).any():
            ax.scatter(world[~used, 0], world[~used, 1], s=30, marker="x", color=c, zorder=3)
        pose = np.array(rig.sensors[s].world_from_camera)
        eye, forward = pose[:3, 3], pose[:3, 2]
        ax.plot(eye[0], eye[1], marker="^", ms=10, color=c, zorder=4)
        ax.annotate("", xy=(eye[0] + 0.5 * forward[0], eye[1] + 0.5 * forward[1]), xytext=(eye[0], eye[1]),
                    arrowprops={"arrowstyle": "->", "color": c})
        ax.text(eye[0], eye[1] + 0.12, t["name"], color=c, ha="center")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("calibration: ball centres seen from above (x = outlier)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(folder / "tracks_top.png", dpi=100)
    plt.close(fig)
    report = dict(report, plot="tracks_top.png")
    tmp = folder / ".report.json.tmp"
    tmp.write_text(json.dumps(report, indent=2) + "\n")
    os.replace(tmp, folder / "report.json")
    return folder / "report.json"


def _yaw_shift_alignment(a_xy: np.ndarray, b_xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The 2-D rotation and shift mapping points a onto b (least squares)."""
    ma, mb = a_xy.mean(axis=0), b_xy.mean(axis=0)
    h = (a_xy - ma).T @ (b_xy - mb)
    u, _, vt = np.linalg.svd(h)
    d = np.diag([1.0, np.sign(np.linalg.det(vt.T @ u.T))])
    r = vt.T @ d @ u.T
    return r, mb - r @ ma


def _rotation_deg(a: np.ndarray, b: np.ndarray) -> float:
    c = (np.trace(a.T @ b) - 1) / 2
    return math.degrees(math.acos(min(1.0, max(-1.0, c))))


def world_alignment(calibrated, true) -> np.ndarray:
    """(4, 4) the yaw about Z and the horizontal shift that best map the calibrated cameras'
    positions onto the true ones (least squares): a calibration fixes its own world frame
    (Z up from the floor, x along the reference's view), which differs from another rig's by
    just such a motion."""
    names = [s.name for s in true.sensors]
    cal = {s.name: s for s in calibrated.sensors}
    tru = {s.name: s for s in true.sensors}
    if set(cal) != set(tru):
        raise ValueError(f"world_alignment: sensors differ ({sorted(cal)} against {sorted(tru)})")
    c_xy = np.array([np.array(cal[n].world_from_camera)[:2, 3] for n in names])
    t_xy = np.array([np.array(tru[n].world_from_camera)[:2, 3] for n in names])
    r2, shift = _yaw_shift_alignment(c_xy, t_xy)
    align = np.eye(4)
    align[:2, :2], align[:2, 3] = r2, shift
    return align


def in_world_of(calibrated, true):
    """The calibrated rig with its cameras moved by world_alignment into the true rig's world
    frame (poses relative to each other, heights and time offsets unchanged): what to evaluate a
    dataset rendered through the true rig with."""
    from voxmocap import _core

    align = world_alignment(calibrated, true)
    return _core.Rig([_core.Sensor(s.name, s.intrinsics, align @ np.array(s.world_from_camera), s.time_offset_us)
                      for s in calibrated.sensors])


def compare_rigs(calibrated, true, reference: str | None = None) -> dict:
    """Errors of a calibrated rig against the true one, per sensor:
    - relative to the reference (no choice of world frame enters): rotation (deg) and
      translation (mm) of reference_from_camera;
    - in the world frame, after the yaw and horizontal shift that best map the calibrated
      cameras onto the true ones (the floor fixes the rest): rotation (deg), translation (mm);
    - the floor: angle (deg) between the true and the calibrated up, camera height error (mm);
    - the time offset relative to the reference's (us)."""
    names = [s.name for s in true.sensors]
    ref_name = reference or names[0]
    cal = {s.name: s for s in calibrated.sensors}
    tru = {s.name: s for s in true.sensors}
    if set(cal) != set(tru):
        raise ValueError(f"compare_rigs: sensors differ ({sorted(cal)} against {sorted(tru)})")
    c_ref = np.array(cal[ref_name].world_from_camera)
    t_ref = np.array(tru[ref_name].world_from_camera)
    align = world_alignment(calibrated, true)
    out = {"reference": ref_name, "sensors": []}
    for n in names:
        c = np.array(cal[n].world_from_camera)
        t = np.array(tru[n].world_from_camera)
        rel_c = np.linalg.inv(c_ref) @ c
        rel_t = np.linalg.inv(t_ref) @ t
        aligned = align @ c
        up_c = c[:3, :3].T @ np.array([0, 0, 1.0])  # world up seen in the camera
        up_t = t[:3, :3].T @ np.array([0, 0, 1.0])
        out["sensors"].append({
            "sensor": n,
            "relative_rotation_deg": _rotation_deg(rel_c[:3, :3], rel_t[:3, :3]),
            "relative_translation_mm": 1e3 * float(np.linalg.norm(rel_c[:3, 3] - rel_t[:3, 3])),
            "world_rotation_deg": _rotation_deg(aligned[:3, :3], t[:3, :3]),
            "world_translation_mm": 1e3 * float(np.linalg.norm(aligned[:3, 3] - t[:3, 3])),
            "floor_angle_deg": math.degrees(math.acos(min(1.0, float(up_c @ up_t)))),
            "height_error_mm": 1e3 * float(c[2, 3] - t[2, 3]),
            "time_offset_error_us": float((cal[n].time_offset_us - cal[ref_name].time_offset_us)
                                          - (tru[n].time_offset_us - tru[ref_name].time_offset_us)),
        })
    for key in ("relative_rotation_deg", "relative_translation_mm", "world_rotation_deg", "world_translation_mm",
                "floor_angle_deg"):
        out[f"max_{key}"] = max(s[key] for s in out["sensors"])
    out["max_height_error_mm"] = max(abs(s["height_error_mm"]) for s in out["sensors"])
    out["max_time_offset_error_us"] = max(abs(s["time_offset_error_us"]) for s in out["sensors"])
    return out
