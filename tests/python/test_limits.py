"""Counts, sizes and thread numbers from Python are bounded before the engine multiplies or
allocates them: every case here crashed the interpreter (SIGSEGV), wrapped silently, or
decoded gigabytes before it was refused with a ValueError. Each runs in a subprocess so that
a regression shows as a failed test, not a dead test run."""

import json
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from voxmocap import _core

try:  # the layout of the Python reorganisation (issue 13), or the one before it
    from voxmocap.io.rig import rig_from_dict, ring_rig
except ImportError:
    from voxmocap.io.rig import rig_from_dict, ring_rig
RIG_MODULE = ring_rig.__module__


def _run(code: str) -> subprocess.CompletedProcess:
    """Runs code in a fresh interpreter (a crash is a negative return code, not ours)."""
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, timeout=120)


def _expect_value_error(code: str, match: str) -> None:
    body = textwrap.indent(textwrap.dedent(code), "    ")
    r = _run(f"import numpy as np\nfrom voxmocap import _core\ntry:\n{body}\nexcept ValueError as e:\n"
             f"    print('VALUE_ERROR', e)\nelse:\n    print('NO_ERROR')\n")
    assert r.returncode == 0, f"crashed ({r.returncode}): {r.stderr[-2000:]}"
    assert "VALUE_ERROR" in r.stdout and match in r.stdout, r.stdout + r.stderr[-2000:]


def test_grid_whose_voxel_count_overflows_is_refused():
    _expect_value_error("_core.GridSpec([0, 0, 0], [2**21, 2**21, 2**22], 0.01)", "grid.size_vox")


def test_carve_refuses_absurd_thread_counts():
    _expect_value_error(
        f"""
        import importlib
        rig = importlib.import_module("{RIG_MODULE}").ring_rig(num_sensors=2, seed=0)
        depths = [np.full((480, 640), 2000, np.uint16) for _ in rig.sensors]
        labels = [np.zeros((480, 640), np.uint8) for _ in rig.sensors]
        config = _core.CarveConfig()
        config.num_threads = 100000
        _core.carve(rig, depths, labels, 1, _core.GridSpec([-0.1, -0.1, 0.8], [20, 20, 20], 0.01), config)
        """, "carve.num_threads: must be in 0..256")


def test_forest_refuses_absurd_threads_and_references():
    setup = textwrap.dedent("""
        occupancy, indices, labels = _core.forest_box_scene(3)
        config = _core.ForestTrainConfig()
        config.num_trees, config.max_depth, config.num_candidates = 1, 6, 10
        config.subsample_fraction, config.num_classes, config.position_share = 0.1, 5, 0.5
        ref = (occupancy.shape[0] // 2, 0, 0)
        model = _core.train_forest([(occupancy, indices, labels, ref)], config, lambda p: None)
        assert model.uses_position
        """)
    _expect_value_error(setup + "model.predict(occupancy, indices, num_threads=100000, position_reference=ref)",
                        "num_threads: must be in 0..256")
    _expect_value_error(setup + "model.predict(occupancy, indices, position_reference=(2**31 - 5, 0, 0))",
                        "position reference")
    _expect_value_error(setup + "config.num_threads = 100000\n"
                        "_core.train_forest([(occupancy, indices, labels, ref)], config, lambda p: None)",
                        "num_threads: must be in 0..256")


def test_rig_integers_are_range_checked_not_wrapped():
    rig = json.loads(ring_rig(num_sensors=1, seed=0).to_json())
    wide = json.loads(json.dumps(rig))
    wide["sensors"][0]["width"] = 2**32 + 640
    with pytest.raises(ValueError, match="width: 4294967936 is out of range"):
        rig_from_dict(wide)
    late = json.loads(json.dumps(rig))
    late["sensors"][0]["time_offset_us"] = 2**64 - 1
    with pytest.raises(ValueError, match="time_offset_us: must be within"):
        rig_from_dict(late)
    for bad in ("..", "../x", "/tmp/x", "a/b"):
        named = json.loads(json.dumps(rig))
        named["sensors"][0]["name"] = bad
        with pytest.raises(ValueError, match=r"sensors\[0\]\.name"):
            rig_from_dict(named)


def _png_declaring(path, width, height, depth=16, colour=0):
    """A valid PNG of width x height zero pixels, its image stream built from one repeated
    deflate block (byte-aligned after a full flush), so that a 30000 x 30000 file (~1.8 MB)
    takes milliseconds to write."""
    import struct
    import zlib

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    ihdr = struct.pack(">IIBBBBB", width, height, depth, colour, 0, 0, 0)
    channels = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}[colour]
    row = 1 + width * channels * depth // 8  # filter byte, then the pixels (all zero)
    rows_a_block = max(1, min(height, 4_000_000 // row))
    while height % rows_a_block:
        rows_a_block -= 1
    packer = zlib.compressobj(9, zlib.DEFLATED, -15)
    block = packer.compress(bytes(row * rows_a_block)) + packer.flush(zlib.Z_FULL_FLUSH)
    total = row * height
    adler = ((total % 65521) << 16) | 1  # adler32 of `total` zero bytes
    idat = b"\x78\xda" + block * (height // rows_a_block) + packer.flush() + struct.pack(">I", adler)
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", idat) + chunk(b"IEND", b""))
    return path


def test_png_helper_writes_valid_images(tmp_path):
    path = _png_declaring(tmp_path / "zeros.png", 300, 200)
    image = _core.read_png16(str(path))
    assert image.shape == (200, 300) and not image.any()


def test_huge_png_is_refused_from_its_header(tmp_path):
    path = _png_declaring(tmp_path / "huge.png", 30000, 30000)
    assert path.stat().st_size < 4_000_000
    start = time.perf_counter()
    with pytest.raises(ValueError, match="declares 30000 x 30000") as info:
        _core.read_png16(str(path))
    assert str(path) in str(info.value)
    assert time.perf_counter() - start < 1.0


def test_png_of_the_wrong_size_depth_or_channels_names_the_file(tmp_path):
    small = tmp_path / "small.png"
    _core.write_png16(str(small), np.zeros((24, 32), np.uint16))
    with pytest.raises(ValueError, match="is 32 x 24, expected 640 x 480"):
        _core.read_png16(str(small), 640, 480)
    assert _core.read_png16(str(small), 32, 24).shape == (24, 32)
    with pytest.raises(ValueError, match="16 bits a pixel, expected a 8-bit label"):
        _core.read_png8(str(small))
    rgb = _png_declaring(tmp_path / "rgb.png", 8, 8, depth=8, colour=2)
    with pytest.raises(ValueError, match="rgb.png.*colour type 2"):
        _core.read_png8(str(rgb))
