"""A small dataset folder without the body model: two stand-ins (analytic solids) walking
in the room, seen by a rig, with rough true joints of one. Seconds to make: for tests and
benchmarks of what reads datasets and streams (capture, viewer, evaluate, export), where
the anny body and its motion would take minutes."""

from __future__ import annotations

import numpy as np

from voxmocap.io.dataset import DatasetWriter, SequenceWriter
from voxmocap.skeleton import JOINT_NAMES
from voxmocap.studio.scenes import render_rig, room, stand_in_person

FRAMES = 3
FRAME_US = 33333


def stand_in_joints(x, y, height=1.75):
    """Joints roughly where a stand-in's solids are."""
    j = np.zeros((13, 3))
    z = {"head": 0.93, "shoulder": 0.8, "elbow": 0.65, "wrist": 0.5, "hip": 0.47, "knee": 0.27, "foot": 0.04}
    j[0] = [x, y, z["head"] * height]
    for side, s in (("r", -1), ("l", 1)):
        for part in ("shoulder", "elbow", "wrist", "hip", "knee", "foot"):
            dx = (0.2 if part in ("shoulder", "elbow", "wrist") else 0.09) * s
            j[JOINT_NAMES.index(f"{side}_{part}")] = [x + dx, y, z[part] * height]
    return j


def write_stand_in_dataset(path, rig, frames: int = FRAMES):
    """The dataset folder at `path`: one background frame, one sequence \"seq0000\" of `frames`."""
    writer = DatasetWriter(path, rig, frame_rate_hz=30.0)
    writer.write_background(0, [d for d, _ in render_rig(rig, room())])
    seq = SequenceWriter(path, "seq0000", [s.name for s in rig.sensors], with_labels=False)
    for f in range(frames):
        a, b = (-0.6 + 0.05 * f, 0.1), (0.65, -0.2 + 0.04 * f)
        people = [stand_in_person(*a, 20), stand_in_person(*b, 21)]
        depths = [d for d, _ in render_rig(rig, room() + [s for p in people for s in p.solids])]
        seq.write_frame(f, depths, None, stand_in_joints(*a), timestamp_us=f * FRAME_US)
    writer.add_sequence(seq.close())
    writer.close()
    return path
