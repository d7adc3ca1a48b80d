"""`voxmocap evaluate MODEL DATASET`: skeletons of a dataset scored against its true joints."""

from __future__ import annotations

import argparse


def add_parser(sub) -> None:
    p = sub.add_parser("evaluate", help="evaluate a model on a dataset folder and write a report")
    p.add_argument("model")
    p.add_argument("dataset")
    p.add_argument("--report", default="report", help="report folder")
    p.add_argument("--frame-step", type=int, default=1)
    p.add_argument("--baseline", help="a single-sensor pixel model to compare against")
    p.add_argument("--no-limb-pairs", action="store_true",
                   help="leave the limb joints as mean shift found them (to measure the repairs: collapsed "
                        "knee and foot pairs, arm joints out of reach)")
    p.add_argument("--save-skeletons", metavar="FILE",
                   help="also write every frame set's skeletons as JSON Lines (what `voxmocap export` reads)")
    p.add_argument("--worst-frames", type=int, default=4, help="frames of largest error drawn in the report (0 = none)")
    p.add_argument("--strict", action="store_true",
                   help="stop at the first frame that cannot be read (default: skip it, count it and list it)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from voxmocap.evaluation.evaluate import evaluate_fused, skeleton_frames, worst_frames
    from voxmocap.evaluation.report import print_summary, write_report
    from voxmocap.io.dataset import Dataset
    from voxmocap.io.model_file import load_forest
    from voxmocap.tracking.joint_corrections import limb_repair_of_model

    model = load_forest(args.model)
    ds = Dataset(args.dataset)
    limb_repair = limb_repair_of_model(model)  # the repairs its offsets were fitted after
    limb_repair.enabled = not args.no_limb_pairs
    evaluation = evaluate_fused(model, ds, frame_step=args.frame_step, progress=not args.quiet,
                                limb_repair=limb_repair, strict=args.strict)
    results = {"fused": evaluation.summary(),
               "context": {"model": str(args.model), "dataset": str(args.dataset), "frame step": args.frame_step,
                           "limb pairs repaired": limb_repair.enabled}}
    if args.baseline:
        from voxmocap.evaluation.baseline import add_baseline_to_results, load_pixel_model

        pixel = load_pixel_model(args.baseline)
        pixel.limb_repair = limb_repair
        add_baseline_to_results(results, pixel, ds, evaluation, frame_step=args.frame_step, progress=not args.quiet)
    if args.save_skeletons:
        from voxmocap.export import write_skeleton_stream

        count = write_skeleton_stream(args.save_skeletons, skeleton_frames(evaluation))
        print(f"skeletons: {args.save_skeletons} ({count} frame sets)")
    worst = worst_frames(evaluation, model, ds, args.worst_frames, limb_repair) if args.worst_frames > 0 else None
    index = write_report(args.report, results, command=args.command_line, evaluation=evaluation, worst=worst)
    print_summary(results)
    if evaluation.skipped:
        print(f"skipped {len(evaluation.skipped)} frames that could not be read (listed in the report)")
    print(f"report: {index}")
    return 0
