"""`voxmocap record --rig rig.json --out DIR [--seconds N]`: the devices a rig names recorded
into DIR, one .oni a sensor (OpenNI2's own format) with rig.json and recording.json. Ctrl-C
or SIGTERM stops it with every file closed. `--play-dataset DATASET` records a dataset folder
instead, played by the simulated Xtion driver (the reverse of `voxmocap import`)."""

from __future__ import annotations

import argparse
import sys


def add_parser(sub) -> None:
    p = sub.add_parser("record", help="record the rig's devices (or a dataset, simulated) into .oni files",
                       description=__doc__)
    p.add_argument("--rig", help="rig.json; a sensor's `device` (serial or URI) picks its device, the others "
                                 "take the rest in enumeration order")
    p.add_argument("--out", required=True, help="recording folder to create")
    p.add_argument("--seconds", type=float, help="stop after this long (default: until Ctrl-C, SIGTERM or the "
                                                 "devices end)")
    p.add_argument("--play-dataset", metavar="DATASET",
                   help="record this dataset folder through the simulated Xtion driver")
    p.add_argument("--sequence", default="", help="with --play-dataset: the sequence (default: the first)")
    p.add_argument("--background", action="store_true",
                   help="with --play-dataset: record the dataset's background frames instead of a sequence")
    p.set_defaults(func=run)


def _print_result(result, bindings: list[str]) -> None:
    for line in bindings:
        print(f"  {line}")
    print(f"recorded {result.frame_sets} frame sets in {result.seconds:.1f} s into {result.folder} "
          f"(stopped by {result.stopped_by})")
    for name, frames in result.frames.items():
        print(f"  {name}: {frames} frames")


def run(args: argparse.Namespace) -> int:
    if args.play_dataset:
        from voxmocap.capture.simulated import record_dataset

        if args.rig or args.seconds is not None:
            raise ValueError("--play-dataset records the dataset's own rig, to its end: no --rig or --seconds")
        result = record_dataset(args.play_dataset, args.out, sequence=args.sequence, background=args.background)
        _print_result(result, [f"{s['name']} <- {s['uri']}" for s in result.info["sensors"]])
        return 0
    if not args.rig:
        raise ValueError("record needs --rig rig.json (or --play-dataset DATASET)")
    if args.sequence or args.background:
        raise ValueError("--sequence and --background go with --play-dataset")
    if args.seconds is not None and not args.seconds > 0:
        raise ValueError(f"--seconds must be > 0, got {args.seconds}")
    import threading

    from voxmocap import _core
    from voxmocap.capture.recorder import record_source, stop_on_signals
    from voxmocap.capture.sources import describe_bindings, open_source

    stop = threading.Event()
    # Devices keep their own pace (NaN leaves a device's playback speed as it is): a recording
    # of a rig is of its frame rate. The default, one frame a read, would make a simulated
    # or played device send as fast as the recorder reads.
    live = _core.SourceOptions(playback_speed=float("nan"))
    with stop_on_signals(stop), open_source("devices", rig=args.rig, options=live) as source:
        bindings = describe_bindings(source)
        print("recording (Ctrl-C stops):", flush=True)
        for line in bindings:
            print(f"  {line}", flush=True)
        result = record_source(source, args.out, seconds=args.seconds, stop=stop)
    _print_result(result, [])
    lost = [e for e in result.events if e["kind"] == "lost"]
    for e in lost:
        print(f"  sensor {e['sensor']} was lost at {e['time_us'] / 1e6:.1f} s: {e['detail']}", file=sys.stderr)
    return 0
