"""Segmentation from Python: two people apart, a chair in the background."""

import numpy as np

from voxmocap import _core
from voxmocap.studio.scenes import FURNITURE_ID


def test_two_people_are_separated_and_matched_across_sensors(two_people_frame_set):
    f = two_people_frame_set
    seg = f["segmentation"]
    assert [p.id for p in seg.persons] == [1, 2]
    for labels, ids in zip(f["labels"], f["ids"]):
        assert labels.shape == (480, 640) and labels.dtype == np.uint8
        for person, object_id in ((1, 20), (2, 21)):
            mine = labels == person
            assert mine.sum() > 2000
            # Person k is the same stand-in in every sensor.
            assert (ids[mine] == object_id).mean() > 0.99
        assert not labels[ids == FURNITURE_ID].any(), "the chair was in the background frames"


def test_background_model_learns_the_empty_room(two_people_frame_set):
    f = two_people_frame_set
    model = _core.BackgroundModel(640, 480)
    for _ in range(3):
        model.add(f["backgrounds"][0])
    model.finalize(0.5)
    assert model.num_frames == 3
    np.testing.assert_array_equal(model.depth_mm, f["backgrounds"][0])


def test_segment_config_is_validated(rig3, two_people_frame_set):
    f = two_people_frame_set
    config = _core.SegmentConfig()
    config.min_component_px = 0
    try:
        _core.segment_frame_set(rig3, f["depths"], f["backgrounds"], config)
    except ValueError as e:
        assert "segment.min_component_px" in str(e)
    else:
        raise AssertionError("a zero minimum component size was accepted")
