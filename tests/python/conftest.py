import numpy as np
import pytest

from voxmocap import _core
from voxmocap.io.rig import ring_rig
from voxmocap.studio.scenes import render_rig, room, stand_in_person


@pytest.fixture(scope="session")
def rig3():
    return ring_rig(num_sensors=3, radius_m=2.6, height_m=1.3, seed=0)


@pytest.fixture(scope="session")
def two_people_frame_set(rig3):
    """Backgrounds, depths and the segmentation of two stand-ins in the room."""
    backgrounds = [d for d, _ in render_rig(rig3, room())]
    people = [stand_in_person(-0.6, 0.1, 20), stand_in_person(0.65, -0.2, 21)]
    frames = render_rig(rig3, room() + [s for p in people for s in p.solids])
    depths = [d for d, _ in frames]
    seg = _core.segment_frame_set(rig3, depths, backgrounds)
    return {"backgrounds": backgrounds, "depths": depths, "ids": [i for _, i in frames],
            "segmentation": seg, "labels": [np.array(l) for l in seg.labels], "people": people}
