"""SkeletonTracker: the one-call pipeline gives what composing the stages from Python gives."""

import math
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from voxmocap import _core
from voxmocap.tracking.skeleton_tracker import SkeletonTracker
from voxmocap.training.forest import ForestConfig, train_forest


def _model(canonical_heading: bool, voxel_size_m: float = 0.01, heading_sign: str | None = None,
           position_share: float = 0.0, extra: dict | None = None, num_trees: int = 2):
    # Any model of the body-part table will do: the answer is compared, not judged.
    frames = [_core.forest_body_scene(40 + i) for i in range(2)]
    if position_share > 0:
        frames = [f + ((35, 45, 0),) for f in frames]  # any reference: the scenes stand in for people
    config = ForestConfig(num_trees=num_trees, max_depth=12, num_candidates=30, window_vox=30, subsample_fraction=0.3,
                          num_classes=int(_core.NUM_PARTS), voxel_size_m=voxel_size_m, seed=5,
                          position_share=position_share)
    provenance = {"canonical_heading": canonical_heading, **(extra or {})}
    if heading_sign is not None:
        provenance["heading_sign"] = heading_sign
        provenance["joint_offsets"] = {"r_wrist": {"constant_m": [0.01, -0.02, 0.03], "pull_m": 0.05},
                                       "head": {"constant_m": [0.0, 0.02, -0.01], "pull_m": 0.04},
                                       "l_elbow": {"constant_m": [0.0, 0.0, 0.0], "pull_m": -0.02,
                                                   "child_pull_m": [[-0.03, 0.01, 0.0], [0.0, -0.02, 0.02],
                                                                    [0.01, 0.0, -0.03]]}}
    return train_forest(frames, config, provenance=provenance)


@pytest.fixture(scope="module")
def models():
    return {True: _model(True), False: _model(False), "forest": _model(True, heading_sign="forest", num_trees=3)}


