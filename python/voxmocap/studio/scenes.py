"""Scenes of analytic solids: a room, furniture and simple stand-ins for people.

The reconstruction core is checked on these because their depth images and volumes are
known exactly; the studio (body model, motion) builds on the same rig and room."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from voxmocap import _core

Solid = _core.Solid

FLOOR_ID = 1
WALL_IDS = (2, 3, 4, 5)
FURNITURE_ID = 10


def room(half_width_m: float = 3.5, chair: bool = True) -> list[Solid]:
    """Floor at z = 0, four walls at +-half_width_m, and (optionally) a chair-sized box
    against one wall, so that segmentation meets a background with objects in it."""
    w = half_width_m
    solids = [
        Solid.plane([0, 0, 0], [0, 0, 1], FLOOR_ID),
        Solid.plane([w, 0, 0], [1, 0, 0], WALL_IDS[0]),
        Solid.plane([-w, 0, 0], [-1, 0, 0], WALL_IDS[1]),
        Solid.plane([0, w, 0], [0, 1, 0], WALL_IDS[2]),
        Solid.plane([0, -w, 0], [0, -1, 0], WALL_IDS[3]),
    ]
    if chair:
        solids.append(Solid.box([1.2, 1.3, 0.45], [0.25, 0.25, 0.45], np.eye(3), FURNITURE_ID))
    return solids


@dataclass
class StandIn:
    """A person-sized group of solids sharing one object id."""

    object_id: int
    centre_xy_m: tuple[float, float]
    solids: list[Solid] = field(default_factory=list)

    @property
    def volume_m3(self) -> float:
        # The parts of a stand-in do not overlap, so volumes add.
        return sum(s.volume() for s in self.solids)

    def contains(self, points_m: np.ndarray) -> np.ndarray:
        inside = np.zeros(len(points_m), dtype=bool)
        for s in self.solids:
            inside |= s.contains(np.ascontiguousarray(points_m, dtype=np.float64))
        return inside


def stand_in_person(x_m: float, y_m: float, object_id: int, height_m: float = 1.75) -> StandIn:
    """Legs, torso and head as a box, a cylinder and a sphere, standing on the floor."""
    legs_h = 0.47 * height_m
    torso_h = 0.33 * height_m
    head_r = 0.065 * height_m
    return StandIn(
        object_id,
        (x_m, y_m),
        [
            Solid.box([x_m, y_m, legs_h / 2], [0.08, 0.16, legs_h / 2], np.eye(3), object_id),
            Solid.cylinder([x_m, y_m, legs_h], [x_m, y_m, legs_h + torso_h], 0.15, object_id),
            Solid.sphere([x_m, y_m, legs_h + torso_h + head_r + 0.01], head_r, object_id),
        ],
    )


def render_rig(rig: _core.Rig, solids: list[Solid], max_range_m: float = 8.0):
    """Per sensor (depth_mm, object_ids) of the scene."""
    scene = _core.AnalyticScene(solids)
    return [scene.render(sensor, max_range_m) for sensor in rig.sensors]
