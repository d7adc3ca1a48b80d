"""The studio's bodies: sampled anny shapes, their ground-truth joints and mesh body-part labels.

* :func:`sample_phenotypes` draws anny phenotypes (adults by default) with a seeded numpy
  Generator; :data:`REFERENCE_PHENOTYPES` names a few fixed bodies for tests and demos.
* :func:`joints_from_bones` turns anny's ``cmu_mb`` bone ends into the 13 joints of
  :data:`voxmocap.skeleton.JOINT_NAMES` (docs/architecture.md: left/right are the subject's own,
  foot = ankle centre, wrist = wrist centre, head = head centre).
* :func:`face_parts` labels every mesh triangle with a part of
  :data:`voxmocap.skeleton.BODY_PARTS` (1..26), from the skin weights and the part table,
  once per body shape: the labels move with the mesh.
* :class:`StudioBody` bundles one shape (anny body, phenotype, faces, face labels, height)
  and poses it for a retargeted clip.

anny's phenotype values, all in [0, 1] (anny ``models/phenotype.py``, ``model_data.py``):
``gender`` 0 = male, 1 = female; ``age`` interpolates the targets newborn, baby, child,
young, old at anchors -1/3, 0, 1/3, 2/3, 1; ``muscle`` and ``weight`` min / average / max at
0, 0.5, 1; ``height`` min / max at 0 and 1; ``proportions`` ideal (0) to uncommon (1).
What the age value means in years is anny's own calibration ("morphological age",
``data/shape_calibration/{boys,girls}.pth``, fitted to WHO height-for-age data): the
piecewise linear map :data:`ANNY_AGE_YEARS` -> :data:`ANNY_AGE_VALUES`, so 18 years is
0.77, 64 years 0.83 and 70 years about 0.852; adults (18-70) span only 0.77-0.852.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from .retarget import ANNY_BONES, AnnyBody, Retargeted, load_anny_model, pose_anny

__all__ = [
    "PHENOTYPE_NAMES", "ANNY_AGE_YEARS", "ANNY_AGE_VALUES", "ADULT_YEARS", "SAMPLE_RANGES",
    "HEIGHT_CLIP_SD", "REFERENCE_PHENOTYPES", "HEAD_CENTRE_T", "BONE_PARTS", "JOINT_BONES",
    "anny_age_from_years", "years_from_anny_age", "height_range", "sample_phenotypes", "joints_from_bones",
    "head_centre_t", "vertex_parts", "face_parts", "StudioBody", "sample_bodies",
    "save_part_preview",
]

PHENOTYPE_NAMES: tuple[str, ...] = ("gender", "age", "muscle", "weight", "height", "proportions")

# anny's morphological age calibration (identical in boys.pth and girls.pth, anny 0.6.2):
# years -> anny's age value, linear in between (anny extrapolates linearly outside).
ANNY_AGE_YEARS: tuple[float, ...] = (0.0, 1.0, 4.0, 11.0, 16.0, 18.0, 64.0, 110.0)
ANNY_AGE_VALUES: tuple[float, ...] = (0.0, 0.05, 0.215, 0.415, 0.67, 0.77, 0.83, 1.0)
ADULT_YEARS: tuple[float, float] = (18.0, 70.0)
ALL_YEARS: tuple[float, float] = (6.0, 70.0)   # adults=False

# anny's age-conditional Beta distributions of the height value (same files): alpha and beta
# at these age values, linear in between, held constant past the last anchor (16 years).
_HEIGHT_AGE_ANCHORS = (0.0, 0.05, 0.215, 0.415, 0.67)
_HEIGHT_BETA = {
    "male": ((21.596, 51.978, 22.147, 13.405, 16.496), (58.601, 57.36, 45.859, 22.105, 25.656)),
    "female": ((29.521, 66.282, 31.816, 21.264, 13.684), (96.722, 74.54, 59.491, 23.975, 25.748)),
}

# Ranges the sampler keeps to. anny's own adult weight and muscle distributions are U-shaped
# (Beta with both parameters < 1: most mass at 0 and 1, the extremes of the targets); the
# studio wants plausible people, so those are drawn from a Beta(2, 2) squeezed into these
# ranges; height is anny's calibrated distribution clipped to its mean +- HEIGHT_CLIP_SD
# standard deviations (anny's Beta is wider than real adult heights: +-2 sd is about
# 1.64-1.94 m for men, 1.44-1.76 m for women).
SAMPLE_RANGES: dict[str, tuple[float, float]] = {
    "gender": (0.0, 1.0),
    "muscle": (0.15, 0.85),
    "weight": (0.15, 0.8),
    "proportions": (0.0, 0.75),
}
HEIGHT_CLIP_SD = 2.0


def anny_age_from_years(years):
    """anny's age value for an age in years (anny's calibration, linear past 110)."""
    y = np.asarray(years, dtype=np.float64)
    out = np.interp(y, ANNY_AGE_YEARS, ANNY_AGE_VALUES)
    hi = y > ANNY_AGE_YEARS[-1]
    slope = (ANNY_AGE_VALUES[-1] - ANNY_AGE_VALUES[-2]) / (ANNY_AGE_YEARS[-1] - ANNY_AGE_YEARS[-2])
    out = np.where(hi, ANNY_AGE_VALUES[-1] + (y - ANNY_AGE_YEARS[-1]) * slope, out)
    return float(out) if out.ndim == 0 else out


def years_from_anny_age(age):
    """The age in years that anny's age value stands for (inverse of anny_age_from_years
    within [0, 1])."""
    a = np.asarray(age, dtype=np.float64)
    out = np.interp(a, ANNY_AGE_VALUES, ANNY_AGE_YEARS)
    return float(out) if out.ndim == 0 else out


def _height_beta(sex: str, age: float) -> tuple[float, float]:
    alphas, betas = _HEIGHT_BETA[sex]
    return (float(np.interp(age, _HEIGHT_AGE_ANCHORS, alphas)),
            float(np.interp(age, _HEIGHT_AGE_ANCHORS, betas)))


def _beta_mean(sex: str, age: float) -> float:
    a, b = _height_beta(sex, age)
    return a / (a + b)


def height_range(sex: str, age: float) -> tuple[float, float]:
    """The range of anny's height value the sampler keeps to for ``sex`` ("male"/"female")
    at anny age ``age``: the calibrated Beta's mean +- HEIGHT_CLIP_SD sd, within [0, 1]."""
    a, b = _height_beta(sex, age)
    mean = a / (a + b)
    sd = math.sqrt(a * b / ((a + b) ** 2 * (a + b + 1.0)))
    return max(0.0, mean - HEIGHT_CLIP_SD * sd), min(1.0, mean + HEIGHT_CLIP_SD * sd)


