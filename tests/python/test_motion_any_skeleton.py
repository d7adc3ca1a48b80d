"""Retargeting of any humanoid BVH: skeletons in the namings of the common tools, written
here from anny's own rest geometry (so no shared data is needed), mapped by structure,
names and rest pose; a nameless skeleton (structure and geometry alone); a user's bone map;
an unmappable file; and the shared motion capture mapped the same way as its known naming."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from voxmocap.io.bvh import parse_bvh
from voxmocap.studio.retarget import (AnnyBody, RetargetError, bone_direction_errors, load_motion,
                                      pose_anny, retarget)
from voxmocap.studio.skeleton_map import load_bone_map, map_skeleton, name_role, name_side

pytest.importorskip("anny")
pytest.importorskip("torch")

from shared_data import MOCAP  # noqa: E402

MAX_ANGLE_DEG = 1.0


@pytest.fixture(scope="module")
def body() -> AnnyBody:
    return AnnyBody.create()


# ----------------------------------------------------------------------------------------
# Skeletons of the common tools. Each is a list of (name, parent, anchor) for the left side
# and the middle; the right side is the mirror (`side` turns a left name into a right one).
# Anchors are anny's rest joints: bone heads ("LeftLeg" = the knee), "~Bone" a tail, and
# "a|b|t" the point t of the way from a to b. "End" entries are End Sites.

def _template(n: dict, *, ground=None, leg_parent=None, arm_parent=None, hipjoint=None,
              thigh_twist=None, thigh_twist_in_chain=False, shin_twist=None, upper_twist=None,
              upper_twist_in_chain=False, fore_twist=None, neck1=None, head_end_joint=None,
              fingers=True, spine_fracs=(0.0, 0.5)):
    """(name, parent, anchor) rows of a humanoid from a dict of names (left side)."""
    rows = []
    if ground:
        rows.append((ground, None, "ground"))
    rows.append((n["pelvis"], ground, "Hips"))
    # Spine joints between the pelvis and the chest, at fractions of LowerBack..Spine1.
    prev = n["pelvis"]
    for name, t in zip(n["spine"], spine_fracs):
        rows.append((name, prev, f"LowerBack|Spine1|{t}"))
        prev = name
    rows.append((n["chest"], prev, "Spine1"))
    neck_parent = n["chest"]
    if n.get("neck") and n["neck"] != n["chest"]:
        rows.append((n["neck"], n["chest"], "Neck"))
        neck_parent = n["neck"]
    if neck1:
        rows.append((neck1, neck_parent, "Neck1"))
        neck_parent = neck1
    rows.append((n["head"], neck_parent, "Head"))
    if head_end_joint:
        rows.append((head_end_joint, n["head"], "~Head"))
        rows.append(("End", head_end_joint, "Head|~Head|1.2"))
    else:
        rows.append(("End", n["head"], "~Head"))
    # Left leg.
    lp = leg_parent or n["pelvis"]
    if leg_parent and leg_parent not in [r[0] for r in rows]:
        rows.append((leg_parent, n["pelvis"], "Hips"))
    if hipjoint:
        rows.append((hipjoint, lp, "Hips|LeftUpLeg|0.0"))
        lp = hipjoint
    rows.append((n["hip"], lp, "LeftUpLeg"))
    knee_parent = n["hip"]
    if thigh_twist:
        rows.append((thigh_twist, n["hip"], "LeftUpLeg|LeftLeg|0.5"))
        if thigh_twist_in_chain:
            knee_parent = thigh_twist
    rows.append((n["knee"], knee_parent, "LeftLeg"))
    ankle_parent = n["knee"]
    if shin_twist:
        rows.append((shin_twist, n["knee"], "LeftLeg|LeftFoot|0.5"))
        ankle_parent = shin_twist
    rows.append((n["ankle"], ankle_parent, "LeftFoot"))
    if n.get("toe"):
        rows.append((n["toe"], n["ankle"], "LeftToeBase"))
        rows.append(("End", n["toe"], "~LeftToeBase"))
    else:
        rows.append(("End", n["ankle"], "LeftFoot|LeftToeBase|0.3"))
    # Left arm.
    ap = arm_parent or n["chest"]
    if n.get("collar"):
        rows.append((n["collar"], ap, "LeftShoulder"))
        ap = n["collar"]
    rows.append((n["shoulder"], ap, "LeftArm"))
    elbow_parent = n["shoulder"]
    if upper_twist:
        rows.append((upper_twist, n["shoulder"], "LeftArm|LeftForeArm|0.5"))
        if upper_twist_in_chain:
            elbow_parent = upper_twist
        else:
            rows.append(("End", upper_twist, "LeftArm|LeftForeArm|0.6"))
    rows.append((n["elbow"], elbow_parent, "LeftForeArm"))
    wrist_parent = n["elbow"]
    if fore_twist:
        rows.append((fore_twist, n["elbow"], "LeftForeArm|LeftHand|0.5"))
        wrist_parent = fore_twist
    rows.append((n["wrist"], wrist_parent, "LeftHand"))
    if fingers:
        rows.append((n["thumb"], n["wrist"], "LThumb"))
        rows.append(("End", n["thumb"], "~LThumb"))
        rows.append((n["index"], n["wrist"], "LeftFingerBase|LThumb|0.3"))
        rows.append(("End", n["index"], "LeftHandFinger1|LThumb|0.3"))
        rows.append((n["middle"], n["wrist"], "LeftFingerBase"))
        rows.append((n["middle2"], n["middle"], "LeftHandFinger1"))
        rows.append(("End", n["middle2"], "~LeftHandFinger1"))
    else:
        rows.append(("End", n["wrist"], "LeftHand|LeftFingerBase|1.0"))
    return rows


def _lr(a="Left", b="Right"):
    return lambda name: name.replace(a, b)


def _names(keys_values: str, **extra):
    keys = ("pelvis spine chest neck head hip knee ankle toe collar shoulder elbow wrist thumb index "
            "middle middle2").split()
    out = dict(zip(keys, keys_values))
    out.update(extra)
    return out


M = "mixamorig:"
SKELETONS = {
    # name: (rows, mirror of a left name, unit scale (file units per metre), up axis, expected
    # landmarks (left side and middle), naming retarget detects by default)
    "mixamo": (_template(_names([M + "Hips", [M + "Spine", M + "Spine1"], M + "Spine2", M + "Neck", M + "Head",
                                 M + "LeftUpLeg", M + "LeftLeg", M + "LeftFoot", M + "LeftToeBase",
                                 M + "LeftShoulder", M + "LeftArm", M + "LeftForeArm", M + "LeftHand",
                                 M + "LeftHandThumb1", M + "LeftHandIndex1", M + "LeftHandMiddle1",
                                 M + "LeftHandMiddle2"]),
                         head_end_joint=M + "HeadTop_End"), _lr(), 100.0, "y"),
    "cc_iclone": (_template(_names(["CC_Base_Hip", ["CC_Base_Waist", "CC_Base_Spine01"], "CC_Base_Spine02",
                                    "CC_Base_NeckTwist01", "CC_Base_Head", "CC_Base_L_Thigh", "CC_Base_L_Calf",
                                    "CC_Base_L_Foot", "CC_Base_L_ToeBase", "CC_Base_L_Clavicle",
                                    "CC_Base_L_Upperarm", "CC_Base_L_Forearm", "CC_Base_L_Hand",
                                    "CC_Base_L_Thumb1", "CC_Base_L_Index1", "CC_Base_L_Mid1", "CC_Base_L_Mid2"]),
                            ground="CC_Base_BoneRoot", leg_parent="CC_Base_Pelvis", neck1="CC_Base_NeckTwist02",
                            thigh_twist="CC_Base_L_ThighTwist01", upper_twist="CC_Base_L_UpperarmTwist01"),
                  lambda s: s.replace("_L_", "_R_"), 100.0, "y"),
    "rokoko": (_template(_names(["Hips", ["Spine", "Spine1", "Spine2", "Spine3"], "Spine4", "Neck", "Head",
                                 "LeftThigh", "LeftShin", "LeftFoot", "LeftToe", "LeftShoulder", "LeftArm",
                                 "LeftForeArm", "LeftHand", "LeftThumbProximal", "LeftIndexProximal",
                                 "LeftMiddleProximal", "LeftMiddleMedial"]),
                         spine_fracs=(0.0, 0.25, 0.5, 0.75)), _lr(), 100.0, "y"),
    "xsens": (_template(_names(["Pelvis", ["L5", "L3", "T12"], "T8", "Neck", "Head", "LeftUpperLeg",
                                "LeftLowerLeg", "LeftFoot", "LeftToe", "LeftShoulder", "LeftUpperArm",
                                "LeftForeArm", "LeftHand"]), fingers=False, spine_fracs=(0.0, 0.33, 0.66)),
              _lr(), 100.0, "y"),
    "optitrack_motive": (_template(_names(["Skeleton1_Hip", ["Skeleton1_Ab"], "Skeleton1_Chest", "Skeleton1_Neck",
                                           "Skeleton1_Head", "Skeleton1_LThigh", "Skeleton1_LShin",
                                           "Skeleton1_LFoot", "Skeleton1_LToe", "Skeleton1_LShoulder",
                                           "Skeleton1_LUArm", "Skeleton1_LFArm", "Skeleton1_LHand"]),
                                   fingers=False, spine_fracs=(0.4,)),
                         lambda s: s.replace("_L", "_R"), 1.0, "y"),
    "rigify_def": (_template(_names(["DEF-spine", ["DEF-spine.001", "DEF-spine.002"], "DEF-spine.003",
                                     "DEF-spine.004", "DEF-spine.006", "DEF-thigh.L", "DEF-shin.L", "DEF-foot.L",
                                     "DEF-toe.L", "DEF-shoulder.L", "DEF-upper_arm.L", "DEF-forearm.L",
                                     "DEF-hand.L", "DEF-thumb.01.L", "DEF-f_index.01.L", "DEF-f_middle.01.L",
                                     "DEF-f_middle.02.L"]),
                             ground="root", neck1="DEF-spine.005", thigh_twist="DEF-thigh.L.001",
                             thigh_twist_in_chain=True, shin_twist="DEF-shin.L.001",
                             upper_twist="DEF-upper_arm.L.001", upper_twist_in_chain=True,
                             fore_twist="DEF-forearm.L.001", spine_fracs=(0.3, 0.65)),
                   lambda s: s.replace(".L", ".R"), 1.0, "z"),
    "rigify_metarig": (_template(_names(["spine", ["spine.001", "spine.002"], "spine.003", "spine.004",
                                         "spine.006", "thigh.L", "shin.L", "foot.L", "toe.L", "shoulder.L",
                                         "upper_arm.L", "forearm.L", "hand.L", "thumb.01.L", "f_index.01.L",
                                         "f_middle.01.L", "f_middle.02.L"]),
                                 neck1="spine.005", spine_fracs=(0.3, 0.65)),
                       lambda s: s.replace(".L", ".R"), 1.0, "z"),
    "3dsmax_biped": (_template(_names(["Bip01 Pelvis", ["Bip01 Spine", "Bip01 Spine1"], "Bip01 Spine2", "Bip01 Neck",
                                       "Bip01 Head", "Bip01 L Thigh", "Bip01 L Calf", "Bip01 L Foot", "Bip01 L Toe0",
                                       "Bip01 L Clavicle", "Bip01 L UpperArm", "Bip01 L Forearm", "Bip01 L Hand",
                                       "Bip01 L Finger0", "Bip01 L Finger1", "Bip01 L Finger2",
                                       "Bip01 L Finger21"]),
                               ground="Bip01", leg_parent="Bip01 Spine", arm_parent="Bip01 Neck",
                               head_end_joint="Bip01 HeadNub"),
                     lambda s: s.replace(" L ", " R "), 1 / 0.0254, "z"),
    "vicon_asf": (_template(_names(["root", ["lowerback", "upperback"], "thorax", "lowerneck", "head", "lfemur",
                                    "ltibia", "lfoot", "ltoes", "lclavicle", "lhumerus", "lradius", "lwrist",
                                    "lthumb", "lhandindex", "lhand", "lfingers"]),
                            hipjoint="lhipjoint", neck1="upperneck"),
                  lambda s: re.sub(r"^l", "r", s) if s not in ("lowerback", "lowerneck") else s, 1000.0, "y"),
}

EXPECTED_DEFAULT_NAMING = {"mixamo": "humanik:mixamorig:"}


def _write_bvh(rows, mirror, scale, up, anchors, frames=8, seed=0, amplitude=35.0):
    """BVH text of the rows (left side mirrored onto the right), anny's rest geometry in the
    file's unit and up axis (facing +Z when Y is up, -Y when Z is up), random rotations."""
    full, seen = [], set()
    for name, parent, anchor in rows:
        full.append((name, parent, anchor))
    for name, parent, anchor in rows:
        if anchor in ("ground",) or not any(k in anchor for k in ("Left", "LThumb")):
            continue
        rname = mirror(name) if name != "End" else "End"
        rparent = mirror(parent)
        if rname == name and name != "End":
            continue
        ranchor = anchor.replace("Left", "Right").replace("LThumb", "RThumb")
        full.append((rname, rparent, ranchor))
    # Children lists (End Sites attach to the last row of that name).
    kids: dict[str | None, list[int]] = {}
    for i, (name, parent, _) in enumerate(full):
        kids.setdefault(parent, []).append(i)
        if name != "End":
            assert name not in seen, name
            seen.add(name)

    def point(anchor):
        if anchor == "ground":
            p = anchors["Hips"].copy()
            p[2] = 0.0
            return p
        if "|" in anchor:
            a, b, t = anchor.split("|")
            return point(a) + float(t) * (point(b) - point(a))
        if anchor.startswith("~"):
            return anchors["~" + anchor[1:]]
        return anchors[anchor]

    def conv(v):
        v = np.asarray(v) * scale
        return [v[0], v[2], -v[1]] if up == "y" else list(v)

    lines = ["HIERARCHY"]
    order: list[str] = []

    def emit(i, depth, parent_pos):
        name, _, anchor = full[i]
        pad = "  " * depth
        pos = point(anchor)
        off = conv(pos - parent_pos)
        if name == "End":
            lines.extend([pad + "End Site", pad + "{", f"{pad}  OFFSET {off[0]:.5f} {off[1]:.5f} {off[2]:.5f}",
                          pad + "}"])
            return
        lines.append(f"{pad}{'ROOT' if depth == 0 else 'JOINT'} {name}")
        lines.append(pad + "{")
        lines.append(f"{pad}  OFFSET {off[0]:.5f} {off[1]:.5f} {off[2]:.5f}")
        lines.append(pad + ("  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"
                            if depth == 0 else "  CHANNELS 3 Zrotation Xrotation Yrotation"))
        order.append(name)
        for c in kids.get(name, []):
            emit(c, depth + 1, pos)
        lines.append(pad + "}")
    emit(kids[None][0], 0, np.zeros(3))
    rng = np.random.default_rng(seed)
    n_channels = 6 + 3 * (len(order) - 1)
    data = rng.uniform(-amplitude, amplitude, size=(frames, n_channels))
    data[:, :3] = conv(anchors["Hips"])
    # Twist segments inside a chain (Rigify's thigh.L.001) turn about their bone only: still.
    for k, name in enumerate(order[1:]):
        if name.endswith(".001"):
            data[:, 6 + 3 * k: 9 + 3 * k] = 0.0
    lines += ["MOTION", f"Frames: {frames}", "Frame Time: 0.0333333"]
    lines += [" ".join(f"{v:.5f}" for v in row) for row in data]
    return "\n".join(lines) + "\n"


