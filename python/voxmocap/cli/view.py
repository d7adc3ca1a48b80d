"""`voxmocap view DATASET [--model M] [--frames A:B] [--save FILE.rrd]`: a dataset in the
rerun viewer: each sensor's depth as a point cloud in the world and its frustum, the carved
voxels coloured by predicted part, the estimated skeletons and the true one."""

from __future__ import annotations

import argparse


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("view", help="show a dataset (and a model's voxels and skeletons) in rerun",
                              description=__doc__)
    p.add_argument("dataset")
    p.add_argument("--model", help="a model file: voxels by predicted part and the estimated skeletons")
    p.add_argument("--sequence", help="the sequence to show (default: the first)")
    p.add_argument("--frames", help="frames A:B of the sequence (B excluded; either may be left out)")
    p.add_argument("--save", help="write a .rrd recording instead of opening the viewer")
    p.add_argument("--png", help="also draw the first of the frames as a PNG (matplotlib)")
    p.add_argument("--point-stride", type=int, default=4, help="every k-th depth pixel a row and a column")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from voxmocap.viewer import view_dataset

    stats = view_dataset(args.dataset, args.model, frames=args.frames, sequence=args.sequence, save=args.save,
                         point_stride=args.point_stride, picture=args.png, progress=not args.quiet)
    if args.save:
        print(f"recording written: {args.save} ({stats.frames} frames, {len(stats.entities)} entities)")
    if args.png:
        print(f"picture written: {args.png}")
    return 0