def sample_phenotypes(count: int, rng: np.random.Generator, adults: bool = True) -> list[dict]:
    """``count`` anny phenotypes (dicts of :data:`PHENOTYPE_NAMES`, floats in [0, 1]).

    Age: uniform in years over :data:`ADULT_YEARS` (``adults``; else :data:`ALL_YEARS`),
    mapped with anny's calibration. Gender: uniform in [0, 1] (as anny's own sampler).
    Height: anny's calibrated age- and sex-conditional Beta (the male one for gender <= 0.5,
    as anny does), clipped to :func:`height_range`. 300 adults (seed 0) measure
    1.46-1.94 m: men (gender <= 0.5) 1.57-1.94, mean 1.75; women 1.46-1.82, mean 1.63.
    Muscle, weight: a Beta(2, 2) over their range; proportions: uniform over theirs.
    The same Generator state gives the same list."""
    if count < 0:
        raise ValueError(f"count must be >= 0, got {count}")
    if not isinstance(rng, np.random.Generator):
        raise TypeError("rng must be a numpy.random.Generator (np.random.default_rng(seed))")
    lo_y, hi_y = ADULT_YEARS if adults else ALL_YEARS
    out = []
    for _ in range(count):
        years = rng.uniform(lo_y, hi_y)
        age = anny_age_from_years(years)
        gender = rng.uniform(*SAMPLE_RANGES["gender"])
        sex = "male" if gender <= 0.5 else "female"
        a, b = _height_beta(sex, age)
        height = float(np.clip(rng.beta(a, b), *height_range(sex, age)))
        values = {"gender": float(gender), "age": float(age)}
        for key in ("muscle", "weight"):
            lo, hi = SAMPLE_RANGES[key]
            values[key] = float(lo + (hi - lo) * rng.beta(2.0, 2.0))
        values["height"] = height
        values["proportions"] = float(rng.uniform(*SAMPLE_RANGES["proportions"]))
        out.append({k: values[k] for k in PHENOTYPE_NAMES})
    return out


