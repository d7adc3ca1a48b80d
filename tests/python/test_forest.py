"""The forest through Python: known answer, determinism, the model file, the border."""

import os
import subprocess
import sys

import numpy as np
import pytest

from voxmocap import _core
from voxmocap.io.model_file import ForestConfig, ForestModel, forest_from_bytes, load_forest
from voxmocap.training.forest import train_forest

BOX_CLASSES = 5


def _config(**kw):
    base = dict(num_trees=3, max_depth=14, num_candidates=150, window_vox=16, subsample_fraction=0.3,
                min_samples_leaf=3, num_classes=BOX_CLASSES, seed=3)
    base.update(kw)
    return ForestConfig(**base)


@pytest.fixture(scope="module")
def box_scenes():
    return [_core.forest_box_scene(100 + i) for i in range(8)], [_core.forest_box_scene(900 + i) for i in range(4)]


@pytest.fixture(scope="module")
def model(box_scenes):
    return train_forest(box_scenes[0], _config(), provenance={"data": "box scenes 100-107"})


def test_learns_the_known_answer_on_held_out_scenes(box_scenes, model):
    right = total = 0
    for occupancy, indices, labels in box_scenes[1]:
        posteriors, predicted = model.predict(occupancy, indices)
        assert posteriors.shape == (len(indices), BOX_CLASSES) and posteriors.dtype == np.float32
        assert predicted.dtype == np.uint8
        np.testing.assert_allclose(posteriors.sum(axis=1), 1.0, rtol=1e-5)
        right += int(np.count_nonzero(predicted == labels))
        total += len(labels)
    assert right / total >= 0.95


LAYOUTS = (_core.GridLayout.BIT_PACKED, _core.GridLayout.PADDED_BYTES, _core.GridLayout.DIRECT,
           _core.GridLayout.AUTO)


def test_fast_inference_equals_the_reference(box_scenes, model):
    occupancy, indices, _ = box_scenes[1][0]
    fast = model.predict(occupancy, indices)
    ref = model.predict(occupancy, indices, reference=True)
    assert fast[0].tobytes() == ref[0].tobytes()
    assert np.array_equal(fast[1], ref[1])
    for layout in LAYOUTS:
        other = model._core.predict(occupancy, indices, num_threads=1, layout=layout, vector_kernel=False)
        assert other[0].tobytes() == ref[0].tobytes()


def _cpu_flags() -> set[str]:
    try:
        with open("/proc/cpuinfo") as f:
            flags = next(line for line in f if line.startswith("flags"))
    except (OSError, StopIteration):
        pytest.skip("no /proc/cpuinfo to read the CPU's features from")
    return set(flags.split())


def test_vector_kernels_are_offered_exactly_where_the_cpu_has_them():
    flags = _cpu_flags()
    assert _core.vector_kernel_available() == bool({"avx2", "avx512f"} & flags)
    expected = "avx512" if "avx512f" in flags else "scalar"  # the AVX2 kernel only when asked for
    assert _core.vector_kernel_name() == expected


@pytest.mark.parametrize("cap", ["avx2", "scalar"])
def test_the_environment_sets_the_default_kernel(cap):
    flags = _cpu_flags()
    if cap == "avx2" and "avx2" not in flags:
        pytest.skip("this CPU has no AVX2")
    env = {**os.environ, "VOXMOCAP_FOREST_KERNEL": cap}
    out = subprocess.run([sys.executable, "-c", "from voxmocap import _core; print(_core.vector_kernel_name())"],
                         env=env, capture_output=True, text=True, check=True).stdout.strip()
    assert out == cap


@pytest.mark.skipif(not _core.vector_kernel_available(), reason="this CPU has no AVX2 or AVX-512: no vector kernel "
                    "can run here (predict falls back to the scalar kernel)")
def test_vector_kernel_equals_the_reference(box_scenes, model):
    occupancy, indices, _ = box_scenes[1][0]
    ref = model.predict(occupancy, indices, reference=True)
    for layout in LAYOUTS:
        for isa in (_core.VectorIsa.AVX2, _core.VectorIsa.AVX512, _core.VectorIsa.BEST):
            other = model._core.predict(occupancy, indices, num_threads=1, layout=layout, vector_kernel=True,
                                        vector_isa=isa)
            assert other[0].tobytes() == ref[0].tobytes(), (layout, isa)
            assert np.array_equal(other[1], ref[1])


def test_same_seed_same_bytes_with_one_or_two_threads(box_scenes):
    frames = box_scenes[0][:3]
    cfg = _config(max_depth=8, num_candidates=40, max_split_samples=400)
    cfg.num_threads = 1
    one = train_forest(frames, cfg).to_bytes()
    cfg.num_threads = 2
    two = train_forest(frames, cfg).to_bytes()
    assert one == two
    cfg.seed += 1
    assert train_forest(frames, cfg).to_bytes() != one