@pytest.fixture(scope="module")
def anchors(body) -> dict:
    out = {}
    for i, b in enumerate(body.bone_names):
        out[b] = body.rest_heads[i]
        out["~" + b] = body.rest_tails[i]
    return out


def _expected(rows, mirror):
    """Expected landmarks from a template's rows (by anchor)."""
    by_anchor = {}
    for name, parent, anchor in rows:
        if name != "End":
            by_anchor.setdefault(anchor, name)
    lm = {"l_hip": by_anchor["LeftUpLeg"], "l_knee": by_anchor["LeftLeg"], "l_ankle": by_anchor["LeftFoot"],
          "l_shoulder": by_anchor["LeftArm"], "l_elbow": by_anchor["LeftForeArm"], "l_wrist": by_anchor["LeftHand"],
          "head": by_anchor["Head"]}
    for k in list(lm):
        if k.startswith("l_"):
            lm["r_" + k[2:]] = mirror(lm[k])
    return lm


def _check(result, body, expected=None):
    posed = pose_anny(body, result)
    errors = bone_direction_errors(result, posed)
    for bone in ("LeftUpLeg", "LeftLeg", "RightUpLeg", "RightLeg", "LeftArm", "LeftForeArm", "RightArm",
                 "RightForeArm", "LowerBack", "Spine", "Spine1", "Neck"):
        assert bone in errors, bone
    bad = {b: round(float(e.max()), 3) for b, e in errors.items() if e.max() > MAX_ANGLE_DEG}
    assert not bad, bad
    if expected:
        s = result.sources
        for S, side in (("Left", "l"), ("Right", "r")):
            assert (s[f"{S}UpLeg"].start, s[f"{S}UpLeg"].end) == (expected[f"{side}_hip"], expected[f"{side}_knee"])
            assert (s[f"{S}Leg"].start, s[f"{S}Leg"].end) == (expected[f"{side}_knee"], expected[f"{side}_ankle"])
            assert (s[f"{S}Arm"].start, s[f"{S}Arm"].end) == (expected[f"{side}_shoulder"],
                                                               expected[f"{side}_elbow"])
            assert (s[f"{S}ForeArm"].start, s[f"{S}ForeArm"].end) == (expected[f"{side}_elbow"],
                                                                       expected[f"{side}_wrist"])
        assert s["Neck1"].end == expected["head"]
    # The legs are anny's own: its hips, knees and ankles land on the file's.
    return posed