def _reference(gender: float, years: float, height: float, muscle: float = 0.5,
               weight: float = 0.5, proportions: float = 0.5) -> dict:
    return {"gender": gender, "age": anny_age_from_years(years), "muscle": muscle,
            "weight": weight, "height": height, "proportions": proportions}


_AGE30 = anny_age_from_years(30.0)
# Named bodies: the average man and woman (mean calibrated height at 30), and the corners
# of the sampler's range (a tall heavy man, a small slim woman); "anny_default" is
# AnnyBody.create()'s body (every value 0.5: an androgynous, rather young 1.63 m body).
REFERENCE_PHENOTYPES: dict[str, dict] = {
    "average_male": _reference(0.0, 30.0, round(_beta_mean("male", _AGE30), 4)),
    "average_female": _reference(1.0, 30.0, round(_beta_mean("female", _AGE30), 4)),
    "large_male": _reference(0.0, 45.0, round(height_range("male", _AGE30)[1], 4),
                             muscle=0.85, weight=0.8, proportions=0.25),
    "small_female": _reference(1.0, 25.0, round(height_range("female", _AGE30)[0], 4),
                               muscle=0.15, weight=0.15, proportions=0.75),
    "anny_default": {k: 0.5 for k in PHENOTYPE_NAMES},
}


# ----------------------------------------------------------------------------------------
# Joints

# Each joint is the head (the proximal end, anny's joint) of one cmu_mb bone, except the
# head centre, a point on the Head bone (neck top -> crown).
JOINT_BONES: dict[str, str] = {
    "head": "Head",
    "r_shoulder": "RightArm", "r_elbow": "RightForeArm", "r_wrist": "RightHand",
    "l_shoulder": "LeftArm", "l_elbow": "LeftForeArm", "l_wrist": "LeftHand",
    "r_hip": "RightUpLeg", "r_knee": "RightLeg", "r_foot": "RightFoot",
    "l_hip": "LeftUpLeg", "l_knee": "LeftLeg", "l_foot": "LeftFoot",
}

# The head centre as a fraction of the Head bone (head -> tail): the projection on the bone
# of the centre of the bounding box of the vertices the Head bone dominates (chin to crown,
# back of the skull to the nose), in the rest pose (head_centre_t: 0.17 for men, 0.23 for
# women and for anny's default body; StudioBody uses its own body's value); the box
# centre lies 1-1.5 cm in front of the bone's axis, which this drops.
HEAD_CENTRE_T = 0.22


def _joint_names() -> tuple[str, ...]:
    from voxmocap.skeleton import JOINT_NAMES  # noqa: PLC0415 - needs the compiled core

    return JOINT_NAMES


def joints_from_bones(heads: np.ndarray, tails: np.ndarray, *,
                      head_t: float = HEAD_CENTRE_T,
                      bone_names: Sequence[str] = ANNY_BONES) -> np.ndarray:
    """The 13 joints (F, 13, 3) float64, in the order of voxmocap.skeleton.JOINT_NAMES,
    from anny's bone ends ``heads``/``tails`` (F, B, 3) (or (B, 3): then (13, 3)).

    shoulder = upper-arm bone head (glenohumeral joint), elbow = forearm head, wrist = hand
    head (wrist centre), hip = upper-leg head, knee = lower-leg head, foot = foot head
    (ankle centre), head = Head bone head + ``head_t`` (tail - head)."""
    heads = np.asarray(heads, dtype=np.float64)
    tails = np.asarray(tails, dtype=np.float64)
    if heads.shape != tails.shape or heads.ndim not in (2, 3) or heads.shape[-1] != 3:
        raise ValueError(f"heads and tails must both be (F, B, 3) or (B, 3), got "
                         f"{heads.shape} and {tails.shape}")
    if heads.shape[-2] != len(bone_names):
        raise ValueError(f"expected {len(bone_names)} bones, got {heads.shape[-2]}")
    index = {n: i for i, n in enumerate(bone_names)}
    names = _joint_names()
    idx = np.array([index[JOINT_BONES[n]] for n in names])
    out = heads[..., idx, :].copy()
    h = names.index("head")
    b = index[JOINT_BONES["head"]]
    out[..., h, :] = heads[..., b, :] + head_t * (tails[..., b, :] - heads[..., b, :])
    return out


