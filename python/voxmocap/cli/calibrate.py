"""`voxmocap calibrate DATASET|RECORDING --out rig.json [--target sphere:0.20] [--reference SENSOR]
[--report DIR] [--background REC|N]`. A recording folder (.oni files, as `voxmocap record`
writes them) is imported into a temporary dataset first, with --background (a recording of
the empty room, or the take's first N frame sets) as its empty scene."""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
import tempfile
from pathlib import Path


def add_parser(subparsers) -> None:
    p = subparsers.add_parser(
        "calibrate", help="a rig.json from a ball of known radius waved through the volume (depth only)",
        description="Finds the ball in every sensor's frames, registers the sensors' tracks (poses and "
                    "time offsets) and takes the floor of the background frames as Z up.")
    p.add_argument("dataset", help="dataset folder of the calibration session (with background frames), or its "
                                   "recording folder (then --background)")
    p.add_argument("--background", help="for a recording: a recording folder of the empty room, or N (the take's "
                                        "first N frame sets, the room still empty)")
    p.add_argument("--out", required=True, help="rig.json to write (atomically)")
    p.add_argument("--target", default="sphere:0.20", help="the ball: sphere:RADIUS_M (default sphere:0.20)")
    p.add_argument("--reference", help="sensor whose view and clock the others are registered to (default: first)")
    p.add_argument("--report", help="folder for report.json and tracks_top.png")
    p.add_argument("--sequence", action="append", help="sequence(s) to use (default: all)")
    p.add_argument("--no-time-offsets", action="store_true", help="keep the rig's time offsets (synchronised sensors)")
    p.add_argument("--max-time-offset-ms", type=float, default=100.0, help="search range of the offsets (default 100)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from voxmocap.calibration import calibrate
    from voxmocap.studio.calibration_session import parse_target

    radius = parse_target(args.target)
    with contextlib.ExitStack() as stack:
        dataset = _as_dataset(args, stack)
        result = calibrate(dataset, radius, args.reference, sequences=args.sequence, out=args.out,
                           report_dir=args.report, estimate_time_offsets=not args.no_time_offsets,
                           max_time_offset_us=1e3 * args.max_time_offset_ms,
                           progress=not args.quiet)
    for s in result.report["sensors"]:
        print(f"{s['sensor']:>12}: {s['frames_used']:4d} frames used, residual {s['residual_rms_mm']:6.2f} mm rms, "
              f"time offset {s['time_offset_us']:+7d} us, height {s['camera_height_m']:.3f} m")
    for w in result.warnings:
        print(f"warning: {w}", file=sys.stderr)
    print(f"wrote {args.out}" + (f" and {args.report}/report.json" if args.report else ""))
    if args.verbose:
        print(json.dumps(result.report, indent=2))
    return 0


def _as_dataset(args: argparse.Namespace, stack: contextlib.ExitStack) -> str:
    """The dataset folder to calibrate: the one given, or the recording given imported into a
    temporary one (removed when `stack` closes)."""
    from voxmocap.capture.sources import source_kind

    kind = source_kind(Path(args.dataset))
    if kind != "recording":
        if args.background is not None:
            raise ValueError("--background is for a recording; a dataset folder has its own background frames")
        return args.dataset
    if args.background is None:
        raise ValueError(f"{args.dataset}: a recording needs --background (a recording of the empty room, or the "
                         "number of the take's first frame sets in which the room is empty)")
    from voxmocap.capture.importing import import_recording

    background = int(args.background) if args.background.isdigit() else args.background
    folder = Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="voxmocap-calibrate-"))) / "session"
    result = import_recording(args.dataset, folder, background=background, sequence="session")
    for message in result.messages:
        print(message, file=sys.stderr)
    if result.incomplete_frames:
        print(f"{len(result.incomplete_frames)} of {result.frames} frame sets miss a sensor", file=sys.stderr)
    return str(folder)