TOOLS = list(SKELETONS)


@pytest.mark.parametrize("tool", TOOLS)
def test_tool_skeleton_maps_and_retargets(body, anchors, tool):
    rows, mirror, scale, up = SKELETONS[tool]
    motion = parse_bvh(_write_bvh(rows, mirror, scale, up, anchors), source=f"{tool}.bvh")
    expected = _expected(rows, mirror)
    # The mapping of any skeleton, whatever the default would pick.
    result = retarget(motion, body, fps=None, naming="auto")
    assert result.naming == "auto"
    _check(result, body, expected)
    # Legs of anny's own geometry: the body's knees and ankles land on the file's.
    posed = pose_anny(body, result)
    names = list(body.bone_names)
    for bone, key in (("LeftLeg", "l_knee"), ("RightLeg", "r_knee"), ("LeftFoot", "l_ankle"),
                      ("RightFoot", "r_ankle")):
        src = result.source_positions_m[:, motion.index(expected[key])]
        np.testing.assert_allclose(posed["heads"][:, names.index(bone)], src, atol=2e-3)
    # The default: a known naming where the names are one, else the same mapping.
    default = retarget(motion, body, fps=None)
    assert default.naming == EXPECTED_DEFAULT_NAMING.get(tool, "auto")
    _check(default, body)