def _assert_same(one_call, by_stages, keep_voxels):
    assert len(one_call.skeletons) == len(by_stages.skeletons) == 2
    for a, b in zip(one_call.skeletons, by_stages.skeletons):
        assert (a.person_id, a.num_voxels) == (b.person_id, b.num_voxels)
        np.testing.assert_array_equal(a.found, b.found)
        assert a.found.sum() >= 5
        # Bit for bit on this machine; the turn back to the world is C++'s cos/sin against
        # numpy's, which may differ in the last bit where numpy uses its own SIMD routines.
        np.testing.assert_allclose(a.joints_m, b.joints_m, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(a.confidence, b.confidence)
        assert a.yaw_rad == b.yaw_rad
        np.testing.assert_array_equal(a.pivot_m, b.pivot_m)
        if keep_voxels:
            np.testing.assert_array_equal(a.carved.indices, b.carved.indices)
            np.testing.assert_array_equal(a.posteriors, b.posteriors)
        else:
            assert a.carved is None and a.posteriors is None


def _tracker_with(rig3, fs, model, **settings) -> SkeletonTracker:
    """A tracker whose one-call pipeline runs the model's settings with these fields changed
    (the composed stages read the same settings)."""
    tracker = SkeletonTracker(rig3, fs["backgrounds"], model)
    for field, value in settings.items():
        setattr(tracker._settings, field, value)
    tracker._pipeline = _core.SkeletonPipeline(rig3, list(fs["backgrounds"]), model.to_bytes(),
                                               tracker._pipeline_config())
    return tracker


@pytest.mark.parametrize("canonical", [False, True, "forest"])
@pytest.mark.parametrize("keep_voxels", [False, True])
def test_one_call_equals_the_stages_composed_in_python(rig3, two_people_frame_set, models, canonical, keep_voxels):
    """Also for the forest heading rule: two half turns scored by the forest on sampled
    voxels, then the axis refined from its shoulders and hips (heading.py, in C++ and Python)."""
    fs = two_people_frame_set
    tracker = SkeletonTracker(rig3, fs["backgrounds"], models[canonical], keep_voxels=keep_voxels)
    assert tracker.canonical_heading == bool(canonical)
    assert tracker.heading_sign == ("forest" if canonical == "forest" else "feet")
    one_call = tracker.process(fs["depths"])
    _assert_same(one_call, tracker.process_by_stages(fs["depths"]), keep_voxels)
    t = one_call.timings_ms
    assert set(t) == {"segment", "carve", "turn", "classify", "joints", "total"}
    assert t["total"] >= t["segment"] + t["carve"] + t["classify"] + t["joints"] > 0
    assert (t["turn"] > 0) == bool(canonical)


@pytest.mark.parametrize("passes, stop_deg, trees", [(1, 2.0, 2), (6, 0.0, 2), (3, 2.0, 1), (3, 2.0, 0)])
def test_heading_refinement_passes_in_both_paths(rig3, two_people_frame_set, models, passes, stop_deg, trees):
    """The axis corrected once, or again and again on the grid turned by the last correction,
    measured with one tree, two or every tree: the one call (C++) and the composed stages
    (Python) turn each person alike."""
    fs = two_people_frame_set
    assert models["forest"].num_trees == 3  # 1, 2 and 0 (every tree) walk different trees
    tracker = _tracker_with(rig3, fs, models["forest"], refine_heading_passes=passes,
                            refine_heading_stop_deg=stop_deg, heading_trees=trees)
    _assert_same(tracker.process(fs["depths"]), tracker.process_by_stages(fs["depths"]), False)
    bad = tracker._pipeline_config()
    bad.refine_heading_passes = 0
    with pytest.raises(ValueError, match="refine_heading_passes"):
        _core.SkeletonPipeline(rig3, list(fs["backgrounds"]), models["forest"].to_bytes(), bad)
    bad.refine_heading_passes = passes  # (the same settings object)
    bad.heading_trees = -1
    with pytest.raises(ValueError, match="heading_trees: must be >= 0"):
        _core.SkeletonPipeline(rig3, list(fs["backgrounds"]), models["forest"].to_bytes(), bad)


def test_a_person_too_small_and_joints_too_few_sensors_see_alike_in_both_paths(rig3, two_people_frame_set, models):
    """PipelineConfig.min_person_voxels and min_joint_views: the one call (C++) and the
    composed stages (Python) report the same people and find the same joints."""
    fs = two_people_frame_set
    everyone = SkeletonTracker(rig3, fs["backgrounds"], models["forest"]).process(fs["depths"])
    sizes = sorted(s.num_voxels for s in everyone.skeletons)
    assert len(sizes) == 2 and sizes[0] < sizes[1]
    tracker = _tracker_with(rig3, fs, models["forest"], min_person_voxels=sizes[0] + 1, min_joint_views=2)
    one_call, by_stages = tracker.process(fs["depths"]), tracker.process_by_stages(fs["depths"])
    assert [s.num_voxels for s in one_call.skeletons] == [s.num_voxels for s in by_stages.skeletons] == [sizes[1]]
    a, b = one_call.skeletons[0], by_stages.skeletons[0]
    np.testing.assert_array_equal(a.found, b.found)
    np.testing.assert_allclose(a.joints_m, b.joints_m, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(a.confidence, b.confidence)
    assert len(one_call.headings) == 1


def test_joints_too_few_sensors_have_in_view_are_not_found(rig3, two_people_frame_set, models):
    """The composed stages' rule: fewer than min_joint_views sensors (or than all but one)
    with the joint in view drop it; the ring's middle is in all three views."""
    fs = two_people_frame_set
    tracker = _tracker_with(rig3, fs, models["forest"], min_joint_views=2)
    middle, above, near = np.array([0.0, 0.0, 0.9]), np.array([0.0, 0.0, 9.0]), None
    eye = np.asarray(rig3.sensors[0].centre_m)
    for k in range(1, 40):  # a point in front of the first sensor alone
        p = eye + (middle - eye) * k / 100 + np.array([0.0, 0.0, 0.05])
        if rig3.sensors[0].has_in_view(p) and rig3.sensors_with_in_view(p) == 1:
            near = p
            break
    assert near is not None
    positions = np.stack([middle, above, near, middle])
    found = np.array([True, True, True, False])
    np.testing.assert_array_equal(tracker._in_enough_views(positions, found), [True, False, False, False])
    tracker._settings.min_joint_views = 1
    np.testing.assert_array_equal(tracker._in_enough_views(positions, found), [True, False, True, False])
    tracker._settings.min_joint_views = 0
    np.testing.assert_array_equal(tracker._in_enough_views(positions, found), found)


@pytest.mark.parametrize("axes, every", [(4, 48), (8, 24), (3, 7)])
def test_heading_axes_searched_alike_in_both_paths(rig3, two_people_frame_set, models, axes, every):
    """A frame set decided afresh with several axes scored (PipelineConfig.heading_axes): the
    one call (C++) and the composed stages (Python) pick the same axis and half turn, and
    the search turns some person otherwise than the band's axis alone does (it is tested,
    not skipped)."""
    fs = two_people_frame_set
    tracker = _tracker_with(rig3, fs, models["forest"], heading_axes=1)
    alone = tracker.process(fs["depths"])
    _assert_same(alone, tracker.process_by_stages(fs["depths"]), False)
    tracker = _tracker_with(rig3, fs, models["forest"], heading_axes=axes, heading_axes_sample_every=every)
    searched = tracker.process(fs["depths"])
    _assert_same(searched, tracker.process_by_stages(fs["depths"]), False)
    assert any(a.yaw_rad != b.yaw_rad for a, b in zip(alone.skeletons, searched.skeletons))
    # Followed, a person keeps the earlier heading's half turn.
    followed = tracker.process(fs["depths"], searched.headings)
    for a, b in zip(followed.skeletons, searched.skeletons):
        assert abs(math.remainder(a.yaw_rad - b.yaw_rad, 2 * math.pi)) < math.pi / 2
    bad = tracker._pipeline_config()
    bad.heading_axes = 0
    with pytest.raises(ValueError, match=r"heading_axes: must be in \[1, 32\], got 0"):
        _core.SkeletonPipeline(rig3, list(fs["backgrounds"]), models["forest"].to_bytes(), bad)
    bad.heading_axes, bad.heading_axes_sample_every = 4, 0
    with pytest.raises(ValueError, match="heading_axes_sample_every: must be >= 1, got 0"):
        _core.SkeletonPipeline(rig3, list(fs["backgrounds"]), models["forest"].to_bytes(), bad)


def test_a_followed_person_turned_far_from_the_earlier_axis_is_found_again(rig3, two_people_frame_set, models):
    """Followed, the forest also scores axes spread from the earlier heading's
    (PipelineConfig.heading_axes_followed): a person who turned an eighth of a turn since the
    frame set before (a spinning dancer) is turned as if decided afresh, a quarter turn too
    unless the switch's margin grows with its angle, while one who did not turn keeps the
    earlier axis, which another must beat by heading_switch_margin."""
    fs = two_people_frame_set
    tracker = _tracker_with(rig3, fs, models["forest"], heading_axes=8, heading_axes_followed=4)
    afresh = tracker.process(fs["depths"])
    near = lambda a, b, deg: abs(math.remainder(a - b, 2 * math.pi)) < math.radians(deg)  # noqa: E731
    kept = tracker.process(fs["depths"], afresh.headings)
    for a, b in zip(kept.skeletons, afresh.skeletons):
        assert near(a.yaw_rad, b.yaw_rad, 5)
    eighth = [(yaw + math.pi / 4, pivot, 0.0) for yaw, pivot, _ in afresh.headings]
    for a, b in zip(tracker.process(fs["depths"], eighth).skeletons, afresh.skeletons):
        assert near(a.yaw_rad, b.yaw_rad, 5)
    quarter = [(yaw + math.pi / 2, pivot, 0.0) for yaw, pivot, _ in afresh.headings]
    # The earlier axis alone stays a quarter turn off for some person; so does a margin no
    # other axis beats, to the byte.
    alone = _tracker_with(rig3, fs, models["forest"], heading_axes=8, heading_axes_followed=1)
    alone = alone.process(fs["depths"], quarter)
    assert any(not near(a.yaw_rad, b.yaw_rad, 30) for a, b in zip(alone.skeletons, afresh.skeletons))
    held = _tracker_with(rig3, fs, models["forest"], heading_axes=8, heading_switch_margin=1e9)
    held = held.process(fs["depths"], quarter)
    assert [s.yaw_rad for s in held.skeletons] == [s.yaw_rad for s in alone.skeletons]
    for a, b in zip(held.skeletons, alone.skeletons):
        np.testing.assert_array_equal(a.joints_m, b.joints_m)
    # A quarter-turn switch must beat the earlier axis by heading_switch_margin_per_deg a
    # degree beyond 45 more: found again with none, refused for somebody with a large one.
    free = _tracker_with(rig3, fs, models["forest"], heading_axes=8, heading_switch_margin_per_deg=0.0)
    for a, b in zip(free.process(fs["depths"], quarter).skeletons, afresh.skeletons):
        assert near(a.yaw_rad, b.yaw_rad, 5)
    steady = _tracker_with(rig3, fs, models["forest"], heading_axes=8, heading_switch_margin_per_deg=1.0)
    steady = steady.process(fs["depths"], quarter)
    assert any(not near(a.yaw_rad, b.yaw_rad, 5) for a, b in zip(steady.skeletons, afresh.skeletons))
    bad = tracker._pipeline_config()
    bad.heading_switch_margin_per_deg = -0.001
    with pytest.raises(ValueError, match="heading_switch_margin_per_deg: must be >= 0, got -0.001"):
        _core.SkeletonPipeline(rig3, list(fs["backgrounds"]), models["forest"].to_bytes(), bad)
    bad.heading_switch_margin_per_deg = 0.0
    bad.heading_axes_followed = 33
    with pytest.raises(ValueError, match=r"heading_axes_followed: must be in \[1, 32\], got 33"):
        _core.SkeletonPipeline(rig3, list(fs["backgrounds"]), models["forest"].to_bytes(), bad)
    bad.heading_axes_followed, bad.heading_switch_margin = 4, -0.1
    with pytest.raises(ValueError, match="heading_switch_margin: must be >= 0, got -0.1"):
        _core.SkeletonPipeline(rig3, list(fs["backgrounds"]), models["forest"].to_bytes(), bad)


def test_position_tests_and_the_models_mean_shift_in_both_paths(rig3, two_people_frame_set):
    """A model with position tests gets each turned person's reference in the one call (C++)
    as in the composed stages (Python), and the tracker runs the mean shift the model's
    corrections were fitted with."""
    fs = two_people_frame_set
    ms = {"target_radius_m": 0.15}
    # ... and the limb repairs they were fitted after.
    repairs = {"wrist_reach_m": 0.3, "elbow_reach_m": 0.0, "min_forearm_m": 0.15}
    model = _model(True, heading_sign="forest", position_share=0.3, extra={"mean_shift": ms, "limb_pairs": repairs})
    assert model.uses_position
    tracker = SkeletonTracker(rig3, fs["backgrounds"], model)
    assert tracker.mean_shift.target_radius_m == 0.15
    assert (tracker.limb_repair.wrist_reach_m, tracker.limb_repair.elbow_reach_m) == (0.3, 0.0)
    assert tracker.limb_repair.min_forearm_m == 0.15
    assert tracker.limb_repair.min_separation_m == _core.LimbRepairConfig().min_separation_m  # not recorded: default
    _assert_same(tracker.process(fs["depths"]), tracker.process_by_stages(fs["depths"]), False)
    bad = _model(True, heading_sign="forest", extra={"mean_shift": {"target_radius_m": -1.0}})
    with pytest.raises(ValueError, match="target_radius_m"):
        SkeletonTracker(rig3, fs["backgrounds"], bad)
    bad = _model(True, heading_sign="forest", extra={"limb_pairs": {"wrist_reach_m": -1.0}})
    with pytest.raises(ValueError, match="wrist_reach_m"):
        SkeletonTracker(rig3, fs["backgrounds"], bad)
    bad = _model(True, heading_sign="forest", extra={"limb_pairs": {"forearm_end_quantile": 2.0}})
    with pytest.raises(ValueError, match="forearm_end_quantile"):
        SkeletonTracker(rig3, fs["backgrounds"], bad)


def test_an_unknown_heading_rule_is_refused(rig3, two_people_frame_set):
    model = _model(True, heading_sign="nose")
    with pytest.raises(ValueError, match="heading rule 'nose'"):
        SkeletonTracker(rig3, two_people_frame_set["backgrounds"], model)


def test_frames_run_concurrently_with_the_same_answer(rig3, two_people_frame_set, models):
    fs = two_people_frame_set
    tracker = SkeletonTracker(rig3, fs["backgrounds"], models[True])
    alone = tracker.process(fs["depths"])
    with ThreadPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(tracker.process, [fs["depths"]] * 2))
    for r in results:
        for a, b in zip(r.skeletons, alone.skeletons):
            np.testing.assert_array_equal(a.joints_m, b.joints_m)


def test_nobody_in_view_gives_no_skeleton(rig3, two_people_frame_set, models):
    fs = two_people_frame_set
    result = SkeletonTracker(rig3, fs["backgrounds"], models[True]).process(fs["backgrounds"])
    assert result.skeletons == [] and result.timings_ms["classify"] == 0.0


def test_bad_input_is_refused(rig3, two_people_frame_set, models):
    fs = two_people_frame_set
    depths, backgrounds = fs["depths"], fs["backgrounds"]
    tracker = SkeletonTracker(rig3, backgrounds, models[True])
    with pytest.raises(ValueError, match="one depth image per sensor"):
        tracker.process(depths[:2])
    with pytest.raises(ValueError, match="depths\\[1\\]"):
        tracker.process([depths[0], depths[1][:240], depths[2]])
    with pytest.raises(TypeError, match="depths\\[0\\]"):
        tracker.process([depths[0].astype(np.float32), depths[1], depths[2]])
    with pytest.raises(ValueError, match="C-contiguous"):
        tracker.process([np.asfortranarray(depths[0]), depths[1], depths[2]])
    with pytest.raises(ValueError, match="background"):
        SkeletonTracker(rig3, backgrounds[:2], models[True])
    coarse = _model(True, voxel_size_m=0.02)
    with pytest.raises(ValueError, match="voxel size"):
        SkeletonTracker(rig3, backgrounds, coarse)
    with pytest.raises(ValueError, match="voxels"):  # the engine checks it too
        _core.SkeletonPipeline(rig3, backgrounds, coarse.to_bytes(), _core.PipelineConfig())
    with pytest.raises(ValueError):
        _core.SkeletonPipeline(rig3, backgrounds, b"not a model", _core.PipelineConfig())
    other_parts = train_forest([_core.forest_box_scene(1)], ForestConfig(num_trees=1, max_depth=4, num_candidates=10,
                                                                       num_classes=5, window_vox=10, seed=1))
    with pytest.raises(ValueError, match="classes"):
        _core.SkeletonPipeline(rig3, backgrounds, other_parts.to_bytes(), _core.PipelineConfig())


def test_a_default_pipeline_config_corrects_no_joint():
    c = _core.PipelineConfig()
    assert not c.turned_joint_constant_m.any() and not c.joint_pull_m.any() and not c.joint_child_pull_m.any()
    assert c.heading_sign == "feet" and c.sign_sample_every == 24
    with pytest.raises(ValueError, match="heading_sign"):
        c.heading_sign = "nose"


def test_blocks_share_their_representatives_posteriors(rig3, two_people_frame_set, models):
    """The pipeline classifies one voxel of each 2 x 2 x 3 block; predict_carved(block_vox=)
    does the same from Python, and (1, 1, 1) classifies every voxel."""
    fs = two_people_frame_set
    block = list(_core.PipelineConfig().classify_block_vox)
    assert block == [2, 2, 3]
    tracker = SkeletonTracker(rig3, fs["backgrounds"], models[False], keep_voxels=True)
    carved = tracker.process(fs["depths"]).skeletons[0].carved
    representatives, block_of = _core.group_into_blocks(carved, block)
    n = carved.num_occupied
    assert block_of.shape == (n,) and n / 12 <= len(representatives) < n
    assert np.array_equal(representatives[block_of] // block, carved.indices // block)
    model = models[False]
    every, _ = model.predict_carved(carved)
    shared, _ = model.predict_carved(carved, block_vox=block)
    own, _ = model.predict_carved(carved, indices=representatives)
    assert np.array_equal(shared, own[block_of])
    assert np.array_equal(model.predict_carved(carved, block_vox=(1, 1, 1))[0], every)
    with pytest.raises(ValueError, match="block_vox"):
        model.predict_carved(carved, indices=carved.indices, block_vox=(2, 2, 1))
    with pytest.raises(ValueError, match=r"\[1, 8\]"):
        _core.group_into_blocks(carved, [0, 2, 1])
    c = _core.PipelineConfig()
    c.classify_block_vox = [2, 9, 1]
    with pytest.raises(ValueError, match="classify_block_vox"):
        c.validate()


def test_mean_shift_runs_on_the_blocks_each_weighing_its_voxels(rig3, two_people_frame_set, models):
    """block_cells gives each block as one cell (its voxels' centroid, their count): the cells
    hold every voxel once, and the joints from them lie near those from every voxel with its
    block's posteriors; one voxel a cell is the plain call."""
    fs = two_people_frame_set
    tracker = SkeletonTracker(rig3, fs["backgrounds"], models[False], keep_voxels=True)
    carved = tracker.process(fs["depths"]).skeletons[0].carved
    block = list(_core.PipelineConfig().classify_block_vox)
    assert _core.PipelineConfig().joints_from_blocks
    representatives, block_of = _core.group_into_blocks(carved, block)
    cells_m, cell_voxels = _core.block_cells(carved, block_of)
    assert cells_m.shape == (len(representatives), 3) and cell_voxels.dtype == np.float32
    assert cell_voxels.sum() == carved.num_occupied
    centroids = np.stack([np.bincount(block_of, weights=carved.centres_m[:, a]) for a in range(3)], axis=1)
    np.testing.assert_allclose(cells_m, centroids / np.bincount(block_of)[:, None], atol=1e-6)
    rows, _ = models[False].predict_carved(carved, indices=representatives)
    ms = _core.MeanShiftConfig()
    on_blocks = _core.estimate_joints(cells_m, rows, ms, None, cell_voxels)
    on_voxels = _core.estimate_joints(carved.centres_m, rows[block_of], ms)
    both = on_blocks["found"] & on_voxels["found"]
    assert both.sum() >= 6
    # Near, joint by joint, but for at most one: the test model is small, and where a part's
    # posteriors have two close modes the two clouds may settle on different ones.
    apart = np.linalg.norm(on_blocks["positions_m"][both] - on_voxels["positions_m"][both], axis=1)
    assert np.median(apart) < 0.01 and (apart >= 0.03).sum() <= 1, apart
    # A final window's edge (6 cm) takes or leaves a whole block of 2 x 2 x 3 voxels.
    near = apart < 0.03
    np.testing.assert_allclose(on_blocks["support"][both][near], on_voxels["support"][both][near], rtol=0.25)
    ones = _core.estimate_joints(carved.centres_m, rows[block_of], ms, None, np.ones(carved.num_occupied, np.float32))
    np.testing.assert_array_equal(ones["positions_m"], on_voxels["positions_m"])
    with pytest.raises(ValueError, match="cell_voxels"):
        _core.estimate_joints(cells_m, rows, ms, None, cell_voxels[:-1])
    with pytest.raises(ValueError, match="block_of"):
        _core.block_cells(carved, block_of[:-1])
    negative = block_of.copy()
    negative[0] = -1
    with pytest.raises(ValueError, match="has block -1"):
        _core.block_cells(carved, negative)
    bad = cell_voxels.copy()
    bad[3] = -2.0
    with pytest.raises(ValueError, match=r"cell_voxels\[3\] must be a count > 0"):
        _core.estimate_joints(cells_m, rows, ms, None, bad)


def _within_quarter_turn(a: float, b: float) -> bool:
    return abs(np.remainder(a - b + np.pi, 2 * np.pi) - np.pi) < np.pi / 2


def test_a_person_follows_its_earlier_heading_unless_the_evidence_turns(rig3, two_people_frame_set, models):
    """Each frame set's half turn adds its evidence to the earlier frame sets' (kept by
    heading_evidence_keep); the sum's sign decides. No earlier heading decides afresh."""
    fs = two_people_frame_set
    # The band's axis alone afresh (heading_axes 1) and the earlier axis alone followed
    # (heading_axes_followed 1), so that a frame set's own evidence is measured alike afresh
    # and followed (the axes' search scores sparser voxels).
    tracker = _tracker_with(rig3, fs, models["forest"], heading_axes=1, heading_axes_followed=1)
    afresh = tracker.process(fs["depths"])
    assert len(afresh.headings) == len(afresh.skeletons) == 2
    for s, (yaw, pivot, evidence) in zip(afresh.skeletons, afresh.headings):
        assert yaw == s.yaw_rad and evidence >= 0
        np.testing.assert_array_equal(pivot, s.pivot_m)
    again = tracker.process(fs["depths"], [])   # nothing to follow: the same bytes
    assert [s.yaw_rad for s in again.skeletons] == [s.yaw_rad for s in afresh.skeletons]
    for s, t in zip(again.skeletons, afresh.skeletons):
        np.testing.assert_array_equal(s.joints_m, t.joints_m)
    # Following its own headings, each person starts from them (heading_axis_from_earlier)
    # and keeps its half turn, refined again to within a few degrees.
    again = tracker.process(fs["depths"], afresh.headings)
    for s, t in zip(again.skeletons, afresh.skeletons):
        assert abs(np.remainder(s.yaw_rad - t.yaw_rad + np.pi, 2 * np.pi) - np.pi) < np.radians(5)
    keep = tracker._settings.heading_evidence_keep
    assert 0 < keep < 1
    # The opposite half turn a frame set before, held strongly: each person follows it, and
    # its evidence is the earlier's kept share less this frame set's own.
    opposite = [(yaw + np.pi, pivot, 1.0) for yaw, pivot, _ in afresh.headings]
    followed = tracker.process(fs["depths"], opposite)
    for s, (yaw, _, evidence), t in zip(followed.skeletons, followed.headings, afresh.headings):
        assert _within_quarter_turn(s.yaw_rad, t[0] + np.pi)
        assert evidence == pytest.approx(keep * 1.0 - t[2], abs=1e-9)
    # Held weakly, the frame set's own evidence wins; far from the person, it is not its own.
    weak = tracker.process(fs["depths"], [(yaw + np.pi, pivot, 0.0) for yaw, pivot, _ in afresh.headings])
    for s, t in zip(weak.skeletons, afresh.skeletons):
        assert _within_quarter_turn(s.yaw_rad, t.yaw_rad)
    far = tracker.process(fs["depths"], [(yaw + np.pi, pivot + 1.0, 1.0) for yaw, pivot, _ in afresh.headings])
    assert [s.yaw_rad for s in far.skeletons] == [s.yaw_rad for s in afresh.skeletons]
    # Without the earlier axis, the shoulder band's: the same half turns as afresh, same bytes.
    config = tracker._pipeline_config()
    config.heading_axis_from_earlier = False
    plain = _core.SkeletonPipeline(rig3, list(fs["backgrounds"]), models["forest"].to_bytes(), config)
    r = plain.process(list(fs["depths"]), afresh.headings)
    assert [s.yaw_rad for s in r.skeletons] == [s.yaw_rad for s in afresh.skeletons]
    with pytest.raises(ValueError, match="an earlier heading is not finite"):
        tracker.process(fs["depths"], [(float("nan"), np.zeros(2), 0.0)])
    bad = tracker._pipeline_config()
    bad.heading_evidence_keep = 1.0
    with pytest.raises(ValueError, match="heading_evidence_keep: must be in \\[0, 1\\)"):
        _core.SkeletonPipeline(rig3, list(fs["backgrounds"]), models["forest"].to_bytes(), bad)


def test_follows_only_a_recent_earlier_frame_set():
    from voxmocap.tracking.skeleton_tracker import FOLLOW_MAX_GAP_US, follows

    assert not follows(None, 0)
    assert follows(0, 33_333) and follows(0, FOLLOW_MAX_GAP_US)
    assert not follows(0, FOLLOW_MAX_GAP_US + 1) and not follows(33_333, 33_333) and not follows(66_666, 33_333)


# The knees' and feet's rows, and the same rows with the legs traded.
_LEGS, _LEGS_TRADED = [8, 9, 11, 12], [11, 12, 8, 9]


def _kicking(x: float) -> np.ndarray:
    """A standing skeleton at x (the right side on -x) with its right leg raised sideways to
    hip height, as a side kick holds it."""
    joints = np.array([[0, 0, 1.6], [-0.18, 0, 1.4], [-0.2, 0, 1.1], [-0.2, 0, 0.85], [0.18, 0, 1.4], [0.2, 0, 1.1],
                       [0.2, 0, 0.85], [-0.1, 0, 0.9], [-0.1, 0, 0.5], [-0.1, 0, 0.05], [0.1, 0, 0.9], [0.1, 0, 0.5],
                       [0.1, 0, 0.05]], dtype=np.float64)
    joints[8], joints[9] = [-0.5, 0, 0.95], [-0.9, 0, 1.0]
    joints[:, 0] += x
    return joints


def _traded(joints: np.ndarray) -> np.ndarray:
    out = np.array(joints, copy=True)
    out[_LEGS] = joints[_LEGS_TRADED]
    return out


def _skeleton(joints: np.ndarray, person_id: int = 0):
    from voxmocap.tracking.skeleton_tracker import Skeleton

    return Skeleton(person_id, joints, np.isfinite(joints).all(axis=1), np.linspace(0.3, 0.9, 13), 20000)


def test_legs_traded_back_to_follow_the_frame_set_before():
    """A person whose raised right leg took the left leg's labels (knees and feet both, as
    limb repair keeps them together) gets them traded back, positions, flags and confidences,
    when the frame set before had them the right way round; another person, matched to its
    own earlier skeleton, keeps its legs; a person with no earlier skeleton near decides alone."""
    from voxmocap.tracking.skeleton_tracker import follow_earlier_legs

    earlier = [_skeleton(_kicking(0.0)), _skeleton(_kicking(1.5), 1)]
    mislabelled = _traded(_kicking(0.02))
    now = [_skeleton(mislabelled), _skeleton(_kicking(1.52), 1), _skeleton(_traded(_kicking(3.5)), 2)]
    confidence = now[0].confidence.copy()
    assert follow_earlier_legs(earlier, now) == [True, False, False]
    np.testing.assert_array_equal(now[0].joints_m, _kicking(0.02))
    np.testing.assert_array_equal(now[0].confidence, _traded(confidence))
    np.testing.assert_array_equal(now[1].joints_m, _kicking(1.52))
    # Off (swap_ratio 0), or a knee not found: nothing traded.
    again = [_skeleton(mislabelled)]
    off = _core.LegContinuityConfig()
    off.swap_ratio = 0.0
    assert follow_earlier_legs(earlier, again, off) == [False]
    missing = mislabelled.copy()
    missing[11] = np.nan
    assert follow_earlier_legs(earlier, [_skeleton(missing)]) == [False]
    with pytest.raises(ValueError, match="now\\[0\\]"):
        _core.follow_earlier_legs([], [np.zeros((12, 3))])
    bad = _core.LegContinuityConfig()
    bad.match_radius_m = -1.0
    with pytest.raises(ValueError, match="leg_continuity.match_radius_m"):
        bad.validate()


def test_process_follows_the_legs_of_the_frame_set_it_is_given(rig3, two_people_frame_set, models):
    """process(depths, earlier) with the frame set before (its FrameSetSkeletons) trades the
    pipeline's legs as follow_earlier_legs does, with the headings followed as the list alone
    follows them; given the list alone, the legs are as the pipeline found them."""
    from voxmocap.tracking.skeleton_tracker import FrameSetSkeletons, follow_earlier_legs

    fs = two_people_frame_set
    tracker = SkeletonTracker(rig3, fs["backgrounds"], models["forest"])
    afresh = tracker.process(fs["depths"])
    # The stand-in model finds few legs: the pipeline's skeletons are given known legs, the
    # first person's the other way round from its earlier skeleton's.
    pipeline = tracker._pipeline
    legs = [_traded, np.copy]

    class KnownLegs:
        def process(self, depths, headings):
            result = pipeline.process(depths, headings)

            class Result:
                skeletons = [type("S", (), dict(person_id=s.person_id, joints_m=legs[i](_kicking(s.joints_m[0, 0])),
                                                found=np.ones(13, bool), confidence=s.confidence,
                                                num_voxels=s.num_voxels, carved=s.carved, posteriors=s.posteriors,
                                                yaw_rad=s.yaw_rad, pivot_m=s.pivot_m))
                             for i, s in enumerate(result.skeletons)]
                timings_ms = result.timings_ms

                @staticmethod
                def headings():
                    return result.headings()
            return Result

    tracker._pipeline = KnownLegs()
    before = FrameSetSkeletons([_skeleton(_kicking(s.joints_m[0, 0]), s.person_id) for s in afresh.skeletons],
                               {}, afresh.headings)
    followed = tracker.process(fs["depths"], before)
    alone = tracker.process(fs["depths"], afresh.headings)
    assert [s.yaw_rad for s in followed.skeletons] == [s.yaw_rad for s in alone.skeletons]
    np.testing.assert_array_equal(followed.skeletons[0].joints_m, _kicking(afresh.skeletons[0].joints_m[0, 0]))
    np.testing.assert_array_equal(alone.skeletons[0].joints_m, _traded(_kicking(afresh.skeletons[0].joints_m[0, 0])))
    for s, t in zip(followed.skeletons[1:], alone.skeletons[1:]):
        np.testing.assert_array_equal(s.joints_m, t.joints_m)
    assert follow_earlier_legs(before.skeletons, alone.skeletons) == [True, False]
