"""The studio's bodies: phenotype sampling, ground-truth joints from anny's bones, mesh
body-part labels, posing."""

from __future__ import annotations

import numpy as np
import pytest

from voxmocap.skeleton import BODY_PARTS, JOINT_NAMES
from voxmocap.studio import body as sb

pytest.importorskip("torch")
pytest.importorskip("anny")

PID = {p.name: p.id for p in BODY_PARTS}
J = {n: i for i, n in enumerate(JOINT_NAMES)}


@pytest.fixture(scope="module")
def male() -> sb.StudioBody:
    return sb.StudioBody.reference("average_male")


@pytest.fixture(scope="module")
def female() -> sb.StudioBody:
    return sb.StudioBody.reference("average_female")


@pytest.fixture(scope="module")
def posed(male):
    from voxmocap.studio.pose_sampler import sample_poses

    clip = sample_poses(6, np.random.default_rng(3), male.body, area_half_extent_m=0.5)
    return clip, male.pose(clip, batch_size=4)


def _dominant(body: sb.StudioBody) -> np.ndarray:
    return sb._dominant_bones(body.body.model)


# ---------------------------------------------------------------------------------------
# Phenotypes

def test_age_calibration_is_annys():
    import torch
    from anny.paths import get_anny_root_dir

    root = get_anny_root_dir() / "data" / "shape_calibration"
    for sex in ("male", "female"):
        d = torch.load(root / ("boys.pth" if sex == "male" else "girls.pth"), weights_only=True)
        m = d["morphological_age_mapping"]
        np.testing.assert_allclose(m["morphological_age_anchors"].numpy(), sb.ANNY_AGE_YEARS)
        np.testing.assert_allclose(m["anny_age_anchors"].numpy(), sb.ANNY_AGE_VALUES, atol=1e-6)
        h = d["conditional_height_distribution"]
        np.testing.assert_allclose(h["age_anchors"].numpy(), sb._HEIGHT_AGE_ANCHORS, atol=1e-6)
        np.testing.assert_allclose(h["alpha_anchors"].numpy(), sb._HEIGHT_BETA[sex][0], atol=1e-3)
        np.testing.assert_allclose(h["beta_anchors"].numpy(), sb._HEIGHT_BETA[sex][1], atol=1e-3)
    assert sb.anny_age_from_years(18.0) == pytest.approx(0.77)
    assert sb.years_from_anny_age(sb.anny_age_from_years(42.0)) == pytest.approx(42.0)


def test_sample_phenotypes_seeded_and_adult():
    a = sb.sample_phenotypes(50, np.random.default_rng(11))
    assert a == sb.sample_phenotypes(50, np.random.default_rng(11))
    assert a != sb.sample_phenotypes(50, np.random.default_rng(12))
    assert sb.sample_phenotypes(0, np.random.default_rng(0)) == []
    for p in a:
        assert tuple(p) == sb.PHENOTYPE_NAMES
        assert all(0.0 <= v <= 1.0 for v in p.values())
        years = sb.years_from_anny_age(p["age"])
        assert sb.ADULT_YEARS[0] - 1e-9 <= years <= sb.ADULT_YEARS[1] + 1e-9
        for key in ("muscle", "weight", "proportions"):
            lo, hi = sb.SAMPLE_RANGES[key]
            assert lo <= p[key] <= hi
        lo, hi = sb.height_range("male" if p["gender"] <= 0.5 else "female", p["age"])
        assert lo <= p["height"] <= hi
    young = sb.sample_phenotypes(50, np.random.default_rng(11), adults=False)
    assert min(sb.years_from_anny_age(p["age"]) for p in young) < 18.0
    with pytest.raises(TypeError):
        sb.sample_phenotypes(2, 7)
    with pytest.raises(ValueError):
        sb.sample_phenotypes(-1, np.random.default_rng(0))


def test_reference_bodies(male, female):
    assert 1.70 < male.height_m < 1.86
    assert 1.54 < female.height_m < 1.70
    assert male.age_years == pytest.approx(30.0)
    with pytest.raises(ValueError, match="unknown reference"):
        sb.StudioBody.reference("giant")
    with pytest.raises(ValueError, match="unknown phenotype"):
        sb.StudioBody.create({"age": 0.8, "hair": 1.0})


# ---------------------------------------------------------------------------------------
# Joints

