"""The BVH and DeepMimic readers: structure, kinematics, malformed input, the real files."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from voxmocap.io.bvh import (BvhError, Motion, euler_to_matrix, matrix_to_quaternion,
                                 parse_bvh, quaternion_to_matrix, read_bvh)
from voxmocap.io.deepmimic import (HUMANOID3D_JOINTS, DeepMimicError, load_character,
                                       read_deepmimic)
from voxmocap.studio.retarget import load_motion, resample

from shared_data import MOCAP  # noqa: E402


def mocap_dir() -> Path:
    if not MOCAP.is_dir():
        pytest.skip(f"no shared motion capture at {MOCAP}")
    return MOCAP


def all_motion_files() -> list[Path]:
    if not MOCAP.is_dir():
        return []
    return sorted(p for p in MOCAP.glob("*/*") if p.suffix == ".bvh"
                  or (p.suffix == ".txt" and p.name.startswith("humanoid3d_")))


# A small file: a root with 6 channels, a joint with position channels of its own,
# channel orders that differ, two End Sites under one joint.
SMALL = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Chest
  {
    OFFSET 0 10 0
    CHANNELS 3 Xrotation Yrotation Zrotation
    JOINT Arm
    {
      OFFSET 5 0 0
      CHANNELS 6 Zrotation Xposition Yposition Zposition Yrotation Xrotation
      End Site
      {
        OFFSET 0 -4 0
      }
      End Site
      {
        OFFSET 0 0 2
      }
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.5
1 2 3 0 0 0 0 0 0 0 5 0 0 0 0
1 2 3 90 0 0 0 0 0 0 5 0 0 0 0
0 0 0 0 0 0 0 0 90 0 6 1 0 0 0
"""
FIRST_FRAME_LINE = SMALL.splitlines().index("1 2 3 0 0 0 0 0 0 0 5 0 0 0 0") + 1


def test_small_structure():
    m = parse_bvh(SMALL)
    assert m.names == ["Hips", "Chest", "Arm", "Arm_End", "Arm_End2"]
    assert m.parents.tolist() == [-1, 0, 1, 2, 2]
    assert m.end_site.tolist() == [False, False, False, True, True]
    assert m.rotations.shape == (3, 5, 3, 3) and m.translations.shape == (3, 5, 3)
    assert m.num_frames == 3 and m.frame_time == 0.5 and m.fps == 2.0
    np.testing.assert_allclose(m.root_translation[0], [1, 2, 3])
    np.testing.assert_allclose(m.offsets[2], [5, 0, 0])


def test_small_forward_kinematics():
    m = parse_bvh(SMALL)
    p = m.global_positions()
    # Frame 0: no rotation.
    np.testing.assert_allclose(p[0], [[1, 2, 3], [1, 12, 3], [6, 12, 3], [6, 8, 3], [6, 12, 5]],
                               atol=1e-12)
    # Frame 1: root turned 90 degrees about Z: the chest (0, 10, 0) goes to (-10, 0, 0).
    np.testing.assert_allclose(p[1, 1], [1 - 10, 2, 3], atol=1e-12)
    np.testing.assert_allclose(p[1, 2], [1 - 10, 2 + 5, 3], atol=1e-12)
    # Frame 2: the arm's position channels (6, 1, 0) replace its offset; the chest's
    # Zrotation 90 turns them: (6, 1, 0) -> (-1, 6, 0).
    np.testing.assert_allclose(p[2, 2], [-1, 10 + 6, 0], atol=1e-12)
    rest = m.rest_positions()
    np.testing.assert_allclose(rest[3], [5, 6, 0])


def test_channel_order_is_composition_order():
    text = SMALL.replace("CHANNELS 3 Xrotation Yrotation Zrotation",
                         "CHANNELS 3 Zrotation Yrotation Xrotation")
    a, b = parse_bvh(SMALL), parse_bvh(text)
    angles = np.array([30.0, -20.0, 75.0])
    np.testing.assert_allclose(euler_to_matrix(angles, "XYZ"),
                               euler_to_matrix(angles[:1], "X") @ euler_to_matrix(angles[1:2], "Y")
                               @ euler_to_matrix(angles[2:], "Z"))
    # Frame 2's chest value 90 sits on the third channel: Z in one file, X in the other.
    np.testing.assert_allclose(a.rotations[2, 1], euler_to_matrix([90.0], "Z"), atol=1e-12)
    np.testing.assert_allclose(b.rotations[2, 1], euler_to_matrix([90.0], "X"), atol=1e-12)


