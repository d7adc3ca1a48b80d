"""`voxmocap train-baseline DATASET... --out pixel.model`: the single-sensor pixel baseline."""

from __future__ import annotations

import argparse


def add_parser(sub) -> None:
    from voxmocap.evaluation.baseline import PixelConfig

    p = sub.add_parser("train-baseline", help="train the single-sensor depth-pixel baseline (Shotton et al.)")
    p.add_argument("datasets", nargs="+", help="dataset folders with per-pixel labels")
    p.add_argument("--out", required=True, help="model file to write")
    d = PixelConfig()
    p.add_argument("--trees", type=int, default=d.num_trees)
    p.add_argument("--depth", type=int, default=d.max_depth)
    p.add_argument("--candidates", type=int, default=d.num_candidates)
    p.add_argument("--pixels-per-image", type=int, default=d.pixels_per_image, dest="pixels_per_image")
    p.add_argument("--max-offset", type=float, default=d.max_offset_px_m, dest="max_offset_px_m",
                   help="largest offset component in pixel metres")
    p.add_argument("--frame-step", type=int, default=d.frame_step, dest="frame_step")
    p.add_argument("--facing-within", type=float, default=d.facing_within_deg, dest="facing_within_deg",
                   help="train only on views where the subject faces the sensor within this many degrees "
                        "(default 180: every view; Shotton et al. trained on frontal users)")
    p.add_argument("--seed", type=int, default=d.seed)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from voxmocap.evaluation.baseline import PixelConfig, train_pixel_forest
    from voxmocap.skeleton import JOINT_NAMES

    config = PixelConfig(num_trees=args.trees, max_depth=args.depth, num_candidates=args.candidates,
                         pixels_per_image=args.pixels_per_image, max_offset_px_m=args.max_offset_px_m,
                         frame_step=args.frame_step, seed=args.seed, facing_within_deg=args.facing_within_deg)
    model = train_pixel_forest(args.datasets, config, progress=not args.quiet,
                               provenance={"command": args.command_line})
    model.save(args.out)
    print(f"model written: {args.out} ({model}); joint offsets (m): "
          + ", ".join(f"{j} {v:+.3f}" for j, v in zip(JOINT_NAMES, model.joint_offsets_m)))
    return 0
