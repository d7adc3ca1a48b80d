"""The voxmocap command line: demo, simulate, train, evaluate."""

from __future__ import annotations

import argparse
import json
import logging
import shlex
import sys
from pathlib import Path


def _cmd_demo(args: argparse.Namespace) -> int:
    if args.solids:
        from voxmocap.demo import run_demo

        run_demo(num_sensors=args.sensors, seed=args.seed)
        return 0
    from voxmocap.main_demo import run_main_demo

    run_main_demo(Path(args.out), seed=args.seed, quick=args.quick, sensors=args.sensors)
    return 0


def _cmd_simulate(args: argparse.Namespace) -> int:
    from voxmocap.studio.simulate import SimulateConfig, simulate

    config = SimulateConfig.load(args.config) if args.config else SimulateConfig()
    for key in ("sequences", "frames", "sensors", "seed", "workers", "frame_stride"):
        value = getattr(args, key)
        if value is not None:
            setattr(config, key, value)
    if args.motions:
        config.motions = args.motions
    if args.rig:
        config.rig = args.rig
    if args.no_noise:
        config.noise = False
    if args.bone_map:
        from voxmocap.studio.skeleton_map import load_bone_map

        config.bone_map = load_bone_map(args.bone_map)
    if args.randomise_sensor:
        config.randomise_sensor = True
    path = simulate(config, args.out, progress=not args.quiet, overwrite=args.overwrite)
    print(f"dataset written: {path.parent}")
    return 0


# `voxmocap train`'s share of position tests when neither the flag nor --forest-config sets
# one (the raw ForestConfig keeps 0, the paper's feature alone, for frames without references).
TRAIN_POSITION_SHARE = 0.1


def _forest_config(args: argparse.Namespace):
    from voxmocap.forest import ForestConfig

    given = json.loads(Path(args.forest_config).read_text()) if args.forest_config else {}
    config = ForestConfig.from_json(json.dumps(given))
    if "position_share" not in given:
        config.position_share = TRAIN_POSITION_SHARE
    for key in ("num_trees", "max_depth", "num_candidates", "seed", "subsample_fraction", "min_samples_leaf",
                "position_share"):
        value = getattr(args, key, None)
        if value is not None:
            setattr(config, key, value)
    if getattr(args, "test_family", None):
        config.test_family = args.test_family
    return config


def _cmd_train(args: argparse.Namespace) -> int:
    from voxmocap.training import cross_validate, label_frames, train_on_frames
    from voxmocap.dataset import Dataset

    config = _forest_config(args)
    frames = []
    sources = []
    for path in args.datasets:
        ds = Dataset(path)
        frames += label_frames(ds, frame_step=args.frame_step, progress=not args.quiet)
        sources.append({"dataset": str(Path(path).resolve()), "sequences": ds.sequence_names})
    if args.folds > 1:
        cv = cross_validate(frames, config, folds=args.folds, progress=not args.quiet, mirror=args.mirror)
        print(json.dumps(cv, indent=2))
    provenance = {"datasets": sources, "frame_step": args.frame_step, "frames": len(frames),
                  "command": "voxmocap " + shlex.join(sys.argv[1:])}
    model = train_on_frames(frames, config, provenance, progress=not args.quiet, mirror=args.mirror)
    model.save(args.out)
    print(f"model written: {args.out} ({model})")
    return 0


def _cmd_evaluate(args: argparse.Namespace) -> int:
    from voxmocap import _core
    from voxmocap.dataset import Dataset
    from voxmocap.evaluate import evaluate_fused
    from voxmocap.forest import load_forest
    from voxmocap.report import write_report

    model = load_forest(args.model)
    ds = Dataset(args.dataset)
    from voxmocap.joint_offsets import limb_pairs_of_model

    limb_pairs = limb_pairs_of_model(model)  # the repairs its offsets were fitted after
    limb_pairs.enabled = not args.no_limb_pairs
    evaluation = evaluate_fused(model, ds, frame_step=args.frame_step, progress=not args.quiet, limb_pairs=limb_pairs)
    results = {"fused": evaluation.summary(),
               "context": {"model": str(args.model), "dataset": str(args.dataset), "frame step": args.frame_step,
                           "limb pairs repaired": limb_pairs.enabled}}
    if args.baseline:
        from voxmocap.baseline import add_baseline_to_results, load_pixel_model

        pixel = load_pixel_model(args.baseline)
        pixel.limb_pairs = limb_pairs
        add_baseline_to_results(results, pixel, ds, evaluation, frame_step=args.frame_step, progress=not args.quiet)
    index = write_report(args.report, results, command="voxmocap " + shlex.join(sys.argv[1:]))
    print_summary(results)
    print(f"report: {index}")
    return 0


def print_summary(results: dict, out=print) -> None:
    from voxmocap.skeleton import JOINT_NAMES

    fused = results["fused"]["overall"]
    out(f"mAP at 10 cm (fused voxels): {fused['map_10cm']:.3f} over {fused['frames']} frames")
    out(f"{'joint':<12} {'AP@10cm':>8} {'MPJPE mm':>9}")
    for j in JOINT_NAMES:
        ap, err = fused["ap_10cm"][j], fused["mpjpe_mm"][j]
        out(f"{j:<12} {ap if ap is not None else float('nan'):8.3f} {err if err is not None else float('nan'):9.0f}")
    for o, s in results["fused"]["by_orientation"].items():
        out(f"  {o:<7} mAP {s['map_10cm']:.3f} ({s['frames']} frames)")
    out("median ms per frame set: " + ", ".join(f"{k} {v:.1f}" for k, v in results["fused"]["timings_ms_median"].items()))