def test_quaternions_round_trip():
    rng = np.random.default_rng(3)
    q = rng.normal(size=(500, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[q[:, 0] < 0] *= -1
    np.testing.assert_allclose(matrix_to_quaternion(quaternion_to_matrix(q)), q, atol=1e-12)
    m = parse_bvh(SMALL)
    assert m.quaternions().shape == (3, 5, 4)


def _variant(tmp_path: Path, text: str, name: str = "bad.bvh") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def _lines() -> list[str]:
    return SMALL.splitlines()


@pytest.mark.parametrize("case", ["truncated", "short_line", "long_line", "nan", "inf",
                                  "bad_number", "no_root", "bad_channel", "bad_offset",
                                  "extra_line", "no_motion", "bad_frames"])
def test_malformed_raises_with_line_number(tmp_path, case):
    lines = _lines()
    motion_at = lines.index("MOTION") + 1
    if case == "truncated":
        text, line = "\n".join(lines[:-1]) + "\n", len(lines) - 1
    elif case == "short_line":
        lines[FIRST_FRAME_LINE] = "1 2 3 0 0"
        text, line = "\n".join(lines), FIRST_FRAME_LINE + 1
    elif case == "long_line":
        lines[FIRST_FRAME_LINE - 1] += " 7"
        text, line = "\n".join(lines), FIRST_FRAME_LINE
    elif case == "nan":
        lines[FIRST_FRAME_LINE + 1] = lines[FIRST_FRAME_LINE + 1].replace("90", "nan", 1)
        text, line = "\n".join(lines), FIRST_FRAME_LINE + 2
    elif case == "inf":
        lines[FIRST_FRAME_LINE] = lines[FIRST_FRAME_LINE].replace("90", "-inf", 1)
        text, line = "\n".join(lines), FIRST_FRAME_LINE + 1
    elif case == "bad_number":
        lines[FIRST_FRAME_LINE] = lines[FIRST_FRAME_LINE].replace("90", "9.0.1", 1)
        text, line = "\n".join(lines), FIRST_FRAME_LINE + 1
    elif case == "no_root":
        text, line = "HIERARCHY\nMOTION\nFrames: 0\nFrame Time: 0.1\n", 2
    elif case == "bad_channel":
        at = next(i for i, l in enumerate(lines) if "Xrotation Yrotation Zrotation" in l)
        lines[at] = lines[at].replace("Yrotation", "Wrotation")
        text, line = "\n".join(lines), at + 1
    elif case == "bad_offset":
        at = next(i for i, l in enumerate(lines) if l.strip() == "OFFSET 5 0 0")
        lines[at] = "OFFSET 5 zero 0"
        text, line = "\n".join(lines), at + 1
    elif case == "extra_line":
        text, line = SMALL + "0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n", len(lines) + 1
    elif case == "no_motion":
        text, line = "\n".join(lines[: motion_at - 1]), motion_at - 1
    elif case == "bad_frames":
        lines[motion_at] = "Frames: three"
        text, line = "\n".join(lines), motion_at + 1
    path = _variant(tmp_path, text)
    with pytest.raises(BvhError, match=rf"line {line}\b") as info:
        read_bvh(path)
    assert isinstance(info.value, ValueError)
    assert info.value.line == line
    assert str(path) in str(info.value)


def test_accepts_layout_variants():
    # Braces on the joint's line, tabs, CRLF, no blank lines, lowercase channel names.
    text = SMALL.replace("ROOT Hips\n{", "ROOT Hips {").replace("  ", "\t").replace("\n", "\r\n")
    text = text.replace("Xposition", "xposition")
    m = parse_bvh(text)
    np.testing.assert_allclose(m.global_positions(), parse_bvh(SMALL).global_positions())


def test_select_and_resample():
    m = parse_bvh(SMALL)
    r = resample(m, fps=4.0)  # 0.5 s frames -> 0.25 s frames
    assert r.num_frames == 5 and math.isclose(r.frame_time, 0.25)
    np.testing.assert_allclose(r.root_translation[1], [1, 2, 3])
    np.testing.assert_allclose(r.root_translation[3], [0.5, 1, 1.5])
    # Halfway between 0 and 90 degrees about Z.
    np.testing.assert_allclose(r.rotations[1, 0], euler_to_matrix([45.0], "Z"), atol=1e-12)
    assert m.select_frames([2]).num_frames == 1


def test_real_bvh_files_fast():
    root = mocap_dir()
    for rel, joints, frames in (("cmu/12_03.bvh", 38, 566), ("other/cmu_10_01_19joint.bvh", 24, 201),
                                ("mass/walk.bvh", 58, 132), ("cmu-daz/cmu_02_02.bvh", 57, 299)):
        m = read_bvh(root / rel)
        assert (m.num_joints, m.num_frames) == (joints, frames), rel
        p = m.global_positions()
        assert np.all(np.isfinite(p))


def test_deepmimic_embedded_skeleton_matches_file():
    root = mocap_dir()
    assert load_character(root / "deepmimic" / "character_humanoid3d.txt") == HUMANOID3D_JOINTS


def _clip(frames: int = 3) -> dict:
    width = 1 + 3 + 4 + 4 * 8 + 1 * 4
    out = []
    for f in range(frames):
        row = [0.0] * width
        row[0] = 1 / 30
        row[1:4] = [0.1 * f, 0.9, 0.0]
        row[4] = 1.0
        col = 8
        for name, parent, kind, _ in HUMANOID3D_JOINTS[1:]:
            if kind == "spherical":
                row[col] = 1.0
                col += 4
            elif kind == "revolute":
                row[col] = -0.5 if "knee" in name else 0.0
                col += 1
        out.append(row)
    return {"Loop": "wrap", "Frames": out}


def test_deepmimic_synthetic_clip_without_shared(tmp_path):
    path = tmp_path / "clip.txt"
    path.write_text(json.dumps(_clip()))
    m = read_deepmimic(path)
    assert m.num_joints == 18 and m.num_frames == 3 and math.isclose(m.frame_time, 1 / 30)
    p = m.global_positions()
    knee, ankle = m.index("right_knee"), m.index("right_ankle")
    shin = p[0, ankle] - p[0, knee]
    # The knee bends by 0.5 rad about its local Z: the shin goes back (-X, DeepMimic's X
    # is forward).
    np.testing.assert_allclose(shin, 0.40987 * np.array([-math.sin(0.5), -math.cos(0.5), 0]),
                               atol=1e-9)
    np.testing.assert_allclose(p[2, 0], [0.2, 0.9, 0.0])
    assert isinstance(load_motion(path), Motion)


def test_deepmimic_malformed(tmp_path):
    clip = _clip()
    clip["Frames"][1] = clip["Frames"][1][:-1]
    path = tmp_path / "bad.txt"
    path.write_text(json.dumps(clip))
    with pytest.raises(DeepMimicError):
        read_deepmimic(path)
    clip = _clip()
    clip["Frames"][1][5] = float("nan")
    path.write_text(json.dumps(clip))
    with pytest.raises(DeepMimicError, match="frame 1"):
        read_deepmimic(path)


def test_real_deepmimic_clip():
    root = mocap_dir()
    m = read_deepmimic(root / "deepmimic" / "humanoid3d_walk.txt")
    p = m.global_positions()
    assert m.num_frames == 39
    # Y up, metres: the head is about 1.5 m above the feet.
    assert 1.3 < p[:, m.index("head"), 1].mean() - p[:, m.index("left_ankle"), 1].mean() < 1.6


@pytest.mark.slow
@pytest.mark.parametrize("path", all_motion_files(), ids=lambda p: f"{p.parent.name}/{p.name}")
def test_every_shared_file_loads(path):
    m = load_motion(path)
    assert m.num_frames > 0
    assert np.all(np.isfinite(m.global_positions()))
