"""Calibration sessions of the studio: a ball of known radius on a thin stick moved along a
seeded random path through the capture volume, seen by sensors that stand a little off
their nominal poses and whose clocks are offset.

The dataset's rig.json is the nominal rig (what a user would write down); the true rig, the
one the depth was rendered from, is saved beside it as rig_true.json so that a calibration
can be scored. Each sensor's frame f carries the timestamp f * period on its own clock and
shows the ball at the rig time f * period + time_offset_us (the true rig's offset), which is
what `time_offset_us` means in rig.json: added to a sensor's timestamps it gives rig time.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

TRUE_RIG_FILE = "rig_true.json"
SEQUENCE_NAME = "calib0000"
STICK_RADIUS_M = 0.012
STICK_LENGTH_M = 0.9
BALL_ID = 30
STICK_ID = 31


def parse_target(text: str) -> float:
    """The ball radius (m) of a target spec 'sphere:R' (R in metres)."""
    kind, sep, value = str(text).partition(":")
    if kind != "sphere" or not sep:
        raise ValueError(f"calibration target '{text}': expected 'sphere:RADIUS_M', e.g. sphere:0.20")
    try:
        radius = float(value)
    except ValueError:
        raise ValueError(f"calibration target '{text}': radius '{value}' is not a number") from None
    if not 0.02 <= radius <= 1.0:
        raise ValueError(f"calibration target '{text}': radius must be within 0.02-1.0 m, got {radius}")
    return radius


@dataclass
class BallPath:
    """A smooth closed-form path: per axis two sinusoids around a centre (world metres)."""

    centre_m: np.ndarray         # (3,)
    amplitude_m: np.ndarray      # (3, 2)
    frequency_hz: np.ndarray     # (3, 2)
    phase_rad: np.ndarray        # (3, 2)
    stick_phase_rad: float

    @classmethod
    def random(cls, rng: np.random.Generator, duration_s: float, half_extent_m: float = 0.8,
               z_range_m: tuple[float, float] = (0.5, 1.8)) -> "BallPath":
        half = np.array([half_extent_m, half_extent_m, 0.5 * (z_range_m[1] - z_range_m[0])])
        centre = np.array([0.0, 0.0, 0.5 * (z_range_m[0] + z_range_m[1])])
        share = rng.uniform(0.6, 0.8, 3)
        amplitude = np.stack([half * share, half * (1 - share) * 0.9], axis=1)
        # At least about one cycle over the session, so that a short one spans the volume too.
        slowest = max(0.2, 0.9 / max(duration_s, 1e-3))
        base = rng.uniform(slowest, slowest * 1.6, 3)
        frequency = np.stack([base, base * rng.uniform(1.8, 2.6, 3)], axis=1)
        phase = rng.uniform(0, 2 * math.pi, (3, 2))
        return cls(centre, amplitude, frequency, phase, float(rng.uniform(0, 2 * math.pi)))

    def at(self, t_s: float) -> np.ndarray:
        w = 2 * math.pi * self.frequency_hz
        return self.centre_m + np.sum(self.amplitude_m * np.sin(w * t_s + self.phase_rad), axis=1)

    def stick_direction(self, t_s: float) -> np.ndarray:
        """Unit vector from the ball's centre along the stick: downwards, slowly turning."""
        a = self.stick_phase_rad + 0.7 * t_s
        d = np.array([0.45 * math.cos(a), 0.45 * math.sin(a), -1.0])
        return d / np.linalg.norm(d)

    def to_dict(self) -> dict:
        return {"centre_m": self.centre_m.tolist(), "amplitude_m": self.amplitude_m.tolist(),
                "frequency_hz": self.frequency_hz.tolist(), "phase_rad": self.phase_rad.tolist(),
                "stick_phase_rad": self.stick_phase_rad}


def _rotation(axis_angle: np.ndarray) -> np.ndarray:
    angle = float(np.linalg.norm(axis_angle))
    if angle < 1e-15:
        return np.eye(3)
    k = axis_angle / angle
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx


def perturb_rig(nominal, rng: np.random.Generator, rotation_deg: float, translation_m: float,
                max_time_offset_us: int):
    """The true rig: every sensor's pose off its nominal one by a random rotation of about
    rotation_deg (about its own centre) and a shift of about translation_m, and every sensor
    but the first given a clock offset within +-max_time_offset_us."""
    from voxmocap import _core

    sensors = []
    for i, s in enumerate(nominal.sensors):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        angle = math.radians(rotation_deg) * rng.uniform(0.5, 1.0)
        shift = rng.normal(size=3)
        shift *= translation_m * rng.uniform(0.5, 1.0) / np.linalg.norm(shift)
        m = np.array(s.world_from_camera, order="C")
        m[:3, :3] = _rotation(axis * angle) @ m[:3, :3]
        m[:3, 3] += shift
        offset = 0 if i == 0 else int(rng.integers(-max_time_offset_us, max_time_offset_us + 1))
        sensors.append(_core.Sensor(s.name, s.intrinsics, m, offset))
    return _core.Rig(sensors)


