"""What the viewer and the report's pictures draw: the stick figure's bones, the part
colours, and a matplotlib picture of one frame (voxels coloured by part, skeletons)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from voxmocap.skeleton import BODY_PARTS, JOINT_NAMES

_J = {n: i for i, n in enumerate(JOINT_NAMES)}
# The stick figure: the limbs, and the torso drawn between joints (no derived points).
BONES: tuple[tuple[int, int], ...] = tuple((_J[a], _J[b]) for a, b in (
    ("head", "r_shoulder"), ("head", "l_shoulder"), ("r_shoulder", "l_shoulder"),
    ("r_shoulder", "r_elbow"), ("r_elbow", "r_wrist"), ("l_shoulder", "l_elbow"), ("l_elbow", "l_wrist"),
    ("r_shoulder", "r_hip"), ("l_shoulder", "l_hip"), ("r_hip", "l_hip"),
    ("r_hip", "r_knee"), ("r_knee", "r_foot"), ("l_hip", "l_knee"), ("l_knee", "l_foot")))

PART_RGB = np.array([p.rgb for p in BODY_PARTS], dtype=np.uint8)   # (parts, 3), by part id
ESTIMATE_RGB = (255, 200, 0)
TRUTH_RGB = (0, 200, 255)


def bone_segments(joints_m: np.ndarray) -> np.ndarray:
    """(B, 2, 3) the bones whose two joints are both there."""
    segs = [(joints_m[a], joints_m[b]) for a, b in BONES
            if np.all(np.isfinite(joints_m[a])) and np.all(np.isfinite(joints_m[b]))]
    return np.array(segs, dtype=np.float64).reshape(-1, 2, 3)


def part_colours(parts: np.ndarray) -> np.ndarray:
    """(N, 3) uint8 colours of part ids (the part table's)."""
    return PART_RGB[np.clip(np.asarray(parts, dtype=np.int64), 0, len(PART_RGB) - 1)]


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def draw_frame(ax, voxels_m: np.ndarray | None = None, parts: np.ndarray | None = None,
               estimate_m: np.ndarray | None = None, truth_m: np.ndarray | None = None,
               points_m: np.ndarray | None = None, max_voxels: int = 6000, seed: int = 0) -> None:
    """Draws one frame on a 3D matplotlib axis: voxels coloured by part, depth points in
    grey, the estimated skeleton (yellow) and the true one (cyan)."""
    rng = np.random.default_rng(seed)
    everything = []
    if points_m is not None and len(points_m):
        p = points_m[rng.choice(len(points_m), min(len(points_m), 4000), replace=False)]
        ax.scatter(p[:, 0], p[:, 1], p[:, 2], s=0.3, c="0.6", alpha=0.4, depthshade=False)
    if voxels_m is not None and len(voxels_m):
        keep = rng.choice(len(voxels_m), min(len(voxels_m), max_voxels), replace=False)
        v = voxels_m[keep]
        colours = part_colours(parts[keep]) / 255.0 if parts is not None else "0.5"
        ax.scatter(v[:, 0], v[:, 1], v[:, 2], s=2, c=colours, alpha=0.5, depthshade=False, linewidths=0)
        everything.append(v)
    for joints, rgb, label in ((truth_m, TRUTH_RGB, "true"), (estimate_m, ESTIMATE_RGB, "estimate")):
        if joints is None:
            continue
        colour = np.array(rgb) / 255.0
        for seg in bone_segments(joints):
            ax.plot(seg[:, 0], seg[:, 1], seg[:, 2], color=colour, lw=2)
        ok = np.isfinite(joints).all(axis=1)
        ax.scatter(joints[ok, 0], joints[ok, 1], joints[ok, 2], s=14, color=colour, label=label, depthshade=False)
        everything.append(joints[ok])
    if everything:
        pts = np.concatenate(everything)
        centre = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
        half = max(0.5 * float((pts.max(axis=0) - pts.min(axis=0)).max()), 0.3) * 1.05
        ax.set_xlim(centre[0] - half, centre[0] + half)
        ax.set_ylim(centre[1] - half, centre[1] + half)
        ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x (m)", fontsize=7)
    ax.set_ylabel("y (m)", fontsize=7)
    ax.set_zlabel("z (m)", fontsize=7)
    ax.tick_params(labelsize=6)


def save_frame_picture(path: str | Path, title: str | None = None, elev: float = 12.0, azim: float = -60.0,
                       **frame) -> Path:
    """One frame (see draw_frame) as a PNG."""
    plt = _plt()
    fig = plt.figure(figsize=(5, 5), dpi=120)
    ax = fig.add_subplot(projection="3d")
    draw_frame(ax, **frame)
    ax.view_init(elev=elev, azim=azim)
    if title:
        ax.set_title(title, fontsize=9)
    if frame.get("estimate_m") is not None or frame.get("truth_m") is not None:
        ax.legend(loc="upper right", fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return Path(path)