def _rest(body: AnnyBody) -> dict[str, np.ndarray]:
    """Rest vertices (V, 3) and bone ends of ``body`` (not cached: a few ms)."""
    import torch  # noqa: PLC0415

    model = body.model
    kwargs = {k: torch.tensor([float(v)], dtype=model.dtype) for k, v in body.phenotype.items()}
    with torch.no_grad():
        out = model(None, phenotype_kwargs=kwargs or None, return_bone_ends=True)
    return {"vertices": out["rest_vertices"][0].numpy().copy(),
            "heads": out["rest_bone_heads"][0].numpy().copy(),
            "tails": out["rest_bone_tails"][0].numpy().copy()}


def _dominant_bones(model) -> np.ndarray:
    """(V,) the bone of each vertex's largest skin weight (first of equals)."""
    w = model.vertex_bone_weights.detach().cpu().numpy()
    b = model.vertex_bone_indices.detach().cpu().numpy()
    return b[np.arange(len(b)), np.argmax(w, axis=1)].astype(np.int64)


def head_centre_t(body: AnnyBody, rest: Mapping[str, np.ndarray] | None = None) -> float:
    """This body's head centre along its Head bone: the projection of the bounding-box centre
    of the Head-dominated rest vertices (see HEAD_CENTRE_T)."""
    rest = _rest(body) if rest is None else rest
    b = ANNY_BONES.index("Head")
    pts = rest["vertices"][_dominant_bones(body.model) == b]
    centre = 0.5 * (pts.min(0) + pts.max(0))
    h, t = rest["heads"][b], rest["tails"][b]
    return float(np.dot(centre - h, t - h) / np.dot(t - h, t - h))


# ----------------------------------------------------------------------------------------
# Body-part labels of the mesh

def _mirror(part: str) -> str:
    for a, b in (("l_", "r_"), ("_left", "_right")):
        if a in part:
            return part.replace(a, b)
    return part


_TORSO = ("torso_upper_left", "torso_upper_right", "torso_lower_left", "torso_lower_right")
_LEFT_BONE_PARTS = {
    "LHipJoint": ("l_hip", "torso_lower_left"),
    "LeftUpLeg": ("l_hip", "l_thigh", "l_knee"),
    "LeftLeg": ("l_knee", "l_shin", "l_foot"),
    "LeftFoot": ("l_foot",), "LeftToeBase": ("l_foot",),
    "LeftShoulder": ("l_shoulder", "neck", "torso_upper_left"),
    "LeftArm": ("l_shoulder", "l_upper_arm", "l_elbow"),
    "LeftForeArm": ("l_elbow", "l_forearm", "l_wrist"),
    "LeftHand": ("l_wrist",), "LThumb": ("l_wrist",), "LeftFingerBase": ("l_wrist",),
    "LeftHandFinger1": ("l_wrist",),
}
# The parts a vertex may take, by its dominant skinning bone: the nearest part anchor among
# these wins. Hands are all wrist, feet (and toes) all foot, the Head bone's skin all head;
# limb bones never give torso, the torso's bones never give a limb segment (but do give the
# shoulder and hip joint regions, which straddle the torso's edge).
BONE_PARTS: dict[str, tuple[str, ...]] = {
    "Hips": ("torso_lower_left", "torso_lower_right", "l_hip", "r_hip"),
    "LowerBack": _TORSO,
    "Spine": _TORSO,
    "Spine1": ("torso_upper_left", "torso_upper_right", "neck", "l_shoulder", "r_shoulder"),
    "Neck": ("neck", "head"), "Neck1": ("neck", "head"), "Head": ("head",),
    **_LEFT_BONE_PARTS,
    **{("Right" + k[4:] if k.startswith("Left") else "R" + k[1:]): tuple(_mirror(p) for p in v)
       for k, v in _LEFT_BONE_PARTS.items()},
}


