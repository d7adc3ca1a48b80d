"""The joint and body-part tables, read from the engine so that there is one definition."""

from __future__ import annotations

import json
from dataclasses import dataclass

from voxmocap import _core

JOINT_NAMES: tuple[str, ...] = tuple(_core.JOINT_NAMES)
NUM_JOINTS = len(JOINT_NAMES)


@dataclass(frozen=True)
class SkeletonPoint:
    """The point a + t (b - a) between joints a and b (the joint a itself when t = 0)."""

    a: str
    b: str
    t: float


@dataclass(frozen=True)
class BodyPart:
    id: int
    name: str
    rgb: tuple[int, int, int]
    feeds_joint: str | None  # the joint this part's voxels vote for, None for the in-between parts
    anchor_from: SkeletonPoint
    anchor_to: SkeletonPoint


def _load_parts() -> tuple[BodyPart, ...]:
    tables = json.loads(_core.body_tables_json())
    if tuple(tables["joints"]) != JOINT_NAMES:
        raise RuntimeError("voxmocap._core: joint table and its JSON form disagree")
    return tuple(
        BodyPart(
            id=p["id"],
            name=p["name"],
            rgb=tuple(p["rgb"]),
            feeds_joint=p["feeds_joint"],
            anchor_from=SkeletonPoint(**p["anchor_from"]),
            anchor_to=SkeletonPoint(**p["anchor_to"]),
        )
        for p in tables["parts"]
    )


BODY_PARTS: tuple[BodyPart, ...] = _load_parts()
PART_NAMES: tuple[str, ...] = tuple(p.name for p in BODY_PARTS)
NUM_PARTS = len(BODY_PARTS)
BACKGROUND_PART = 0


def tables_json() -> str:
    """Both tables as JSON (the form the model file embeds)."""
    return _core.body_tables_json()


def _mirror_name(name: str) -> str:
    for a, b in (("r_", "l_"), ("l_", "r_")):
        if name.startswith(a):
            return b + name[len(a):]
    for a, b in (("_right", "_left"), ("_left", "_right")):
        if name.endswith(a):
            return name[: -len(a)] + b
    return name


# The part each part becomes in a body reflected left to right (r_knee <-> l_knee,
# torso_upper_right <-> torso_upper_left; head, neck and background stay), by id.
MIRRORED_PART: tuple[int, ...] = tuple(PART_NAMES.index(_mirror_name(n)) for n in PART_NAMES)
MIRRORED_JOINT: tuple[int, ...] = tuple(JOINT_NAMES.index(_mirror_name(n)) for n in JOINT_NAMES)
