"""Random body poses within anatomical joint limits, seeded: motion-free training poses.

Each bone turns, relative to its parent and from anny's rest pose (the A pose), by
rotations about axes fixed at the rest pose: the world's X (the body's left), Y (its back)
and Z (up), a ``hinge`` axis (knee-like flexion that brings the bone forward, for elbows),
or the bone's own axis (``twist``). Each angle is uniform within its limits (degrees),
and the rotations compose in the listed order. Right-side limits mirror the left's (angles
about Y and Z change sign). The result is a :class:`~voxmocap.studio.retarget.Retargeted`
(world orientations, root positions), so the same :func:`pose_anny` poses it. Half the poses
(ONE_LEG_SHARE) stand on one leg and raise the other, as kicks and dance steps do.
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np

from .retarget import AnnyBody, Retargeted, _rot_z, _unit, pose_anny

__all__ = ["LEFT_LIMITS_DEG", "STANCE_LEG_LIMITS_DEG", "FREE_LEG_LIMITS_DEG", "ONE_LEG_TRUNK_LIMITS_DEG", "ONE_LEG_SHARE",
           "joint_limits", "sample_poses", "axis_angle_matrix"]

# Left side and middle. Signs (rest pose, world axes): +X about a downward limb swings it
# back, about the spine bends forward; -Y about a left limb lifts it sideways; -Z about a
# left arm swings it forward.
LEFT_LIMITS_DEG: dict[str, tuple[tuple[str, float, float], ...]] = {
    "LeftUpLeg": (("x", -100.0, 20.0), ("y", -40.0, 10.0), ("z", -30.0, 40.0)),
    "LeftLeg": (("x", 0.0, 130.0),),
    "LeftFoot": (("x", -20.0, 40.0), ("y", -10.0, 10.0), ("z", -15.0, 15.0)),
    "LowerBack": (("x", -8.0, 25.0), ("y", -10.0, 10.0), ("z", -12.0, 12.0)),
    "Spine": (("x", -8.0, 25.0), ("y", -10.0, 10.0), ("z", -12.0, 12.0)),
    "Spine1": (("x", -8.0, 20.0), ("y", -10.0, 10.0), ("z", -12.0, 12.0)),
    "Neck": (("x", -15.0, 20.0), ("y", -10.0, 10.0), ("z", -25.0, 25.0)),
    "Neck1": (("x", -10.0, 15.0), ("y", -8.0, 8.0), ("z", -20.0, 20.0)),
    "Head": (("x", -15.0, 15.0), ("y", -10.0, 10.0), ("z", -20.0, 20.0)),
    "LeftShoulder": (("y", -20.0, 5.0), ("z", -15.0, 15.0)),
    "LeftArm": (("x", -80.0, 40.0), ("y", -100.0, 35.0), ("twist", -60.0, 60.0)),
    "LeftForeArm": (("hinge", 0.0, 140.0), ("twist", -60.0, 60.0)),
    "LeftHand": (("x", -30.0, 30.0), ("y", -30.0, 30.0), ("z", -20.0, 20.0)),
}

# One-leg poses: a kick, a dance step or a stride lifts one leg high (a foot at hip height or
# sideways) while the other stands. Independent legs within LEFT_LIMITS_DEG almost never do
# that, and the forest then takes a raised foot for a hand or a thigh. In ONE_LEG_SHARE of the
# poses one leg (either side, evenly) stands within the stance limits and the other swings
# within the free-leg ones; the axes are LEFT_LIMITS_DEG's, in the same order.
STANCE_LEG_LIMITS_DEG: dict[str, tuple[tuple[str, float, float], ...]] = {
    "LeftUpLeg": (("x", -45.0, 15.0), ("y", -15.0, 10.0), ("z", -20.0, 25.0)),
    "LeftLeg": (("x", 0.0, 70.0),),
}
FREE_LEG_LIMITS_DEG: dict[str, tuple[tuple[str, float, float], ...]] = {
    "LeftUpLeg": (("x", -120.0, 35.0), ("y", -85.0, 10.0), ("z", -40.0, 45.0)),
    "LeftLeg": (("x", 0.0, 130.0),),
}
# ... and the trunk leans further, as it does to balance a raised leg (a kick leans it back).
ONE_LEG_TRUNK_LIMITS_DEG: dict[str, tuple[tuple[str, float, float], ...]] = {
    "LowerBack": (("x", -25.0, 25.0), ("y", -20.0, 20.0), ("z", -12.0, 12.0)),
    "Spine": (("x", -20.0, 25.0), ("y", -15.0, 15.0), ("z", -12.0, 12.0)),
}
ONE_LEG_SHARE = 0.5


def joint_limits(left: Mapping[str, Sequence[tuple[str, float, float]]] = LEFT_LIMITS_DEG):
    """Both sides' limits from the left side's (see the module docstring)."""
    out = {}
    for bone, limits in left.items():
        out[bone] = tuple(limits)
        right = bone.replace("Left", "Right")
        if right != bone:
            out[right] = tuple((ax, -hi, -lo) if ax in ("y", "z") else (ax, lo, hi)
                               for ax, lo, hi in limits)
    return out


def axis_angle_matrix(axis: np.ndarray, angle_rad: np.ndarray) -> np.ndarray:
    """Rotations (N, 3, 3) about one unit axis (3,) by angles (N,)."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    s, c = np.sin(angle_rad)[:, None, None], np.cos(angle_rad)[:, None, None]
    return np.eye(3) + s * k + (1.0 - c) * (k @ k)