def _point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances (N,) of points p (N, 3) to the segment a-b."""
    ab = b - a
    denom = float(np.dot(ab, ab))
    t = np.zeros(len(p)) if denom < 1e-18 else np.clip((p - a) @ ab / denom, 0.0, 1.0)
    return np.linalg.norm(p - (a + t[:, None] * ab), axis=1)


def _anchor_distances(points: np.ndarray, joints: np.ndarray) -> np.ndarray:
    """(N, P) distances of points to every part's anchor (column i = part id i; column 0,
    background, is inf)."""
    from voxmocap.skeleton import BODY_PARTS, JOINT_NAMES  # noqa: PLC0415

    j = {n: joints[i] for i, n in enumerate(JOINT_NAMES)}

    def at(sp):
        return j[sp.a] + sp.t * (j[sp.b] - j[sp.a])

    out = np.full((len(points), len(BODY_PARTS)), np.inf)
    for part in BODY_PARTS:
        if part.id == 0:
            continue
        out[:, part.id] = _point_segment_distance(points, at(part.anchor_from), at(part.anchor_to))
    return out


def _candidate_mask(bone_names: Sequence[str]) -> np.ndarray:
    """(B, P) bool: the parts each bone's vertices may take."""
    from voxmocap.skeleton import BODY_PARTS  # noqa: PLC0415

    pid = {p.name: p.id for p in BODY_PARTS}
    mask = np.zeros((len(bone_names), len(BODY_PARTS)), dtype=bool)
    for b, name in enumerate(bone_names):
        for part in BONE_PARTS[name]:
            mask[b, pid[part]] = True
    return mask


_TIE_M = 1e-9  # distances to two anchors this close are a tie


def _labels(body: AnnyBody, rest: Mapping[str, np.ndarray], head_t: float):
    joints = joints_from_bones(rest["heads"], rest["tails"], head_t=head_t)
    verts = rest["vertices"]
    dist = _anchor_distances(verts, joints)
    allowed = _candidate_mask(body.bone_names)[_dominant_bones(body.model)]
    dist = np.where(allowed, dist, np.inf)
    best = dist.min(axis=1, keepdims=True)
    # A vertex votes for its nearest part, or for all of its nearest parts when they tie
    # (the midline of the symmetric mesh is as near to the right as to the left parts).
    ties = dist <= best + _TIE_M
    vparts = np.argmax(ties, axis=1).astype(np.uint8)      # vertices: the lower id of a tie
    faces = _faces(body)
    votes = ties[faces].sum(axis=1)                        # (F, P)
    top = votes == votes.max(axis=1, keepdims=True)
    fparts = np.argmax(top, axis=1).astype(np.uint8)
    split = np.flatnonzero(top.sum(axis=1) > 1)
    if len(split):
        # No single part with the most votes (three different parts, or a tie carried from
        # the vertices): the one of those whose anchor is the nearest to the centroid.
        cd = _anchor_distances(verts[faces[split]].mean(axis=1), joints)
        fparts[split] = np.argmin(np.where(top[split], cd, np.inf), axis=1)
    return vparts, fparts


def _faces(body: AnnyBody) -> np.ndarray:
    f = body.model.get_triangular_faces().detach().cpu().numpy()
    return np.ascontiguousarray(f, dtype=np.int32)


def vertex_parts(body: AnnyBody | "StudioBody") -> np.ndarray:
    """(V,) uint8 part ids (1..26) of the mesh's vertices (see face_parts)."""
    if isinstance(body, StudioBody):
        return body.vertex_parts.copy()
    return _labels(body, _rest(body), head_centre_t(body))[0]


def face_parts(body: AnnyBody | "StudioBody") -> np.ndarray:
    """(num_faces,) uint8 part ids of voxmocap.skeleton.BODY_PARTS (1..26, never 0), one per
    triangle of ``body.model.get_triangular_faces()``, for this body's shape.

    In the rest pose, each vertex takes, among the parts its dominant skinning bone allows
    (:data:`BONE_PARTS`), the part whose anchor is nearest: the joint for the 13 joint parts,
    the anchor_from..anchor_to segment for the in-between parts (joints from
    :func:`joints_from_bones` with this body's head centre); a vertex equally near to two
    anchors (the mesh's midline, between the right and left parts) votes for both. A
    triangle takes the part most of its vertices vote for; where several parts have as
    many votes, the one of those whose anchor is the nearest to its centroid (so the
    labels are left/right symmetric). Deterministic; the labels then move with the mesh.
    A StudioBody gives (a copy of) the labels it holds."""
    if isinstance(body, StudioBody):
        return body.face_parts.copy()
    return _labels(body, _rest(body), head_centre_t(body))[1]