def test_joint_order_matches_table(male):
    assert tuple(sb.JOINT_BONES) == JOINT_NAMES
    b = male.body
    j = sb.joints_from_bones(b.rest_heads, b.rest_tails)
    assert j.shape == (13, 3) and j.dtype == np.float64
    for name, bone in sb.JOINT_BONES.items():
        if name != "head":
            np.testing.assert_array_equal(j[J[name]], b.rest_heads[b.bone_names.index(bone)])
    batched = sb.joints_from_bones(np.stack([b.rest_heads] * 3), np.stack([b.rest_tails] * 3))
    assert batched.shape == (3, 13, 3)
    np.testing.assert_array_equal(batched[1], j)
    with pytest.raises(ValueError):
        sb.joints_from_bones(b.rest_heads[:30], b.rest_tails[:30])


def test_rest_joints_sides_and_order(male, female):
    for body in (male, female):
        j = body.rest_joints
        # The subject faces -Y with its left at +X: the toes point to -Y...
        b = body.body
        toe = b.rest_tails[b.bone_names.index("LeftToeBase")]
        assert toe[1] < j[J["l_foot"], 1] - 0.08
        # ...so its right joints are at x < 0 and its left ones at x > 0, mirror images.
        for side, sign in (("r_", -1.0), ("l_", 1.0)):
            for n in JOINT_NAMES:
                if n.startswith(side):
                    assert sign * j[J[n], 0] > 0.05, n
        for n in ("shoulder", "elbow", "wrist", "hip", "knee", "foot"):
            np.testing.assert_allclose(j[J["r_" + n]] * [-1, 1, 1], j[J["l_" + n]], atol=1e-3)
        z = {n: j[J[n], 2] for n in JOINT_NAMES}
        assert z["head"] > z["l_shoulder"] > z["l_elbow"] > z["l_wrist"] > z["l_hip"] \
            > z["l_knee"] > z["l_foot"]


def test_bone_lengths(male, female):
    for body in (male, female):
        j = body.rest_joints
        length = {s: np.linalg.norm(j[J["l_" + a]] - j[J["l_" + b]])
                  for s, a, b in (("upper_arm", "shoulder", "elbow"), ("forearm", "elbow", "wrist"),
                                  ("thigh", "hip", "knee"), ("shin", "knee", "foot"))}
        assert 0.22 < length["upper_arm"] < 0.35
        assert 0.18 < length["forearm"] < 0.30
        assert 0.33 < length["thigh"] < 0.50
        assert 0.36 < length["shin"] < 0.50
        width = np.linalg.norm(j[J["l_shoulder"]] - j[J["r_shoulder"]])
        assert 0.30 < width < 0.45


def test_head_centre_is_the_middle_of_the_head(male, female):
    for body in (male, female):
        verts = sb._rest(body.body)["vertices"]
        head = verts[_dominant(body) == body.body.bone_names.index("Head")]
        centre = 0.5 * (head.min(0) + head.max(0))
        joint = body.rest_joints[J["head"]]
        assert np.linalg.norm(joint - centre) < 0.02
        assert 0.1 < body.head_t < 0.3


# ---------------------------------------------------------------------------------------
# Part labels

def test_face_parts_cover_every_part_and_are_deterministic(male):
    fp = male.face_parts
    assert fp.dtype == np.uint8 and fp.shape == (male.faces.shape[0],)
    assert male.faces.dtype == np.int32 and male.faces.flags.c_contiguous
    assert male.faces.shape == (27420, 3)
    assert fp.min() >= 1 and fp.max() == len(BODY_PARTS) - 1
    counts = np.bincount(fp, minlength=len(BODY_PARTS))
    assert np.all(counts[1:] > 50), dict(zip((p.name for p in BODY_PARTS), counts))
    np.testing.assert_array_equal(sb.face_parts(male.body), fp)
    np.testing.assert_array_equal(sb.vertex_parts(male.body), male.vertex_parts)
    # Left and right are mirror images, face for face in number.
    for p in BODY_PARTS:
        if p.name.startswith("l_") or p.name.endswith("_left"):
            other = p.name.replace("l_", "r_", 1) if p.name.startswith("l_") \
                else p.name.replace("_left", "_right")
            assert counts[p.id] == counts[PID[other]], p.name


