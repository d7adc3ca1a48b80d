"""`voxmocap export SKELETONS --format bvh|c3d|csv|jsonl --out FILE`: a skeleton stream
(JSON Lines, from capture or `voxmocap evaluate --save-skeletons`) in the formats other
tools read."""

from __future__ import annotations

import argparse


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("export", help="write a skeleton stream (JSON Lines) as BVH, C3D, CSV or JSON Lines",
                              description=__doc__)
    p.add_argument("skeletons", help="JSON Lines file of frame sets")
    p.add_argument("--format", required=True, help="bvh, c3d, csv or jsonl")
    p.add_argument("--out", required=True, help="file to write")
    p.add_argument("--sequence", help="the sequence to write, when the stream holds several")
    p.add_argument("--person", type=int, help="BVH: the person to write (default: the one seen most); "
                                              "C3D: only this person")
    p.add_argument("--rate", type=float, dest="rate_hz",
                   help="BVH and C3D frame rate (default: from the median step between frame sets)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from voxmocap.export import export_stream

    result = export_stream(args.skeletons, args.format, args.out, sequence=args.sequence, person=args.person,
                           rate_hz=args.rate_hz)
    for m in result.messages:
        print(f"voxmocap export: {m}")
    d = result.details
    what = {"bvh": lambda: f"{d.num_frames} frames at {1 / d.frame_time_s:.2f} Hz of person {d.person_id}, "
                           f"rigid-fit residual median {d.fit_residual_mm.get('median', 0):.1f} mm, "
                           f"max {d.fit_residual_mm.get('max', 0):.1f} mm",
            "c3d": lambda: f"{d.num_frames} frames at {d.rate_hz:.2f} Hz, {len(d.labels)} points",
            "csv": lambda: f"{d} rows",
            "jsonl": lambda: f"{result.frames_read} frame sets read"}[result.format]()
    print(f"{result.format} written: {result.path} ({what})")
    return 0