def _cmd_version(args: argparse.Namespace) -> int:
    import voxmocap

    print(voxmocap.__version__)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="voxmocap", description=__doc__)
    parser.add_argument("--verbose", action="store_true", help="log each stage (training levels, ...)")
    sub = parser.add_subparsers(dest="command", required=True)

    demo = sub.add_parser("demo", help="simulate, train and evaluate on built-in defaults (the main job)")
    demo.add_argument("--out", default="voxmocap-demo", help="folder for the datasets, model and report")
    demo.add_argument("--seed", type=int, default=0)
    demo.add_argument("--sensors", type=int, default=3)
    demo.add_argument("--quick", action="store_true", help="a small run (about a minute) to check the set-up")
    demo.add_argument("--solids", action="store_true", help="only the carving demo on analytic solids")
    demo.set_defaults(func=_cmd_demo)

    sim = sub.add_parser("simulate", help="write a synthetic dataset (studio)")
    sim.add_argument("out", help="dataset folder to write")
    sim.add_argument("--config", help="JSON file of SimulateConfig fields")
    sim.add_argument("--sequences", type=int)
    sim.add_argument("--frames", type=int, help="frames per sequence")
    sim.add_argument("--frame-stride", type=int, dest="frame_stride")
    sim.add_argument("--sensors", type=int)
    sim.add_argument("--rig", help="rig.json to use instead of a ring")
    sim.add_argument("--motions", nargs="+", help="BVH/DeepMimic files or folders, 'builtin' or 'random'")
    sim.add_argument("--seed", type=int)
    sim.add_argument("--workers", type=int)
    sim.add_argument("--no-noise", action="store_true", help="switch the sensor model off")
    sim.add_argument("--randomise-sensor", action="store_true",
                     help="draw the sensor model's parameters per sequence (domain randomisation)")
    sim.add_argument("--bone-map", dest="bone_map",
                     help="JSON {landmark: joint name} for BVH skeletons the mapping cannot place "
                          "(keys: pelvis, neck, head, l_hip, l_knee, l_ankle, l_shoulder, l_elbow, l_wrist, "
                          "r_..., or anny's bone names)")
    sim.add_argument("--overwrite", action="store_true")
    sim.add_argument("--quiet", action="store_true")
    sim.set_defaults(func=_cmd_simulate)

    train = sub.add_parser("train", help="train the voxel forest on dataset folders")
    train.add_argument("datasets", nargs="+")
    train.add_argument("--out", default="model.vxf", help="model file to write")
    train.add_argument("--forest-config", help="JSON file of ForestConfig fields")
    train.add_argument("--trees", type=int, dest="num_trees")
    train.add_argument("--depth", type=int, dest="max_depth")
    train.add_argument("--candidates", type=int, dest="num_candidates")
    train.add_argument("--test-family", choices=["subset", "threshold"])
    train.add_argument("--subsample", type=float, dest="subsample_fraction",
                       help="share of each frame's voxels a tree trains on (paper: 0.15)")
    train.add_argument("--min-samples-leaf", type=int, dest="min_samples_leaf")
    train.add_argument("--position-share", type=float, dest="position_share",
                       help="share of candidates that test the voxel's place in the person's frame "
                            f"(default {TRAIN_POSITION_SHARE}; 0 = the paper's occupancy feature alone)")
    train.add_argument("--mirror", action="store_true",
                       help="also train on every frame reflected left to right (twice the poses)")
    train.add_argument("--seed", type=int)
    train.add_argument("--frame-step", type=int, default=1, help="use every k-th frame")
    train.add_argument("--folds", type=int, default=1, help="k-fold cross-validation by sequence first")
    train.add_argument("--quiet", action="store_true")
    train.set_defaults(func=_cmd_train)

    ev = sub.add_parser("evaluate", help="evaluate a model on a dataset folder and write a report")
    ev.add_argument("model")
    ev.add_argument("dataset")
    ev.add_argument("--report", default="report", help="report folder")
    ev.add_argument("--frame-step", type=int, default=1)
    ev.add_argument("--baseline", help="a single-sensor pixel model to compare against")
    ev.add_argument("--no-limb-pairs", action="store_true",
                    help="leave the limb joints as mean shift found them (to measure the repairs: collapsed "
                         "knee and foot pairs, arm joints out of reach)")
    ev.add_argument("--quiet", action="store_true")
    ev.set_defaults(func=_cmd_evaluate)

    from voxmocap.baseline import add_train_baseline_parser

    add_train_baseline_parser(sub)

    version = sub.add_parser("version", help="print the version")
    version.set_defaults(func=_cmd_version)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING, format="%(name)s: %(message)s")
    try:
        return args.func(args)
    except (ValueError, RuntimeError, OSError) as e:
        print(f"voxmocap: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