def _nameless_rows():
    """A Rokoko-shaped skeleton whose joints are named j00, j01...: structure and geometry only."""
    rows, mirror, _, _ = SKELETONS["rokoko"]
    rename = {}
    full = []
    for name, parent, anchor in rows:
        full.append((name, parent, anchor))
    names = [n for n, _, _ in full if n != "End"] + [mirror(n) for n, _, a in full
                                                     if n != "End" and "Left" in n]
    for i, n in enumerate(dict.fromkeys(names)):
        rename[n] = f"j{i:02d}"
    out = [(rename.get(n, n), rename.get(p, p) if p else None, a) for n, p, a in rows]
    return out, (lambda s: rename.get(mirror({v: k for k, v in rename.items()}.get(s, s)), s)), rename


def test_nameless_skeleton_by_structure_and_geometry(body, anchors):
    rows, mirror, rename = _nameless_rows()
    motion = parse_bvh(_write_bvh(rows, mirror, 1.0, "y", anchors, seed=3), source="nameless.bvh")
    assert all(name_side(n) is None and name_role(n) is None for n in motion.names)
    result = retarget(motion, body, fps=None)
    assert result.naming == "auto"
    _check(result, body, _expected(rows, mirror))


def test_bone_map_places_what_nothing_else_can(body, anchors, tmp_path):
    # Nameless and without toes: no side from the names, no forward from the feet.
    rows, mirror, rename = _nameless_rows()
    toes = {rename["LeftToe"], rename["RightToe"]}
    rows = [r for r in rows if r[0] not in toes and r[1] not in toes]
    rows.append(("End", rename["LeftFoot"], "LeftFoot|LeftLeg|-0.1"))
    text = _write_bvh(rows, mirror, 1.0, "y", anchors, seed=4)
    motion = parse_bvh(text, source="nameless_no_toes.bvh")
    with pytest.raises(RetargetError) as err:
        retarget(motion, body, fps=None)
    msg = str(err.value)
    assert "could not place" in msg and "l_knee" in msg and "left from right" in msg
    assert rename["LeftShin"] in msg  # the file's joints it could not place
    expected = _expected(rows, mirror)
    # A bone map naming the left leg and arm places the sides; the rest is found.
    bone_map = {"l_hip": expected["l_hip"], "l_knee": expected["l_knee"], "l_ankle": expected["l_ankle"],
                "LeftArm": expected["l_shoulder"], "LeftForeArm": expected["l_elbow"], "LeftHand": expected["l_wrist"],
                "r_hip": expected["r_hip"], "r_knee": expected["r_knee"], "r_ankle": expected["r_ankle"],
                "r_shoulder": expected["r_shoulder"], "r_elbow": expected["r_elbow"], "r_wrist": expected["r_wrist"]}
    path = tmp_path / "map.json"
    path.write_text(json.dumps(bone_map))
    result = retarget(motion, body, fps=None, bone_map=load_bone_map(path))
    assert result.naming == "bone map"
    _check(result, body, expected)
    # Bad maps are named.
    with pytest.raises(RetargetError, match="unknown key"):
        retarget(motion, body, fps=None, bone_map={"knee_of_the_left": "j01"})
    with pytest.raises(RetargetError, match="no joint named"):
        retarget(motion, body, fps=None, bone_map={"l_knee": "nope"})


