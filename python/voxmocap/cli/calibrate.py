"""`voxmocap calibrate DATASET --out rig.json [--target sphere:0.20] [--reference SENSOR] [--report DIR]`."""

from __future__ import annotations

import argparse
import json
import sys


def add_parser(subparsers) -> None:
    p = subparsers.add_parser(
        "calibrate", help="a rig.json from a ball of known radius waved through the volume (depth only)",
        description="Finds the ball in every sensor's frames, registers the sensors' tracks (poses and "
                    "time offsets) and takes the floor of the background frames as Z up.")
    p.add_argument("dataset", help="dataset folder of the calibration session (with background frames)")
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
    result = calibrate(args.dataset, radius, args.reference, sequences=args.sequence, out=args.out,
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
