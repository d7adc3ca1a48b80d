"""`voxmocap simulate DATASET`: the synthetic studio writes a dataset folder."""

from __future__ import annotations

import argparse


def add_parser(sub) -> None:
    p = sub.add_parser("simulate", help="write a synthetic dataset (studio)")
    p.add_argument("out", help="dataset folder to write")
    p.add_argument("--config", help="JSON file of SimulateConfig fields")
    p.add_argument("--sequences", type=int)
    p.add_argument("--frames", type=int, help="frames per sequence")
    p.add_argument("--frame-stride", type=int, dest="frame_stride")
    p.add_argument("--sensors", type=int)
    p.add_argument("--rig", help="rig.json to use instead of a ring")
    p.add_argument("--random-rig", action="store_true",
                   help="place the --sensors Xtions as a lab might (uneven angles, 2.3-3.2 m, 0.6-2.6 m high; "
                        "drawn from --seed) instead of a ring")
    p.add_argument("--motions", nargs="+", help="BVH/DeepMimic files or folders, 'builtin' or 'random'")
    p.add_argument("--seed", type=int)
    p.add_argument("--workers", type=int)
    p.add_argument("--no-noise", action="store_true", help="switch the sensor model off")
    p.add_argument("--randomise-sensor", action="store_true",
                   help="draw the sensor model's parameters per sequence (domain randomisation)")
    p.add_argument("--mixed-poses", type=float, dest="mixed_pose_share", metavar="SHARE",
                   help="share of the motion sequences whose trunk, arms and head come from another clip")
    p.add_argument("--one-leg-poses", type=float, dest="one_leg_pose_share", metavar="SHARE",
                   help="share of the random poses that stand on one leg and raise the other (default 0.5)")
    p.add_argument("--bone-map", dest="bone_map",
                   help="JSON {landmark: joint name} for BVH skeletons the mapping cannot place "
                        "(keys: pelvis, neck, head, l_hip, l_knee, l_ankle, l_shoulder, l_elbow, l_wrist, "
                        "r_..., or anny's bone names)")
    p.add_argument("--calibration-target", dest="calibration_target",
                   help="a calibration session instead: a ball 'sphere:RADIUS_M' on a random path, sensors "
                        "off their nominal poses (rig_true.json holds the true ones)")
    p.add_argument("--overwrite", action="store_true")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from voxmocap.studio.simulate import SimulateConfig, simulate

    config = SimulateConfig.load(args.config) if args.config else SimulateConfig()
    for key in ("sequences", "frames", "sensors", "seed", "workers", "frame_stride", "calibration_target",
                "mixed_pose_share", "one_leg_pose_share"):
        value = getattr(args, key)
        if value is not None:
            setattr(config, key, value)
    if args.motions:
        config.motions = args.motions
    if args.rig:
        config.rig = args.rig
    if args.random_rig:
        config.random_rig = True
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