def test_unmappable_skeleton_names_its_bones(body):
    text = """HIERARCHY
ROOT base
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT arm1
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT arm2
    {
      OFFSET 0 10 0
      CHANNELS 3 Zrotation Xrotation Yrotation
      End Site
      {
        OFFSET 0 5 0
      }
    }
  }
}
MOTION
Frames: 1
Frame Time: 0.1
0 0 0 0 0 0 0 0 0 0 0 0
"""
    motion = parse_bvh(text, source="crane.bvh")
    with pytest.raises(RetargetError) as err:
        retarget(motion, body, fps=None)
    msg = str(err.value)
    assert "crane.bvh" in msg and "could not place" in msg and "arm1" in msg and "--bone-map" in msg


def test_name_heuristics():
    cases = {
        "mixamorig:LeftUpLeg": ("l", "hip"), "mixamorig:RightLeg": ("r", "knee"), "CC_Base_L_Calf": ("l", "knee"),
        "LeftShin": ("l", "knee"), "RightLowerLeg": ("r", "knee"), "Skeleton1_LUArm": ("l", "upperarm"),
        "LFArm": ("l", "elbow"), "thigh.L": ("l", "hip"), "DEF-forearm.R.001": ("r", "elbow"),
        "Bip01 R Forearm": ("r", "elbow"), "lfemur": ("l", "hip"), "rtibia": ("r", "knee"),
        "lradius": ("l", "elbow"), "lThigh": ("l", "hip"), "RThumb": ("r", "thumb"),
        "LeftHandMiddle1": ("l", "middle"), "hand_r": ("r", "wrist"), "calf_l": ("l", "knee"),
        "L5": (None, None), "T8": (None, None), "lowerback": (None, "spine"), "Hips": (None, "pelvis"),
        "Bip01 Pelvis": (None, "pelvis"), "CC_Base_NeckTwist01": (None, "neck"), "Root": (None, None),
        "Left_Ankle": ("l", "ankle"), "r_wrist": ("r", "wrist"), "RightToeBase": ("r", "toe"),
        "LeftCollar": ("l", "collar"), "Bip01 L Clavicle": ("l", "collar"),
    }
    got = {n: (name_side(n), name_role(n)) for n in cases}
    assert got == cases


