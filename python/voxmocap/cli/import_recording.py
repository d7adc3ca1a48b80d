"""`voxmocap import RECORDING --out DATASET [--joints joints.csv] [--background RECORDING_OR_N]`:
a recording folder (from `voxmocap record`) becomes a dataset folder that train, evaluate and
view read. A damaged .oni is refused, naming it; --recover imports its whole frames."""

from __future__ import annotations

import argparse


def _background(value: str) -> str | int:
    return int(value) if value.isdigit() else value


def add_parser(sub) -> None:
    p = sub.add_parser("import", help="turn a recording folder into a dataset folder", description=__doc__)
    p.add_argument("recording", help="recording folder (recording.json, rig.json, one .oni a sensor)")
    p.add_argument("--out", required=True, help="dataset folder to write")
    p.add_argument("--joints", help="joints.csv (frame,timestamp_us,joint,x_m,y_m,z_m) of the take, frames "
                                    "numbered as the sequence's; without it the dataset has no joints.csv")
    p.add_argument("--background", type=_background, metavar="RECORDING_OR_N",
                   help="the empty room: a recording folder, or N for the take's first N frame sets (the "
                        "sequence then starts after them)")
    p.add_argument("--sequence", help="the sequence's name (default: the recording folder's name)")
    p.add_argument("--recover", action="store_true",
                   help="import the whole frames of a cut-off or damaged .oni instead of refusing it")
    p.add_argument("--overwrite", action="store_true", help="replace a dataset already at --out")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from voxmocap.capture.importing import import_recording

    result = import_recording(args.recording, args.out, joints=args.joints, background=args.background,
                              sequence=args.sequence, recover=args.recover, overwrite=args.overwrite)
    for m in result.messages:
        print(f"voxmocap import: {m}")
    print(f"dataset written: {result.dataset} (sequence {result.sequence}: {result.frames} frame sets, "
          f"{len(result.incomplete_frames)} missing a sensor; {result.background_frames} background frames; "
          + (f"{result.joints_rows} joint rows" + (f", {result.joints_rows_dropped} beyond the recording dropped"
                                                   if result.joints_rows_dropped else "")
             if args.joints else "no joints.csv") + ")")
    return 0
