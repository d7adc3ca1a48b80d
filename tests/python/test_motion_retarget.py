"""Retargeting onto anny's cmu_mb rig: bone directions follow the source, axes, units,
placement, resampling, determinism."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from voxmocap.io.bvh import parse_bvh
from voxmocap.studio.retarget import (ANNY_BONES, NAMINGS, AnnyBody, RetargetError,
                                      bone_direction_errors, bone_sources, detect_naming,
                                      detect_units, load_motion, pose_anny, retarget)

pytest.importorskip("anny")
pytest.importorskip("torch")

from shared_data import MOCAP  # noqa: E402
# The bound this test holds every direction bone to (degrees). Bones take their source
# segment's direction exactly (to round-off); the bound leaves room for nothing else.
MAX_ANGLE_DEG = 1.0

# Two files of each naming scheme for the default run; every file in the slow run.
FAST = {
    "cmu_mb": ["cmu/12_03.bvh"],
    "daz": ["cmu-daz/cmu_02_02.bvh", "cmu-daz/martial_04.bvh", "cmu-daz/salsa_10.bvh"],
    "humanik": ["mass/walk.bvh", "mass/kick.bvh"],
    "cmu19": ["other/cmu_10_01_19joint.bvh"],
    "deepmimic": ["deepmimic/humanoid3d_walk.txt", "deepmimic/humanoid3d_cartwheel.txt"],
}


def mocap_file(rel: str) -> Path:
    path = MOCAP / rel
    if not path.is_file():
        pytest.skip(f"no shared motion capture file {path}")
    return path


def all_motion_files() -> list[Path]:
    if not MOCAP.is_dir():
        return []
    return sorted(p for p in MOCAP.glob("*/*") if p.suffix == ".bvh"
                  or (p.suffix == ".txt" and p.name.startswith("humanoid3d_")))


@pytest.fixture(scope="module")
def body() -> AnnyBody:
    return AnnyBody.create()


def check_retarget(path: Path, body: AnnyBody, expect_naming: str | None = None,
                   frames: int | None = 24) -> dict[str, float]:
    motion = load_motion(path)
    result = retarget(motion, body, fps=30.0, rng=np.random.default_rng(7))
    if expect_naming:
        assert result.naming == expect_naming
    assert result.orientations.shape == (result.num_frames, 31, 3, 3)
    assert np.all(np.isfinite(result.orientations)) and np.all(np.isfinite(result.root_position_m))
    # Sampled frames (all when frames is None).
    pick = np.arange(result.num_frames) if frames is None else \
        np.unique(np.linspace(0, result.num_frames - 1, frames).astype(int))
    sub = result.select_frames(pick)
    posed = pose_anny(body, sub)
    errors = bone_direction_errors(sub, posed)
    # Every mapped bone of the legs, arms and spine is a direction bone in every scheme.
    for bone in ("LeftUpLeg", "LeftLeg", "RightUpLeg", "RightLeg", "LeftArm", "LeftForeArm",
                 "RightArm", "RightForeArm", "LowerBack", "Spine", "Spine1", "Neck"):
        assert bone in errors, bone
    worst = {bone: float(err.max()) for bone, err in errors.items()}
    bad = {b: round(e, 3) for b, e in worst.items() if e > MAX_ANGLE_DEG}
    assert not bad, f"{path.name}: bones off their source's direction (deg): {bad}"
    # Nothing below the floor (the lowest vertex of the clip is at z = 0).
    assert np.all(posed["heads"][..., 2] > -0.05)
    return worst


@pytest.mark.parametrize("naming,rel", [(n, r) for n, rels in FAST.items() for r in rels],
                         ids=lambda x: str(x).replace("/", "_"))
def test_bones_follow_source_directions(body, naming, rel):
    check_retarget(mocap_file(rel), body, expect_naming=naming)


@pytest.mark.slow
@pytest.mark.parametrize("path", all_motion_files(), ids=lambda p: f"{p.parent.name}_{p.name}")
def test_every_shared_file_retargets(body, path):
    check_retarget(path, body, frames=None)


def test_naming_detection_and_sources():
    assert detect_naming(list(ANNY_BONES) + ["Head_End"]) == "cmu_mb"
    with pytest.raises(RetargetError):
        detect_naming(["a", "b", "c"])
    src = bone_sources(["hip", "abdomen", "chest", "neck", "head", "lCollar", "lShldr",
                        "lForeArm", "lHand", "rCollar", "rShldr", "rForeArm", "rHand",
                        "lButtock", "lThigh", "lShin", "lFoot", "rButtock", "rThigh",
                        "rShin", "rFoot"], "daz")
    assert src["RightForeArm"].start == "rForeArm" and src["RightForeArm"].end == "rHand"
    assert not src["RightFoot"].is_direction and src["RightFoot"].twist == "rFoot"
    # lMid1 is missing: the hand follows instead.
    assert not src["LeftHand"].is_direction
    assert set(NAMINGS) >= {"cmu_mb", "daz", "humanik", "cmu19", "deepmimic"}


def test_axes_units_and_placement(body):
    motion = load_motion(mocap_file("cmu-daz/cmu_02_02.bvh"))
    assert detect_units(motion) == ("cm", 0.01)
    assert detect_units(load_motion(mocap_file("cmu/12_03.bvh")))[0] == "cmu"
    assert detect_units(load_motion(mocap_file("deepmimic/humanoid3d_walk.txt")))[0] == "m"
    result = retarget(motion, body, fps=30.0, center_xy=(0.5, -0.25))
    # Y up in the file, Z up in the world.
    np.testing.assert_allclose(result.world_from_file @ [0, 1, 0], [0, 0, 1], atol=1e-12)
    assert math.isclose(result.fps, 30.0)
    assert result.num_frames == int(math.floor((motion.num_frames - 1) * motion.frame_time * 30 + 1e-6)) + 1
    root = result.root_position_m
    np.testing.assert_allclose(0.5 * (root[:, :2].min(0) + root[:, :2].max(0)), [0.5, -0.25],
                               atol=1e-9)
    # The lowest vertex of the clip touches the floor.
    verts = pose_anny(body, result, vertices=True)["vertices"]
    assert abs(verts[..., 2].min()) < 1e-6
    # The walk's hips stay about a leg length up.
    assert 0.75 < np.median(root[:, 2]) < 1.0


def test_seeded_yaw_is_deterministic(body):
    motion = load_motion(mocap_file("deepmimic/humanoid3d_walk.txt"))
    a = retarget(motion, body, rng=np.random.default_rng(42))
    b = retarget(motion, body, rng=np.random.default_rng(42))
    c = retarget(motion, body, rng=np.random.default_rng(43))
    np.testing.assert_array_equal(a.orientations, b.orientations)
    np.testing.assert_array_equal(a.root_position_m, b.root_position_m)
    assert a.yaw_rad == b.yaw_rad != c.yaw_rad
    # A yaw about Z keeps heights and turns the source's path.
    d = retarget(motion, body, yaw_rad=0.0, center_xy=None, on_floor=False)
    e = retarget(motion, body, yaw_rad=math.pi / 2, center_xy=None, on_floor=False)
    np.testing.assert_allclose(e.root_position_m[:, 2], d.root_position_m[:, 2], atol=1e-9)
    np.testing.assert_allclose(e.root_position_m[:, 0], -d.root_position_m[:, 1], atol=1e-9)


def test_small_bvh_without_shared_retargets(body):
    # A CMU-named skeleton written here: a T-pose body of anny's own bones, Y up, cm.
    h, t = body.rest_heads * 100, body.rest_tails * 100
    parents = body.parents
    lines = ["HIERARCHY"]
    def joint(b, depth):
        pad = "  " * depth
        p = parents[b]
        off = h[b] - (h[p] if p >= 0 else 0)
        off = [off[0], off[2], -off[1]]  # Z up -> Y up, facing +Z
        lines.append(f"{pad}{'ROOT' if p < 0 else 'JOINT'} {ANNY_BONES[b]}")
        lines.append(pad + "{")
        lines.append(f"{pad}  OFFSET {off[0]:.4f} {off[1]:.4f} {off[2]:.4f}")
        lines.append(pad + ("  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation"
                            if p < 0 else "  CHANNELS 3 Zrotation Yrotation Xrotation"))
        kids = [c for c in range(len(parents)) if parents[c] == b]
        for c in kids:
            joint(c, depth + 1)
        if not kids:
            e = t[b] - h[b]
            lines.extend([pad + "  End Site", pad + "  {",
                          f"{pad}    OFFSET {e[0]:.4f} {e[2]:.4f} {-e[1]:.4f}", pad + "  }"])
        lines.append(pad + "}")
    joint(0, 0)
    n_channels = 6 + 3 * (len(ANNY_BONES) - 1)
    rng = np.random.default_rng(0)
    frames = rng.uniform(-40, 40, size=(10, n_channels))
    frames[:, :3] = [0, 90, 0]
    lines += ["MOTION", "Frames: 10", "Frame Time: 0.0333333"]
    lines += [" ".join(f"{v:.5f}" for v in row) for row in frames]
    motion = parse_bvh("\n".join(lines) + "\n")
    result = retarget(motion, body, fps=None)
    assert result.naming == "cmu_mb"
    assert result.num_frames == 10
    posed = pose_anny(body, result)
    errors = bone_direction_errors(result, posed)
    assert max(float(e.max()) for e in errors.values()) < MAX_ANGLE_DEG
    # Same bones, same rest: the body's joints land on the source's (cm -> m).
    assert result.units == ("cm", 0.01)
    assert math.isclose(result.scale, 0.01, rel_tol=1e-5)
    src = result.source_positions_m[:, [motion.index(n) for n in ANNY_BONES]]
    np.testing.assert_allclose(posed["heads"], src, atol=1e-5)
