"""The rerun viewer: a dataset logged to an .rrd, read back through rerun's own reader."""

import numpy as np
import pytest

pytest.importorskip("rerun")

from stand_in_dataset import FRAMES, write_any_model, write_stand_in_dataset  # noqa: E402

from voxmocap.viewer import read_recording, view_dataset  # noqa: E402
from voxmocap.viewer.drawing import BONES, ESTIMATE_RGB, TRUTH_RGB  # noqa: E402
from voxmocap.viewer.recording import parse_frames  # noqa: E402


@pytest.fixture(scope="module")
def stand_in_dataset(tmp_path_factory, rig3):
    return write_stand_in_dataset(tmp_path_factory.mktemp("viewer") / "ds", rig3)


@pytest.fixture(scope="module")
def model_file(tmp_path_factory):
    return write_any_model(tmp_path_factory.mktemp("model") / "m.vxf")


def test_a_saved_recording_holds_every_entity_with_its_counts(stand_in_dataset, model_file, tmp_path, rig3):
    rrd = tmp_path / "view.rrd"
    stats = view_dataset(stand_in_dataset, model_file, frames="0:3", save=rrd, point_stride=8,
                         picture=tmp_path / "frame.png")
    assert stats.frames == FRAMES and rrd.stat().st_size > 0
    # The picture of the first frame: the true skeleton's cyan and the estimate's yellow are drawn.
    from PIL import Image

    with Image.open(tmp_path / "frame.png") as image:
        pixels = np.asarray(image.convert("RGB")).reshape(-1, 3).astype(int)
    for rgb in (TRUTH_RGB, ESTIMATE_RGB):
        assert (np.abs(pixels - rgb).sum(axis=1) < 30).sum() > 50
    got = read_recording(rrd)
    sensors = [s.name for s in rig3.sensors]
    for name in sensors:
        pose, camera, depth = got[f"/world/sensors/{name}"], got[f"/world/sensors/{name}/camera"], got[f"/world/depth/{name}"]
        assert pose["static"] and camera["static"] and "Pinhole:image_from_camera" in camera["instances"]
        assert "Transform3D:translation" in pose["instances"]
        assert depth["rows"] == FRAMES and {"frame", "time"} <= depth["timelines"]
        # Every 8th pixel a row and a column at most.
        k = rig3.sensors[0].intrinsics
        assert 1000 < depth["instances"]["Points3D:positions"] <= FRAMES * (k.width // 8 + 1) * (k.height // 8 + 1)
    voxels = [e for e in got if e.startswith("/world/voxels/p")]
    skeletons = [e for e in got if e.startswith("/world/skeleton/p") and not e.endswith("/bones")]
    assert len(voxels) == 2 and len(skeletons) == 2           # two people
    for e in voxels:
        assert got[e]["rows"] == FRAMES
        assert got[e]["instances"]["Boxes3D:centers"] == got[e]["instances"]["Boxes3D:colors"] > 1000
    for e in skeletons:
        joints = got[e]["instances"]["Points3D:positions"]
        assert FRAMES <= joints <= FRAMES * 13
        assert got[e + "/bones"]["rows"] == FRAMES
    truth = got["/world/truth"]
    assert truth["rows"] == FRAMES and truth["instances"]["Points3D:positions"] == FRAMES * 13
    assert got["/world/truth/bones"]["instances"]["LineStrips3D:strips"] == FRAMES * len(BONES)


def test_without_a_model_the_voxels_are_carved_and_grey(stand_in_dataset, tmp_path):
    rrd = tmp_path / "plain.rrd"
    view_dataset(stand_in_dataset, None, frames="1:", save=rrd, point_stride=16)
    got = read_recording(rrd)
    assert not any(e.startswith("/world/skeleton") for e in got)
    assert got["/world/truth"]["rows"] == FRAMES - 1
    assert sum(1 for e in got if e.startswith("/world/voxels/p")) == 2


def test_frames_are_parsed_with_clear_errors():
    assert parse_frames(None, 5) == range(5)
    assert parse_frames("2:", 5) == range(2, 5)
    assert parse_frames(":3", 5) == range(0, 3)
    assert parse_frames("1:99", 5) == range(1, 5)
    for bad, message in (("3", "must be A:B"), ("a:b", "whole numbers"), ("4:2", "0 <= A < B"),
                         ("7:9", "has 5 frames")):
        with pytest.raises(ValueError, match=message):
            parse_frames(bad, 5)
