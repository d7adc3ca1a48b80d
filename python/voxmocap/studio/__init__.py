"""The synthetic capture studio: real motion (BVH, DeepMimic) retargeted onto the anny body,
random poses within joint limits, and scenes of analytic solids. The motion readers live in
voxmocap.io (re-exported here); torch and anny are imported only when a body is made."""

from voxmocap.io.bvh import BvhError, Motion, parse_bvh, read_bvh
from voxmocap.io.deepmimic import DeepMimicError, read_deepmimic
from .retarget import (ANNY_BONES, AnnyBody, Retargeted, RetargetError, bone_direction_errors,
                       load_motion, pose_anny, resample, retarget)
from .body import (REFERENCE_PHENOTYPES, StudioBody, face_parts, joints_from_bones,
                   sample_bodies, sample_phenotypes)

__all__ = ["BvhError", "Motion", "parse_bvh", "read_bvh", "DeepMimicError", "read_deepmimic",
           "ANNY_BONES", "AnnyBody", "Retargeted", "RetargetError", "bone_direction_errors",
           "load_motion", "pose_anny", "resample", "retarget",
           "REFERENCE_PHENOTYPES", "StudioBody", "face_parts", "joints_from_bones",
           "sample_bodies", "sample_phenotypes"]
