"""The single-sensor baseline (Shotton et al.): the depth-pixel feature, the pixel forest
from the shared trainer, joints with the learnt push-back, and its place in the results."""

import numpy as np
import pytest

from voxmocap import _core
from voxmocap.evaluation.baseline import (PixelConfig, PixelModel, add_baseline_to_results, load_pixel_model, occluded_share,
                               person_masks, train_pixel_forest)
from voxmocap.io.dataset import Dataset
from voxmocap.skeleton import JOINT_NAMES, NUM_JOINTS, NUM_PARTS


@pytest.fixture(scope="module")
def tiny_dataset(tmp_path_factory):
    from voxmocap.studio.simulate import SimulateConfig, simulate

    out = tmp_path_factory.mktemp("pixel_ds") / "ds"
    simulate(SimulateConfig(sequences=2, frames=4, frame_stride=4, seed=3, workers=2), out, progress=False)
    return Dataset(out)


@pytest.fixture(scope="module")
def tiny_model(tiny_dataset):
    cfg = PixelConfig(num_trees=2, max_depth=8, num_candidates=20, pixels_per_image=300, offset_images=8, seed=2)
    return train_pixel_forest([tiny_dataset], cfg, progress=False)


def _analytic_person(z):
    eye = np.eye(3)
    return _core.AnalyticScene([
        _core.Solid.sphere([0, -0.36, z], 0.07, 1), _core.Solid.box([0, -0.1, z + 0.04], [0.11, 0.18, 0.07], eye, 2),
        _core.Solid.cylinder([-0.15, -0.25, z], [-0.22, 0.02, z - 0.08], 0.035, 3),
        _core.Solid.cylinder([0.06, 0.08, z + 0.02], [0.1, 0.42, z + 0.06], 0.045, 4)])


def test_feature_reads_the_constant_off_the_image_and_on_the_background():
    depth = np.full((10, 20), 2000, np.uint16)
    mask = np.zeros((10, 20), np.uint8)
    mask[2:8, 5:15] = 1
    px = np.array([[10, 5]], np.int32)
    off = np.array([[0, 0, 0, 0], [400, 0, 0, 0], [0, -400, 0, 0], [-12, 0, 0, 0], [8, 0, 0, 0]], np.float32)
    f = _core.pixel_features(depth, mask, px, off, 10.0)[0]
    np.testing.assert_allclose(f, [0.0, 8.0, 8.0, 8.0, 0.0], atol=1e-6)
    with pytest.raises(ValueError):
        _core.pixel_features(depth, mask, np.array([[0, 0]], np.int32), off, 10.0)  # not a person pixel


def test_feature_is_depth_invariant():
    sensor = _core.Sensor("s", _core.Intrinsics(), np.eye(4))
    d_near, id_near = _analytic_person(1.5).render(sensor)
    d_far, id_far = _analytic_person(3.0).render(sensor)
    rows, cols = np.nonzero(id_far)
    rows, cols = rows[::7], cols[::7]
    k = sensor.intrinsics
    z = d_far[rows, cols] * 1e-3
    x = (cols - k.cx) / k.fx * z
    y = (rows - k.cy) / k.fy * z
    uv = k.project(np.stack([x, y, z - 1.5], axis=1))
    c2, r2 = np.round(uv[:, 0]).astype(int), np.round(uv[:, 1]).astype(int)
    ok = id_near[r2, c2] == id_far[rows, cols]
    off = np.random.default_rng(0).uniform(-200, 200, (30, 4)).astype(np.float32)
    f_far = _core.pixel_features(d_far, id_far, np.stack([cols[ok], rows[ok]], 1).astype(np.int32), off)
    f_near = _core.pixel_features(d_near, id_near, np.stack([c2[ok], r2[ok]], 1).astype(np.int32), off)
    # Background probes read 10 m - d(x): beyond every threshold (|t| <= 1 m) at both depths.
    diff = np.abs(np.clip(f_far, -1.01, 1.01) - np.clip(f_near, -1.01, 1.01))
    assert np.mean(diff < 0.01) > 0.93


def test_trains_with_the_shared_trainer_and_round_trips(tiny_model, tmp_path):
    m = tiny_model
    assert m.forest.feature_kind == "depth_pixel"
    assert m.config["test_family"] == "threshold" and "pixel" in m.config
    assert m.joint_offsets_m.shape == (NUM_JOINTS,) and np.all(np.abs(m.joint_offsets_m) < 0.3)
    path = tmp_path / "pixel.model"
    m.save(path)
    back = load_pixel_model(path)
    np.testing.assert_allclose(back.joint_offsets_m, m.joint_offsets_m, atol=1e-6)
    assert back.to_bytes() == m.to_bytes()
    with pytest.raises(ValueError):
        _core.Forest.load(str(path))  # the voxel forest refuses a pixel model
    with pytest.raises(ValueError):
        PixelModel.from_bytes(path.read_bytes()[:-3])