# ----------------------------------------------------------------------------------------
# The bundle

@dataclasses.dataclass
class StudioBody:
    """One body shape of the studio, ready to pose.

    ``faces`` (F, 3) int32 C-contiguous, ``face_parts`` (F,) uint8 and ``vertex_parts``
    (V,) uint8 part ids, ``height_m`` the rest mesh's extent along Z, ``head_t`` this
    body's head centre along its Head bone, ``rest_joints`` (13, 3) in the rest pose
    (hips at the origin, facing -Y, left at +X)."""

    body: AnnyBody
    phenotype: dict
    faces: np.ndarray
    face_parts: np.ndarray
    vertex_parts: np.ndarray
    height_m: float
    head_t: float
    rest_joints: np.ndarray
    name: str | None = None

    @classmethod
    def create(cls, phenotype: Mapping[str, float] | None = None, *, model=None,
               name: str | None = None) -> "StudioBody":
        """The body of this phenotype (anny's default when None); ``model``: an anny model
        (the process-wide cmu_mb one when None)."""
        phenotype = {k: float(v) for k, v in (phenotype or {}).items()}
        unknown = set(phenotype) - set(PHENOTYPE_NAMES)
        if unknown:
            raise ValueError(f"unknown phenotype keys {sorted(unknown)}; known: {PHENOTYPE_NAMES}")
        body = AnnyBody.create(phenotype, model=model)
        rest = _rest(body)
        head_t = head_centre_t(body, rest)
        vparts, fparts = _labels(body, rest, head_t)
        faces = _faces(body)
        return cls(body=body, phenotype=dict(phenotype), faces=faces, face_parts=fparts,
                   vertex_parts=vparts, height_m=float(body.height_m), head_t=head_t,
                   rest_joints=joints_from_bones(rest["heads"], rest["tails"], head_t=head_t),
                   name=name)

    @classmethod
    def reference(cls, name: str, *, model=None) -> "StudioBody":
        """One of REFERENCE_PHENOTYPES by name."""
        if name not in REFERENCE_PHENOTYPES:
            raise ValueError(f"unknown reference body {name!r}; known: {list(REFERENCE_PHENOTYPES)}")
        return cls.create(REFERENCE_PHENOTYPES[name], model=model, name=name)

    @property
    def num_vertices(self) -> int:
        return int(self.vertex_parts.shape[0])

    @property
    def age_years(self) -> float | None:
        age = self.phenotype.get("age")
        return None if age is None else years_from_anny_age(age)

    def pose(self, retargeted: Retargeted | np.ndarray, batch_size: int = 128, *,
             vertices: bool = True, num_threads: int | None = 1) -> dict[str, np.ndarray]:
        """Pose the body for every frame of ``retargeted`` (made for this body: retarget(...,
        body.body) or sample_poses(..., body.body); or (F, B, 4, 4) world-orient deltas).

        Returns ``vertices`` (F, V, 3) float32 C-contiguous (unless ``vertices=False``),
        ``joints`` (F, 13, 3) float64 and the bone ends ``heads``/``tails`` (F, 31, 3)
        float64; metres, world frame, Z up.

        ``num_threads``: torch's intra-op threads while posing (restored after; None: leave
        torch's setting). One thread is the fastest: anny's kinematics are many small
        tensor ops, which threads slow down (tools/bench_studio.py), and the studio runs
        frames in a pool of processes anyway."""
        if batch_size < 1:
            raise ValueError(f"batch_size must be >= 1, got {batch_size}")
        if isinstance(retargeted, Retargeted) and retargeted.phenotype and \
                {k: float(v) for k, v in retargeted.phenotype.items()} != self.phenotype:
            raise ValueError("the clip was retargeted onto another body shape "
                             f"({retargeted.phenotype} vs {self.phenotype}): retarget it onto "
                             "this body (its bone lengths and floor contact differ)")
        with _torch_threads(num_threads):
            out = pose_anny(self.body, retargeted, batch_size=batch_size, vertices=vertices)
        result = {"joints": joints_from_bones(out["heads"], out["tails"], head_t=self.head_t),
                  "heads": out["heads"], "tails": out["tails"]}
        if vertices:
            result["vertices"] = np.ascontiguousarray(out["vertices"], dtype=np.float32)
        return result