def sample_poses(count: int, rng: np.random.Generator, body: AnnyBody | None = None, *,
                 limits: Mapping[str, Sequence[tuple[str, float, float]]] | None = None,
                 yaw: bool = True, area_half_extent_m: float = 0.0,
                 center_xy: Sequence[float] = (0.0, 0.0), on_floor: bool = True,
                 one_leg_share: float = ONE_LEG_SHARE) -> Retargeted:
    """``count`` independent random poses (frames at 30 Hz, for convenience).

    ``one_leg_share`` of them stand on one leg and swing the other (STANCE_LEG_LIMITS_DEG,
    FREE_LEG_LIMITS_DEG) with the lower trunk leaning within ONE_LEG_TRUNK_LIMITS_DEG, whatever
    ``limits`` say of those bones.

    Each pose gets a uniform yaw about Z (``yaw``), a root position uniform in the square
    of half side ``area_half_extent_m`` about ``center_xy``, and is lifted so that its
    lowest vertex touches z = 0 (``on_floor``)."""
    body = AnnyBody.create() if body is None else body
    limits = joint_limits() if limits is None else limits
    names = body.bone_names
    parents = body.parents
    u_rest = _unit(body.rest_tails - body.rest_heads)
    if not 0.0 <= one_leg_share <= 1.0:
        raise ValueError("sample_poses: one_leg_share must be in [0, 1]")
    one_leg = rng.random(count) < one_leg_share
    left_free = rng.random(count) < 0.5
    stance, free = joint_limits(STANCE_LEG_LIMITS_DEG), joint_limits(FREE_LEG_LIMITS_DEG)
    trunk = joint_limits(ONE_LEG_TRUNK_LIMITS_DEG)
    local = np.broadcast_to(np.eye(3), (count, len(names), 3, 3)).copy()
    for b, name in enumerate(names):
        for i, (ax, lo, hi) in enumerate(limits.get(name, ())):
            angles = rng.uniform(lo, hi, size=count)
            if name in stance:
                # Both roles' angles are drawn for every pose (and the trunk's below), so that
                # one_leg_share changes no other bone's angles.
                is_free = left_free == name.startswith("Left")
                (s_ax, s_lo, s_hi), (f_ax, f_lo, f_hi) = stance[name][i], free[name][i]
                assert s_ax == f_ax == ax, (name, ax)
                angles = np.where(~one_leg, angles, np.where(is_free, rng.uniform(f_lo, f_hi, size=count),
                                                             rng.uniform(s_lo, s_hi, size=count)))
            elif name in trunk:
                t_ax, t_lo, t_hi = trunk[name][i]
                assert t_ax == ax, (name, ax)
                angles = np.where(one_leg, rng.uniform(t_lo, t_hi, size=count), angles)
            angles = np.radians(angles)
            if ax in ("x", "y", "z"):
                axis = np.eye(3)["xyz".index(ax)]
            elif ax == "twist":
                axis = u_rest[b]
            elif ax == "hinge":
                # Flexion brings the bone towards the front (-Y).
                axis = _unit(np.cross(u_rest[b], [0.0, -1.0, 0.0]))
            else:
                raise ValueError(f"unknown limit axis {ax!r} for {name}")
            local[:, b] = local[:, b] @ axis_angle_matrix(axis, angles)
    world = np.empty_like(local)
    for b, p in enumerate(parents):
        world[:, b] = local[:, b] if p < 0 else world[:, p] @ local[:, b]
    yaws = rng.uniform(0.0, 2.0 * math.pi, size=count) if yaw else np.zeros(count)
    turn = np.stack([_rot_z(y) for y in yaws])
    world = turn[:, None] @ world
    root = np.zeros((count, 3))
    root[:, :2] = np.asarray(center_xy, dtype=np.float64) + \
        rng.uniform(-area_half_extent_m, area_half_extent_m, size=(count, 2))
    root[:, 2] = -body.rest_floor_z
    result = Retargeted(bone_names=tuple(names), orientations=world @ body.rest_orientations[None],
                        root_position_m=root, fps=30.0, source="pose_sampler",
                        naming="pose_sampler", sources={}, source_names=[],
                        source_positions_m=np.zeros((count, 0, 3)), scale=1.0, units=("m", 1.0),
                        world_from_file=np.eye(3), yaw_rad=0.0, translation_m=np.zeros(3),
                        phenotype=dict(body.phenotype))
    if on_floor:
        verts = pose_anny(body, result, vertices=True)["vertices"]
        result.root_position_m[:, 2] -= verts[..., 2].min(axis=1)
    return result

