"""A rigid stick body in motion, for export tests: every bone keeps its length, the body
walks, turns, leans and twists, swings its legs and bends its arms, elbows and knees. Built
from rotations in the world (Z up), independently of any exporter's hierarchy."""

import numpy as np

from voxmocap.skeleton import JOINT_NAMES

J = {n: i for i, n in enumerate(JOINT_NAMES)}
LENGTHS_M = {"torso": 0.50, "neck": 0.25, "shoulder_half": 0.18, "hip_half": 0.10,
             "upper_arm": 0.29, "forearm": 0.26, "thigh": 0.43, "shin": 0.42}


def rot(axis: int, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    m = np.eye(3)
    m[i, i], m[j, j], m[i, j], m[j, i] = c, c, -s, s
    return m


def walker(num_frames: int = 40, seed: int = 0, frame_time_s: float = 1 / 30) -> np.ndarray:
    """(F, 13, 3) world joints, metres. The body frame: x to its left, y forward, z up."""
    rng = np.random.default_rng(seed)
    ph = rng.uniform(0, 2 * np.pi, 8)
    L = LENGTHS_M
    down = np.array([0.0, 0.0, -1.0])
    out = np.zeros((num_frames, 13, 3))
    for f in range(num_frames):
        t = f * frame_time_s
        body = rot(2, 0.8 * t + ph[0]) @ rot(0, 0.2 * np.sin(2 * t + ph[1]))
        pelvis = np.array([0.5 * np.sin(t), 0.3 * t, 0.95 + 0.03 * np.sin(4 * t)])
        torso = body @ rot(1, 0.3 * np.sin(1.3 * t + ph[2])) @ rot(2, 0.4 * np.sin(t + ph[3]))
        chest = pelvis + L["torso"] * torso[:, 2]
        out[f, J["head"]] = chest + L["neck"] * (torso @ rot(0, 0.3 * np.sin(3 * t)) @ [0, 0, 1.0])
        for side, s in (("r", -1.0), ("l", 1.0)):
            shoulder = chest + s * L["shoulder_half"] * torso[:, 0]
            hip = pelvis + s * L["hip_half"] * body[:, 0]
            arm = torso @ rot(1, s * (0.3 + 0.8 * (1 + np.sin(2 * t + ph[4] + s)))) @ rot(0, 0.6 * np.sin(1.7 * t + s))
            elbow = shoulder + L["upper_arm"] * (arm @ down)
            wrist = elbow + L["forearm"] * (arm @ rot(0, -(0.2 + 0.45 * (1 + np.sin(3 * t + ph[5] + s)))) @ down)
            leg = body @ rot(0, 0.6 * np.sin(2 * t + (0.0 if s < 0 else np.pi))) @ rot(1, 0.1 * s)
            knee = hip + L["thigh"] * (leg @ down)
            foot = knee + L["shin"] * (leg @ rot(0, 0.05 + 0.4 * (1 + np.sin(2 * t + ph[6] + s))) @ down)
            for name, p in (("shoulder", shoulder), ("elbow", elbow), ("wrist", wrist),
                            ("hip", hip), ("knee", knee), ("foot", foot)):
                out[f, J[f"{side}_{name}"]] = p
    return out