def test_part_regions_follow_the_body(male):
    body, vp = male.body, male.vertex_parts
    dom = _dominant(male)
    names = body.bone_names
    verts = sb._rest(body)["vertices"]

    def bones(*n):
        return np.isin(dom, [names.index(b) for b in n])

    hand = bones("LeftHand", "LThumb", "LeftFingerBase", "LeftHandFinger1")
    assert np.all(vp[hand] == PID["l_wrist"])
    assert np.all(vp[bones("RightFoot", "RightToeBase")] == PID["r_foot"])
    assert np.all(vp[bones("Head")] == PID["head"])
    torso = bones("Hips", "LowerBack", "Spine", "Spine1")
    limb_parts = [PID[n] for n in PID if any(k in n for k in ("arm", "elbow", "wrist", "thigh",
                                                              "knee", "shin", "foot"))]
    assert not np.isin(vp[torso], limb_parts).any()
    # Each part lies on its side and around its anchor.
    j = male.rest_joints
    for p in BODY_PARTS[1:]:
        pts = verts[vp == p.id]
        c = pts.mean(0)
        if p.name.startswith("l_") or p.name.endswith("_left"):
            assert c[0] > 0.03, p.name
        elif p.name.startswith("r_") or p.name.endswith("_right"):
            assert c[0] < -0.03, p.name
        if p.feeds_joint is not None and p.name not in ("l_wrist", "r_wrist", "l_foot", "r_foot"):
            assert np.linalg.norm(c - j[J[p.feeds_joint]]) < 0.12, p.name


def test_labels_of_another_shape(female):
    counts = np.bincount(female.face_parts, minlength=len(BODY_PARTS))
    assert np.all(counts[1:] > 50)


# ---------------------------------------------------------------------------------------
# Posing

def test_pose_sampled_clip(male, posed):
    clip, out = posed
    f, v = clip.num_frames, male.num_vertices
    assert out["vertices"].shape == (f, v, 3) and out["vertices"].dtype == np.float32
    assert out["vertices"].flags.c_contiguous
    assert out["joints"].shape == (f, 13, 3) and out["joints"].dtype == np.float64
    assert out["heads"].shape == out["tails"].shape == (f, 31, 3)
    for k in ("vertices", "joints", "heads", "tails"):
        assert np.all(np.isfinite(out[k])), k
    np.testing.assert_allclose(out["joints"], sb.joints_from_bones(out["heads"], out["tails"],
                                                                   head_t=male.head_t))
    verts = out["vertices"].astype(np.float64)
    assert verts[..., 2].min() == pytest.approx(0.0, abs=2e-3)   # on the floor
    for i in range(f):
        # Every joint is inside the body: within a few cm of the skin.
        d = np.linalg.norm(verts[i][:, None, :] - out["joints"][i][None], axis=-1).min(axis=0)
        assert d.max() < 0.08, dict(zip(JOINT_NAMES, d.round(3)))
        # The labels move with the mesh: each joint part stays around its joint.
        for name in ("head", "l_elbow", "r_knee", "l_shoulder", "r_hip"):
            c = verts[i][male.vertex_parts == PID[name]].mean(axis=0)
            assert np.linalg.norm(c - out["joints"][i, J[name]]) < 0.12, name
    # Bone lengths are the body's in every pose.
    seg = np.linalg.norm(out["joints"][:, J["l_elbow"]] - out["joints"][:, J["l_shoulder"]], axis=-1)
    rest = np.linalg.norm(male.rest_joints[J["l_elbow"]] - male.rest_joints[J["l_shoulder"]])
    np.testing.assert_allclose(seg, rest, atol=1e-6)


def test_pose_batches_and_bones_only(male, posed):
    clip, out = posed
    again = male.pose(clip, batch_size=64, vertices=False, num_threads=None)
    assert "vertices" not in again
    np.testing.assert_allclose(again["joints"], out["joints"], atol=1e-9)


def test_pose_refuses_another_bodys_clip(male, female, posed):
    clip, _ = posed
    with pytest.raises(ValueError, match="another body"):
        female.pose(clip)
    with pytest.raises(ValueError):
        male.pose(clip, batch_size=0)


def test_pose_retargeted_motion_capture(female):
    from pathlib import Path

    from voxmocap.studio.retarget import load_motion, retarget

    from shared_data import MOCAP

    path = MOCAP / "cmu" / "12_03.bvh"
    if not path.is_file():
        pytest.skip(f"no shared motion capture file {path}")
    clip = retarget(load_motion(path), female.body, fps=30.0, rng=np.random.default_rng(5))
    clip = clip.select_frames(np.linspace(0, clip.num_frames - 1, 5).astype(int))
    out = female.pose(clip)
    verts, joints = out["vertices"].astype(np.float64), out["joints"]
    assert np.all(np.isfinite(verts)) and np.all(np.isfinite(joints))
    assert verts[..., 2].min() > -0.01
    for i in range(len(verts)):
        d = np.linalg.norm(verts[i][:, None, :] - joints[i][None], axis=-1).min(axis=0)
        assert d.max() < 0.08, dict(zip(JOINT_NAMES, d.round(3)))
        assert joints[i, J["head"], 2] > joints[i, J["l_hip"], 2] + 0.4   # upright clip
