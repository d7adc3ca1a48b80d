"""voxmocap simulate: a dataset every later stage can read, the same bytes for the same seed."""

import hashlib

import numpy as np
import pytest

pytest.importorskip("anny")

from voxmocap.io.dataset import Dataset  # noqa: E402
from voxmocap.studio.simulate import SimulateConfig, simulate  # noqa: E402


def digest(folder):
    h = hashlib.sha256()
    for path in sorted(p for p in folder.rglob("*") if p.is_file()):
        h.update(str(path.relative_to(folder)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def config(**kw):
    base = dict(sequences=2, frames=3, frame_stride=2, random_pose_share=0.5, background_frames=2, seed=5, workers=1)
    base.update(kw)
    return SimulateConfig(**base)


@pytest.mark.slow
def test_same_seed_same_bytes_whatever_the_workers(tmp_path):
    simulate(config(workers=1), tmp_path / "a", progress=False)
    simulate(config(workers=2), tmp_path / "b", progress=False)
    simulate(config(seed=6), tmp_path / "c", progress=False)
    # dataset.json records the worker count it was asked for; everything else must match.
    a = {p.relative_to(tmp_path / "a"): p.read_bytes() for p in (tmp_path / "a").rglob("*.png")}
    b = {p.relative_to(tmp_path / "b"): p.read_bytes() for p in (tmp_path / "b").rglob("*.png")}
    assert a.keys() == b.keys() and len(a) > 0
    assert all(a[k] == b[k] for k in a)
    for name in ("joints.csv", "timestamps.csv"):
        for seq in ("seq0000", "seq0001"):
            assert (tmp_path / "a" / seq / name).read_bytes() == (tmp_path / "b" / seq / name).read_bytes()
    assert digest(tmp_path / "a" / "seq0000") != digest(tmp_path / "c" / "seq0000")


@pytest.mark.slow
def test_simulated_dataset_reads_back_with_labels_and_joints(tmp_path):
    simulate(config(), tmp_path / "ds", progress=False)
    ds = Dataset(tmp_path / "ds")
    assert ds.sensors == ["xtion1", "xtion2", "xtion3"]
    seq = ds.sequence("seq0000")
    depth, labels = seq.depth(1), seq.labels(1)
    assert all(d.dtype == np.uint16 for d in depth)
    # Labels only where the sensor reads, and the body is seen by every sensor.
    for d, lab in zip(depth, labels):
        assert not lab[d == 0].any()
        assert (lab > 0).sum() > 2000
    assert np.isfinite(seq.joints_m).all()
    # The truth lies on the body: the head is the highest joint, the feet near the floor.
    head, feet = seq.joints_m[:, 0, 2], seq.joints_m[:, [9, 12], 2]
    assert np.all(head > feet.max(axis=1))
    assert len(ds.backgrounds()) == 3


def test_config_is_checked():
    with pytest.raises(ValueError, match="unknown keys"):
        SimulateConfig.from_dict({"sequencez": 3})
    with pytest.raises(ValueError, match="background_frames"):
        config(background_frames=0).validate()


@pytest.mark.slow
def test_the_command_prints_no_library_chatter(tmp_path):
    """Warp (under anny) announces itself in every worker process and times each kernel
    module it loads; that goes to the log, shown with --verbose, not between the lines."""
    import os
    import subprocess
    import sys

    import voxmocap

    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(os.path.dirname(os.path.dirname(voxmocap.__file__))),
                                                       os.environ.get("PYTHONPATH", "")]))
    run = subprocess.run([sys.executable, "-m", "voxmocap", "simulate", str(tmp_path / "d"), "--sequences", "2",
                          "--frames", "2", "--workers", "2"], capture_output=True, text=True, env=env, timeout=600)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip().splitlines() == [f"dataset written: {tmp_path / 'd'}"]
    assert "Warp" not in run.stderr and "Module" not in run.stderr, run.stderr
