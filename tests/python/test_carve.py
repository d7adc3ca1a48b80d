"""Carving from Python: results as views, fast against reference, one grid per person."""

import numpy as np

from voxmocap import _core


def test_results_are_read_only_views_without_copies(rig3, two_people_frame_set):
    f = two_people_frame_set
    result = _core.carve_persons(rig3, f["depths"], f["labels"], 2)[0]
    occupancy, indices = result.occupancy, result.indices
    assert occupancy.shape == tuple(result.grid.size_vox) and occupancy.dtype == np.uint8
    assert indices.shape == (result.num_occupied, 3) and indices.dtype == np.int32
    # Two reads share the engine's memory: no copy was made.
    assert np.shares_memory(result.occupancy, occupancy)
    assert np.shares_memory(result.indices, indices)
    assert not occupancy.flags.owndata and not occupancy.flags.writeable
    # The view keeps the result alive after the Python name is gone.
    del result
    assert occupancy[tuple(indices[0])] == 1
    assert int(occupancy.sum()) == len(indices)


def test_indices_and_centres_agree_with_the_grid(rig3, two_people_frame_set):
    f = two_people_frame_set
    result = _core.carve_persons(rig3, f["depths"], f["labels"], 2)[1]
    grid = result.grid
    np.testing.assert_array_equal(np.argwhere(result.occupancy), result.indices)
    expected = np.asarray(grid.origin_m) + (result.indices + 0.5) * grid.voxel_size_m
    np.testing.assert_allclose(result.centres_m, expected, atol=1e-6)
    # The grid sits on the 1 cm lattice, so grids of different frames line up.
    np.testing.assert_allclose(np.asarray(grid.origin_m) / 0.01, np.round(np.asarray(grid.origin_m) / 0.01), atol=1e-6)


def test_fast_carver_matches_reference_and_is_deterministic(rig3, two_people_frame_set):
    f = two_people_frame_set
    grid = _core.GridSpec([-1.0, -0.4, 0.0], [80, 60, 190], 0.01)
    config = _core.CarveConfig()
    for person in (1, 2):
        fast = _core.carve(rig3, f["depths"], f["labels"], person, grid, config)
        ref = _core.carve(rig3, f["depths"], f["labels"], person, grid, config, reference=True)
        np.testing.assert_array_equal(fast.occupancy, ref.occupancy)
        one_thread = _core.CarveConfig()
        one_thread.num_threads = 1
        again = _core.carve(rig3, f["depths"], f["labels"], person, grid, one_thread)
        assert fast.indices.tobytes() == again.indices.tobytes()


def test_each_person_carves_near_their_stand_in(rig3, two_people_frame_set):
    f = two_people_frame_set
    results = _core.carve_persons(rig3, f["depths"], f["labels"], len(f["segmentation"].persons))
    assert len(results) == 2
    for result, stand_in in zip(results, f["people"]):  # persons are numbered by x, as are the stand-ins
        centres = result.centres_m.astype(np.float64)
        assert np.linalg.norm(centres[:, :2].mean(axis=0) - stand_in.centre_xy_m) < 0.05
        kept = stand_in.contains(centres).sum()
        # Most of what survives is the stand-in itself (the rest is the visual hull's excess).
        assert kept / len(centres) > 0.75


def test_no_person_no_voxels(rig3, two_people_frame_set):
    f = two_people_frame_set
    empty_labels = [np.zeros_like(l) for l in f["labels"]]
    results = _core.carve_persons(rig3, f["depths"], empty_labels, 1)
    assert results[0].num_occupied == 0
    assert _core.carve_persons(rig3, f["depths"], empty_labels, 0) == []