def test_fast_inference_equals_the_reference(tiny_model, tiny_dataset):
    seq = tiny_dataset.sequences()[0]
    depths = seq.depth(0)
    masks = person_masks(tiny_dataset, depths, None)
    s = int(np.argmax([m.sum() for m in masks]))
    _, fast, lf = tiny_model.predict(depths[s], masks[s])
    _, ref, lr = tiny_model.predict(depths[s], masks[s], reference=True)
    assert fast.shape[1] == NUM_PARTS and len(fast) > 1000
    assert np.array_equal(fast, ref) and np.array_equal(lf, lr)
    _, one, _ = tiny_model.predict(depths[s], masks[s], num_threads=1)
    assert np.array_equal(one, fast)


def test_joints_are_pushed_back_along_the_ray(tiny_model, tiny_dataset):
    sensor = tiny_dataset.rig.sensors[0]
    modes = np.tile(np.asarray(sensor.centre_m) + np.array([0.0, 0.0, -1.0]), (NUM_JOINTS, 1)) + [2.0, 0, 0]
    pushed = tiny_model.push_back(sensor, modes)
    moved = np.linalg.norm(pushed - np.asarray(sensor.centre_m), axis=1) - np.linalg.norm(
        modes - np.asarray(sensor.centre_m), axis=1)
    np.testing.assert_allclose(moved, tiny_model.joint_offsets_m, atol=1e-9)


def test_baseline_results_on_the_fused_frames(tiny_model, tiny_dataset, tmp_path):
    from voxmocap.evaluation.evaluate import Evaluation, FrameRecord
    from voxmocap.evaluation.report import write_report

    rng = np.random.default_rng(0)
    records = []
    for seq in tiny_dataset.sequences():
        for f in range(seq.num_frames):
            t = seq.joints_m[f]
            records.append(FrameRecord(seq.name, f, t, t + rng.normal(0, 0.03, t.shape), {"total": 1.0}))
    centres = {s.name: np.asarray(s.centre_m) for s in tiny_dataset.rig.sensors}
    fused = Evaluation("fused voxels", records, tiny_dataset.sensors[0], centres)
    results = {"fused": fused.summary()}
    add_baseline_to_results(results, tiny_model, tiny_dataset, fused, frame_step=1, progress=False)
    b = results["baseline"]
    assert set(b["per_sensor"]) == set(tiny_dataset.sensors)
    for s in b["per_sensor"].values():
        assert s["overall"]["frames"] == len(records)
        assert set(s["by_orientation"]) <= {"facing", "side", "back", "unknown"}
        assert set(s["overall"]["ap_10cm"]) == set(JOINT_NAMES)
    assert b["fused_by_orientation"]
    for row in b["fused_by_orientation"].values():
        assert 0 <= row["fused"] <= 1 and 0 <= row["single"] <= 1 and 0 <= row["best_single"] <= 1
    assert (tmp_path / "r").exists() or write_report(tmp_path / "r", results).exists()


def test_occluded_share():
    sensor = _core.Sensor("s", _core.Intrinsics(), np.eye(4))
    depth = np.full((480, 640), 2000, np.uint16)
    joints = np.zeros((NUM_JOINTS, 3))
    joints[:, 2] = 2.05  # just behind the surface: visible
    assert occluded_share(sensor, depth, joints) == 0
    joints[:4, 2] = 2.5  # well behind: hidden
    assert occluded_share(sensor, depth, joints) == pytest.approx(4 / NUM_JOINTS)


def test_facing_only_training_keeps_the_frontal_views_and_is_reproducible(tiny_dataset):
    from voxmocap.evaluation.baseline import training_images
    from voxmocap.evaluation.metrics import angle_to_sensor_deg

    every = training_images(tiny_dataset, PixelConfig(pixels_per_image=100, seed=1), progress=False)
    frontal = training_images(tiny_dataset, PixelConfig(pixels_per_image=100, seed=1, facing_within_deg=90),
                              progress=False)
    centres = [np.asarray(s.centre_m) for s in tiny_dataset.rig.sensors]
    angles = [angle_to_sensor_deg(im.truth_m[None], centres[im.sensor])[0] for im in every]
    assert len(frontal) == sum(a <= 90 for a in angles) and 0 < len(frontal) < len(every)
    assert all(angle_to_sensor_deg(im.truth_m[None], centres[im.sensor])[0] <= 90 for im in frontal)
    # The same pixels in another run: the draw is seeded by a stable hash of the sequence name.
    again = training_images(tiny_dataset, PixelConfig(pixels_per_image=100, seed=1), progress=False)
    assert all(np.array_equal(a.pixels, b.pixels) for a, b in zip(every, again))
    with pytest.raises(ValueError, match="facing_within_deg"):
        training_images(tiny_dataset, PixelConfig(facing_within_deg=0), progress=False)
