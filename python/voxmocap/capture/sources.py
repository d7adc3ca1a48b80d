"""Opening a source of synchronised frame sets from what a user types: "devices" (the
OpenNI2 devices a rig names), a recording folder (it holds recording.json) or a dataset
folder (it holds dataset.json); and the devices OpenNI2 sees."""

from __future__ import annotations

from pathlib import Path

from voxmocap import _core

DEVICES = "devices"


def require_capture() -> None:
    """RuntimeError unless the engine was built with OpenNI2."""
    if not hasattr(_core, "open_devices"):
        raise RuntimeError("voxmocap._core was built without OpenNI2: the sensor layer is not available")


def source_kind(spec: str | Path) -> str:
    """"devices", "recording" or "dataset"; ValueError naming the path for anything else."""
    if str(spec) == DEVICES:
        return DEVICES
    path = Path(spec)
    if not path.exists():
        raise ValueError(f"{path}: no such folder (expected '{DEVICES}', a recording folder or a dataset folder)")
    if not path.is_dir():
        raise ValueError(f"{path}: not a folder (expected '{DEVICES}', a recording folder or a dataset folder)")
    is_recording, is_dataset = (path / "recording.json").is_file(), (path / "dataset.json").is_file()
    if is_recording and is_dataset:
        raise ValueError(f"{path}: holds both recording.json and dataset.json; which one is meant is not clear")
    if is_recording:
        return "recording"
    if is_dataset:
        return "dataset"
    raise ValueError(f"{path}: neither a recording folder (no recording.json) nor a dataset folder "
                     f"(no dataset.json)")


def open_source(spec: str | Path, *, rig: _core.Rig | str | Path | None = None, sequence: str = "",
                options: _core.SourceOptions | None = None) -> _core.CaptureSource:
    """The source `spec` names. Devices need the rig (a Rig or a rig.json path); a dataset
    plays `sequence` ('' = its first). Device and file failures are RuntimeError."""
    require_capture()
    kind = source_kind(spec)
    if kind == DEVICES:
        if rig is None:
            raise ValueError("opening devices needs a rig (rig.json) naming the sensors")
        if not isinstance(rig, _core.Rig):
            from voxmocap.io.rig import load_rig

            rig = load_rig(rig)
        return _core.open_devices(rig, options)
    if rig is not None:
        raise ValueError(f"{spec}: a {kind} folder brings its own rig.json; no rig is taken")
    if kind == "recording":
        return _core.open_recording(str(spec), options)
    return _core.open_dataset_source(str(spec), sequence, options)


def list_devices() -> list[_core.CaptureDevice]:
    """Every device OpenNI2 sees, in enumeration order (URI, vendor, name, serial)."""
    require_capture()
    return list(_core.list_capture_devices())


def describe_bindings(source: _core.CaptureSource) -> list[str]:
    """One line a rig sensor: which device or file feeds it, and how it was chosen."""
    lines = []
    for b in source.bindings():
        serial = f" (serial {b['serial']})" if b["serial"] else ""
        lines.append(f"{b['sensor']} <- {b['uri']}{serial} by {b['how']}")
    return lines
