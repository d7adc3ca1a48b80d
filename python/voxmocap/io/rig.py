"""Sensor rigs: loading rig.json with field-named errors, and generating rings of sensors."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from voxmocap import _core
from voxmocap.io.files import read_text_limited

Rig = _core.Rig
Sensor = _core.Sensor
Intrinsics = _core.Intrinsics


def _find_non_finite(value: Any, path: str) -> str | None:
    """Path of the first NaN or infinite number in a parsed JSON value, or None."""
    if isinstance(value, float) and not math.isfinite(value):
        return path
    if isinstance(value, dict):
        for key, item in value.items():
            found = _find_non_finite(item, f"{path}.{key}")
            if found:
                return found
    if isinstance(value, list):
        for i, item in enumerate(value):
            found = _find_non_finite(item, f"{path}[{i}]")
            if found:
                return found
    return None


# rig.json beyond this is not a rig (the engine's limit, kMaxRigFileBytes).
MAX_RIG_BYTES = 16 << 20


def rig_from_dict(data: dict) -> Rig:
    """A validated rig from the parsed form of rig.json; ValueError names the bad field."""
    if not isinstance(data, dict):
        raise ValueError(f"rig: expected a JSON object, got {type(data).__name__}")
    bad = _find_non_finite(data, "rig")
    if bad:
        raise ValueError(f"{bad}: must be finite")
    return Rig.from_json(json.dumps(data))


def load_rig(path: str | Path) -> Rig:
    """Reads rig.json. Python's json accepts NaN, so NaN is reported with its field here;
    every other check is the engine's."""
    path = Path(path)
    text = read_text_limited(path, MAX_RIG_BYTES)  # names the file: not UTF-8, too large, a directory
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise ValueError(f"{path}: not valid JSON ({e})") from None
    except ValueError as e:  # an integer of thousands of digits
        raise ValueError(f"{path}: {e}") from None
    try:
        return rig_from_dict(data)
    except ValueError as e:
        raise ValueError(f"{path}: {e}") from None


def look_at(eye_m: np.ndarray, target_m: np.ndarray) -> np.ndarray:
    """world_from_camera (4x4) of a camera at eye looking at target, image 'up' towards +Z.

    The camera frame is OpenCV's: x right, y down, z forward."""
    eye = np.asarray(eye_m, dtype=np.float64)
    forward = np.asarray(target_m, dtype=np.float64) - eye
    if np.linalg.norm(forward) == 0:
        raise ValueError("look_at: eye and target coincide")
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    if np.linalg.norm(right) < 1e-9:
        raise ValueError("look_at: the camera looks straight up or down")
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = right, down, forward, eye
    return m


def ring_rig(
    num_sensors: int = 3,
    radius_m: float = 2.5,
    height_m: float = 1.2,
    target_m: tuple[float, float, float] = (0.0, 0.0, 0.9),
    jitter_m: float = 0.0,
    seed: int = 0,
    intrinsics: Intrinsics | None = None,
    first_angle_deg: float = -90.0,
) -> Rig:
    """Sensors evenly spaced on a circle around the capture area, looking at `target_m`.

    jitter_m moves each sensor and its target by up to that much (seeded), as a real rig
    is never placed exactly."""
    if num_sensors < 1:
        raise ValueError(f"ring_rig: num_sensors must be >= 1, got {num_sensors}")
    if not radius_m > 0:
        raise ValueError(f"ring_rig: radius_m must be > 0, got {radius_m}")
    rng = np.random.default_rng(seed)
    k = intrinsics or Intrinsics.xtion_default()
    sensors = []
    for i in range(num_sensors):
        angle = math.radians(first_angle_deg) + 2 * math.pi * i / num_sensors
        eye = np.array([radius_m * math.cos(angle), radius_m * math.sin(angle), height_m])
        target = np.asarray(target_m, dtype=np.float64).copy()
        if jitter_m > 0:
            eye += rng.uniform(-jitter_m, jitter_m, 3)
            target += rng.uniform(-jitter_m, jitter_m, 3)
        sensors.append(Sensor(f"xtion{i + 1}", k, look_at(eye, target)))
    return Rig(sensors)


# The span of placements random_rig draws from: what labs do with tripods and wall or ceiling
# mounts around a 2-3 m capture area.
RANDOM_RIG_SPAN = {"radius_m": (2.3, 3.2), "height_m": (0.6, 2.6), "target_height_m": (0.85, 1.05),
                   "target_offset_m": 0.15, "min_separation_deg": 50.0}


def random_rig(num_sensors: int, seed: int, intrinsics: Intrinsics | None = None) -> Rig:
    """A rig as a lab might place it: ``num_sensors`` sensors around the capture area at
    uneven angles (at least 50 degrees apart), distances 2.3-3.2 m and heights 0.6-2.6 m (floor
    tripods to ceiling mounts), each looking at a point near the middle of the body.

    Test material for rigs a model never saw (`voxmocap demo`'s harder test). As training
    material in place of the ring it measured worse on unseen rigs (docs/decisions.md)."""
    if not 1 <= num_sensors <= 6:
        raise ValueError(f"random_rig: num_sensors must be in 1..6, got {num_sensors}")
    span = RANDOM_RIG_SPAN
    rng = np.random.default_rng([seed, num_sensors])
    free = 360.0 - span["min_separation_deg"] * num_sensors
    gaps = span["min_separation_deg"] + free * rng.dirichlet(np.ones(num_sensors))
    angles = rng.uniform(0.0, 360.0) + np.concatenate([[0.0], np.cumsum(gaps[:-1])])
    k = intrinsics or Intrinsics.xtion_default()
    sensors = []
    for i, angle in enumerate(np.radians(angles)):
        r = rng.uniform(*span["radius_m"])
        eye = np.array([r * math.cos(angle), r * math.sin(angle), rng.uniform(*span["height_m"])])
        target = np.array([*rng.uniform(-span["target_offset_m"], span["target_offset_m"], 2),
                           rng.uniform(*span["target_height_m"])])
        sensors.append(Sensor(f"xtion{i + 1}", k, look_at(eye, target)))
    return Rig(sensors)