# ----------------------------------------------------------------------------------------
# The shared motion capture, mapped without its known naming: the same limbs.

SHARED = {
    "cmu/12_03.bvh": {"l_knee": "LeftLeg", "l_ankle": "LeftFoot", "l_elbow": "LeftForeArm", "l_wrist": "LeftHand",
                      "r_knee": "RightLeg", "r_wrist": "RightHand"},
    "cmu-daz/salsa_10.bvh": {"l_knee": "lShin", "l_ankle": "lFoot", "l_elbow": "lForeArm", "l_wrist": "lHand",
                             "r_knee": "rShin", "r_wrist": "rHand"},
    "mass/kick.bvh": {"l_knee": "Character1_LeftLeg", "l_ankle": "Character1_LeftFoot",
                      "l_elbow": "Character1_LeftForeArm", "r_wrist": "Character1_RightHand"},
    "other/cmu_10_01_19joint.bvh": {"l_knee": "LeftKnee", "l_ankle": "LeftAnkle", "l_elbow": "LeftElbow",
                                    "r_wrist": "RightWrist"},
    "deepmimic/humanoid3d_walk.txt": {"l_knee": "left_knee", "l_ankle": "left_ankle", "l_elbow": "left_elbow",
                                      "r_wrist": "right_wrist"},
}


