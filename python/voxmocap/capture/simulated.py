"""A dataset folder played into .oni files through the simulated Xtion driver (the
counterpart of `voxmocap import`): the driver's devices play the dataset, and the sensor
layer records them as it records real sensors (one .oni a sensor, written by its own
writer: cpp/voxmocap/capture/oni_writer.h), all sensors in one pass."""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
import time
from pathlib import Path

from voxmocap import _core
from voxmocap.capture.recorder import RecordResult, record_source
from voxmocap.capture.sources import require_capture
from voxmocap.io.dataset import Dataset
from voxmocap.io.files import write_json_atomic

CONFIG_VARIABLE = "VOXMOCAP_SIMXTION_CONFIG"
URI_PREFIX = "simxtion://"
BACKGROUND = "background"  # the pseudo-sequence of a dataset's empty-room frames


@contextlib.contextmanager
def simulated_devices(dataset: str | Path, sequence: str = "", *, sensors: list[str] | None = None,
                      pacing: str = "manual", loop: bool = False, faults: dict | None = None):
    """Within the block, OpenNI2 (initialised anew: no source may be open) sees the simulated
    devices playing `sequence` of `dataset`; the configuration is a temporary file."""
    config = {"dataset": str(Path(dataset).resolve()), "pacing": pacing, "loop": loop, "faults": faults or {}}
    if sequence:
        config["sequence"] = sequence
    if sensors is not None:
        config["sensors"] = list(sensors)
    previous = os.environ.get(CONFIG_VARIABLE)
    with tempfile.TemporaryDirectory(prefix="voxmocap-simxtion-") as tmp:
        path = Path(tmp) / "simxtion.json"
        path.write_text(json.dumps(config))
        os.environ[CONFIG_VARIABLE] = str(path)
        try:
            yield path
        finally:
            if previous is None:
                os.environ.pop(CONFIG_VARIABLE, None)
            else:
                os.environ[CONFIG_VARIABLE] = previous


def bound_to_simulated(rig: _core.Rig) -> _core.Rig:
    """The rig with each sensor naming its simulated device by URI (simxtion://<name>)."""
    data = json.loads(rig.to_json())
    for sensor in data["sensors"]:
        sensor["device"] = URI_PREFIX + sensor["name"]
    return _core.Rig.from_json(json.dumps(data))


@contextlib.contextmanager
def _background_view(dataset: Dataset):
    """A dataset folder whose one sequence is `dataset`'s background frames (the driver plays
    sequences): links, not copies."""
    if dataset.num_background_frames < 1:
        raise ValueError(f"{dataset.path}: no background frames to play")
    with tempfile.TemporaryDirectory(prefix="voxmocap-background-") as tmp:
        view = Path(tmp)
        meta = dict(dataset.meta)
        meta["sequences"] = [{"name": BACKGROUND, "num_frames": dataset.num_background_frames}]
        shutil.copy(dataset.path / "rig.json", view / "rig.json")
        (view / BACKGROUND / "depth").mkdir(parents=True)
        for name in dataset.sensors:
            (view / BACKGROUND / "depth" / name).symlink_to((dataset.path / BACKGROUND / name).resolve())
        # Distinct times a frame (the frame period apart): without them every frame would
        # carry time 0, and all but the first would be duplicates to the synchroniser.
        period_us = round(1e6 / dataset.frame_rate_hz)
        rows = ["frame,sensor,timestamp_us"] + [f"{f},{name},{f * period_us}" for f in
                                                range(dataset.num_background_frames) for name in dataset.sensors]
        (view / BACKGROUND / "timestamps.csv").write_text("\n".join(rows) + "\n")
        (view / "dataset.json").write_text(json.dumps(meta))
        yield view


def record_dataset(dataset: str | Path, out: str | Path, *, sequence: str = "",
                   background: bool = False) -> RecordResult:
    """Plays `sequence` ('' = the first) of `dataset`, or with background=True its background
    frames, through the simulated driver into the recording folder `out`.
    The recording's rig.json is the dataset's."""
    require_capture()
    ds = Dataset(dataset)
    out = Path(out)
    if (out / "recording.json").exists():
        raise ValueError(f"{out}: a recording is already there")
    if not background and sequence and sequence not in ds.sequence_names:
        raise ValueError(f"{ds.path}: no sequence '{sequence}' (has {ds.sequence_names})")
    sequence = BACKGROUND if background else (sequence or ds.sequence_names[0])
    out.mkdir(parents=True, exist_ok=True)
    start = time.monotonic()
    with contextlib.ExitStack() as stack:
        folder = stack.enter_context(_background_view(ds)) if background else ds.path
        with simulated_devices(folder, sequence):
            # Paused: the writers are attached before the first frame is asked for.
            options = _core.SourceOptions(playback_speed=-1.0, paused=True)
            with _core.open_devices(bound_to_simulated(ds.rig), options) as source:
                result = record_source(source, out)
    # recording.json, not stop()'s summary: it holds the first frames' device times too.
    info = json.loads((out / "recording.json").read_text())
    ds.rig.save(str(out / "rig.json"))
    info.update({"frame_rate_hz": ds.frame_rate_hz, "played_from": {"dataset": str(ds.path), "sequence": sequence}})
    write_json_atomic(out / "recording.json", info)
    return RecordResult(out, info, result.frame_sets, time.monotonic() - start, "end", result.counters, result.events)