@contextlib.contextmanager
def _torch_threads(count: int | None):
    if count is None:
        yield
        return
    import torch  # noqa: PLC0415

    before = torch.get_num_threads()
    torch.set_num_threads(int(count))
    try:
        yield
    finally:
        torch.set_num_threads(before)


def sample_bodies(count: int, rng: np.random.Generator, *, adults: bool = True,
                  model=None) -> list[StudioBody]:
    """``count`` StudioBody of sample_phenotypes(count, rng, adults)."""
    return [StudioBody.create(p, model=model, name=f"sample_{i}")
            for i, p in enumerate(sample_phenotypes(count, rng, adults=adults))]


# ----------------------------------------------------------------------------------------
# A look at the labels (a developer's check; needs Pillow)

def save_part_preview(body: StudioBody, path: str | Path, vertices: np.ndarray | None = None,
                      *, height_px: int = 640, palette: str = "table") -> Path:
    """A PNG of the mesh coloured by face part, seen from the front (-Y, the subject's left
    on the image's right), the left side (+X) and the back; flat shading, painter's order.
    ``vertices``: (V, 3) a posed mesh (the rest pose when None). ``palette``: "table" (the
    part table's colours) or "distinct" (neighbouring ids far apart in hue: the table's
    colours of a joint and its neighbours are close, e.g. l_foot and l_shin)."""
    import colorsys  # noqa: PLC0415

    from PIL import Image, ImageDraw  # noqa: PLC0415
    from voxmocap.skeleton import BODY_PARTS  # noqa: PLC0415

    if vertices is None:
        vertices = _rest(body.body)["vertices"]
    v = np.asarray(vertices, dtype=np.float64)
    tri = v[body.faces]                                           # (F, 3, 3)
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-12)
    if palette == "table":
        table = np.array([p.rgb for p in BODY_PARTS], dtype=np.float64)
    elif palette == "distinct":
        table = np.array([colorsys.hsv_to_rgb((i * 0.381966) % 1.0, (0.95, 0.55)[i % 2],
                                              (1.0, 0.75)[(i // 2) % 2]) for i in
                          range(len(BODY_PARTS))]) * 255.0
    else:
        raise ValueError(f"palette must be 'table' or 'distinct', got {palette!r}")
    colours = table[body.face_parts]
    lo, hi = v.min(0), v.max(0)
    scale = (height_px - 20) / (hi[2] - lo[2])
    # (image-x axis, depth axis towards the viewer) of each view.
    views = [(np.array([1.0, 0, 0]), np.array([0, -1.0, 0])),
             (np.array([0, -1.0, 0]), np.array([1.0, 0, 0])),
             (np.array([-1.0, 0, 0]), np.array([0, 1.0, 0]))]
    width = int(max(hi[0] - lo[0], hi[1] - lo[1]) * scale) + 40
    img = Image.new("RGB", (width * len(views), height_px), (255, 255, 255))
    draw = ImageDraw.Draw(img)
    for k, (xa, toward) in enumerate(views):
        depth = tri.mean(axis=1) @ toward
        order = np.argsort(depth)
        cx = 0.5 * ((lo + hi) @ xa)
        shade = np.clip(normal @ toward, 0.0, 1.0) * 0.7 + 0.3
        for f in order:
            if normal[f] @ toward <= 0:
                continue
            xs = (tri[f] @ xa - cx) * scale + width * (k + 0.5)
            ys = height_px - 10 - (tri[f, :, 2] - lo[2]) * scale
            c = tuple(int(x) for x in colours[f] * shade[f])
            draw.polygon(list(zip(xs.tolist(), ys.tolist())), fill=c)
    path = Path(path)
    img.save(path)
    return path