@pytest.mark.parametrize("rel", list(SHARED), ids=lambda r: r.replace("/", "_"))
def test_shared_files_map_like_their_naming(body, rel):
    path = MOCAP / rel
    if not path.is_file():
        pytest.skip(f"no shared motion capture file {path}")
    motion = load_motion(path)
    pick = np.unique(np.linspace(0, motion.num_frames - 1, 12).astype(int))
    motion = motion.select_frames(pick)
    sm = map_skeleton(motion.names, motion.parents, motion.rest_positions(), end_site=motion.end_site)
    for key, name in SHARED[rel].items():
        assert sm.landmarks[key] == name, (key, sm.landmarks[key], sm.how.get(key))
    result = retarget(motion, body, fps=None, naming="auto")
    _check(result, body)


@pytest.mark.slow
def test_simulate_cli_with_a_bone_map(body, anchors, tmp_path, capsys):
    from voxmocap.cli import main
    from voxmocap.io.dataset import Dataset

    rows, mirror, rename = _nameless_rows()
    toes = {rename["LeftToe"], rename["RightToe"]}
    rows = [r for r in rows if r[0] not in toes and r[1] not in toes]
    rows.append(("End", rename["LeftFoot"], "LeftFoot|LeftLeg|-0.1"))
    motion_file = tmp_path / "nameless.bvh"
    motion_file.write_text(_write_bvh(rows, mirror, 100.0, "y", anchors, frames=12, seed=5, amplitude=15.0))
    (tmp_path / "sim.json").write_text(json.dumps({"random_pose_share": 0.0, "background_frames": 2}))
    args = ["simulate", str(tmp_path / "ds"), "--config", str(tmp_path / "sim.json"), "--sequences", "1",
            "--frames", "2", "--workers", "1", "--motions", str(motion_file), "--quiet", "--seed", "3"]
    assert main(args) == 2
    assert "could not place" in capsys.readouterr().err
    expected = _expected(rows, mirror)
    (tmp_path / "map.json").write_text(json.dumps({k: v for k, v in expected.items() if k != "head"}))
    assert main(args + ["--bone-map", str(tmp_path / "map.json"), "--randomise-sensor", "--overwrite"]) == 0
    ds = Dataset(tmp_path / "ds")
    seq = ds.sequence(ds.sequence_names[0])
    assert np.isfinite(seq.joints_m).all()
    assert "sensor_model" in seq.info.provenance and seq.info.provenance["kind"] == "motion"