def ball_scene(path: BallPath, t_s: float, radius_m: float, furnished: bool = True, stick: bool = True):
    from voxmocap import _core
    from voxmocap.studio.scenes import room

    centre = path.at(t_s)
    solids = room(chair=furnished) + [_core.Solid.sphere(centre, radius_m, BALL_ID)]
    if stick:
        d = path.stick_direction(t_s)
        solids.append(_core.Solid.cylinder(centre + d * radius_m * 0.98, centre + d * (radius_m + STICK_LENGTH_M),
                                           STICK_RADIUS_M, STICK_ID))
    return _core.AnalyticScene(solids)


def _noise_seed(*keys: int) -> int:
    return int(np.random.SeedSequence(list(keys)).generate_state(1, np.uint64)[0])


def simulate_calibration(config, nominal, noise, out: str | Path, progress: bool = True,
                         overwrite: bool = False) -> Path:
    """Writes a calibration session for `config` (a SimulateConfig with calibration_target
    set) around the `nominal` rig, through the sensor model `noise` (None: clean depth):
    background frames of the empty room, one sequence of config.frames frames of the ball,
    rig.json (nominal) and rig_true.json. Returns the dataset.json path."""
    from voxmocap import __version__, _core
    from voxmocap.io.dataset import DatasetWriter, SequenceWriter
    from voxmocap.studio.scenes import render_rig, room
    from voxmocap.terminal import Progress

    radius = parse_target(config.calibration_target)
    rng = np.random.default_rng([config.seed, 17])
    true_rig = perturb_rig(nominal, rng, config.calibration_pose_error_deg, config.calibration_pose_error_m,
                           config.calibration_time_offset_us)
    period_us = int(round(1e6 / 30.0))
    duration_s = config.frames * period_us * 1e-6
    path = BallPath.random(rng, duration_s)
    provenance = {
        "generator": "voxmocap simulate (calibration session)",
        "voxmocap_version": __version__,
        "config": config.to_dict(),
        "sensor_model": json.loads(noise.to_json()) if noise is not None else None,
        "calibration": {"target": config.calibration_target, "radius_m": radius, "true_rig": TRUE_RIG_FILE,
                        "stick_radius_m": STICK_RADIUS_M, "path": path.to_dict()},
    }
    writer = DatasetWriter(out, nominal, 30.0, provenance, overwrite=overwrite)
    true_rig.save(str(writer.path / TRUE_RIG_FILE))

    def measured(sensor, depth, key):
        if noise is None:
            return depth
        return _core.apply_sensor_model(sensor.intrinsics, depth, noise, _noise_seed(config.seed, *key))

    backgrounds = render_rig(true_rig, room(chair=True))
    for f in range(config.background_frames):
        writer.write_background(f, [measured(s, backgrounds[i][0], (1_000_003, f, i))
                                    for i, s in enumerate(true_rig.sensors)])

    names = [s.name for s in true_rig.sensors]
    seq = SequenceWriter(writer.path, SEQUENCE_NAME, names, with_labels=False)
    bar = Progress(config.frames, f"simulate calibration {config.frames} frames", enabled=progress)
    for f in range(config.frames):
        depths = []
        for i, sensor in enumerate(true_rig.sensors):
            t_s = (f * period_us + sensor.time_offset_us) * 1e-6
            depth, _ = ball_scene(path, t_s, radius).render(sensor, 8.0)
            depths.append(measured(sensor, depth, (0, f, i)))
        seq.write_frame(f, depths, None, None, f * period_us, [f * period_us] * len(names))
        bar.update()
    bar.close()
    writer.add_sequence(seq.close({"kind": "calibration", "target": config.calibration_target}))
    return writer.close()


def ball_centres(dataset_path: str | Path, times_us: np.ndarray, sensor: str) -> np.ndarray:
    """The true ball centres (world m) of a simulated session at a sensor's timestamps (its
    own clock), from the recorded path and the true rig: what tests score against."""
    from voxmocap.io.rig import load_rig

    root = Path(dataset_path)
    meta = json.loads((root / "dataset.json").read_text())
    p = meta["provenance"]["calibration"]["path"]
    path = BallPath(np.array(p["centre_m"]), np.array(p["amplitude_m"]), np.array(p["frequency_hz"]),
                    np.array(p["phase_rad"]), float(p["stick_phase_rad"]))
    rig = load_rig(root / TRUE_RIG_FILE)
    offset = rig.sensors[rig.index_of(sensor)].time_offset_us
    return np.array([path.at((t + offset) * 1e-6) for t in np.asarray(times_us)])