def test_save_and_load_round_trip_bit_for_bit(tmp_path, box_scenes, model):
    path = tmp_path / "box.forest"
    model.save(path)
    data = path.read_bytes()
    assert data == model.to_bytes()
    loaded = load_forest(path)
    assert loaded.to_bytes() == data
    occupancy, indices, _ = box_scenes[1][1]
    assert loaded.predict(occupancy, indices)[0].tobytes() == model.predict(occupancy, indices)[0].tobytes()
    meta = loaded.metadata
    assert meta["num_trees"] == 3 and meta["feature_kind"] == "voxel_occupancy5" and meta["window_vox"] == 16
    assert meta["provenance"] == {"data": "box scenes 100-107"}
    assert loaded.config == model.config and loaded.config.num_candidates == 150
    assert "num_threads" not in meta["training_config"]


def test_flipped_or_cut_files_are_refused(tmp_path, model):
    data = model.to_bytes()
    rng = np.random.default_rng(0)
    for i in list(rng.choice(len(data), 200, replace=False)) + [0, 8, 12, 20, len(data) - 1]:
        b = bytearray(data)
        b[i] ^= 0x04
        with pytest.raises(ValueError):
            forest_from_bytes(bytes(b))
    for n in list(rng.choice(len(data), 100, replace=False)) + [0, 23, 24]:
        with pytest.raises(ValueError):
            forest_from_bytes(data[:n])
    path = tmp_path / "cut.forest"
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match="truncated"):
        load_forest(path)
    path.write_bytes(b"GIF89a" + bytes(100))
    with pytest.raises(ValueError, match="magic"):
        load_forest(path)
    with pytest.raises(RuntimeError):
        load_forest(tmp_path / "missing.forest")


def test_progress_is_called_and_its_errors_propagate(box_scenes):
    seen = []
    train_forest(box_scenes[0][:1], _config(num_trees=1, max_depth=3, num_candidates=5), progress=seen.append)
    assert seen and seen[0].depth == 0 and seen[0].level_nodes == 1 and "depth 0" in seen[0].message

    def stop(p):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        train_forest(box_scenes[0][:1], _config(num_trees=1, max_depth=3, num_candidates=5), progress=stop)


def test_config_is_checked(box_scenes):
    frames = box_scenes[0][:1]
    for bad in (dict(num_trees=0), dict(window_vox=0), dict(window_vox=255), dict(subsample_fraction=0.0),
                dict(test_family="oblique"), dict(min_samples_leaf=0), dict(num_classes=1)):
        with pytest.raises(ValueError):
            train_forest(frames, _config(**bad))
    occupancy, indices, labels = frames[0]
    too_big = labels.copy()
    too_big[0] = BOX_CLASSES
    with pytest.raises(ValueError, match="label"):
        train_forest([(occupancy, indices, too_big)], _config())
    empty_voxel = indices.copy()
    empty_voxel[0] = (0, 0, 0)
    with pytest.raises(ValueError, match="not occupied"):
        train_forest([(occupancy, empty_voxel, labels)], _config())


def _bad_arrays(good, dtype_other):
    """(array, expected exception) pairs for one argument."""
    yield good.astype(dtype_other), TypeError
    yield good.tolist(), TypeError
    yield good[..., None], ValueError
    yield np.asfortranarray(good) if good.ndim > 1 and good.shape[0] > 1 else good[::2], ValueError
    yield good[:0], ValueError


def test_predict_border(box_scenes, model):
    occupancy, indices, _ = box_scenes[1][0]
    for bad, error in _bad_arrays(occupancy, np.int32):
        with pytest.raises(error):
            model.predict(bad, indices)
    for bad, error in _bad_arrays(indices, np.int64):
        with pytest.raises(error):
            model.predict(occupancy, bad)
    with pytest.raises(ValueError):
        model.predict(occupancy, indices[:, :2].copy())
    with pytest.raises(ValueError, match="outside"):
        model.predict(occupancy, indices + np.int32(1000))
    strided = np.zeros((occupancy.shape[0], occupancy.shape[1], 2 * occupancy.shape[2]), np.uint8)[:, :, ::2]
    with pytest.raises(ValueError, match="contiguous"):
        model.predict(strided, indices)


def test_train_border(box_scenes):
    occupancy, indices, labels = box_scenes[0][0]
    cfg = _config(num_trees=1, max_depth=2, num_candidates=5)
    for k, good, other in ((0, occupancy, np.float32), (1, indices, np.int64), (2, labels, np.int32)):
        for bad, error in _bad_arrays(good, other):
            frame = [occupancy, indices, labels]
            frame[k] = bad
            with pytest.raises(error):
                train_forest([tuple(frame)], cfg)
    with pytest.raises(ValueError):
        train_forest([(occupancy, indices, labels[:-1].copy())], cfg)
    with pytest.raises(ValueError):
        train_forest([], cfg)
    with pytest.raises(TypeError):
        train_forest([occupancy], cfg)


@pytest.mark.slow
def test_body_like_scenes_are_learned():
    train = [_core.forest_body_scene(100 + i) for i in range(8)]
    test = [_core.forest_body_scene(900 + i) for i in range(2)]
    model = train_forest(train, ForestConfig(num_candidates=200, num_classes=12, seed=1))
    acc = np.mean([np.mean(model.predict(o, i)[1] == l) for o, i, l in test])
    assert acc >= 0.9
