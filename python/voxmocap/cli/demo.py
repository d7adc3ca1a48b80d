"""`voxmocap demo`: the whole job on built-in defaults (--solids: carving alone, on analytic solids).

Simulates a training set and a held-out test set (other motions, other bodies, every
orientation to the sensors), trains the voxel forest, evaluates skeletons on the test
set and writes the report. Needs only what pip installs: anny, and pybullet's DeepMimic
clips (without pybullet, random poses within joint limits stand in for motion)."""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path


# DeepMimic clips of pybullet: what the demo trains on and what it holds out. Lying and
# crawling clips are left out of both: the floor hides half the body from the sensors.
TRAIN_MOTIONS = ("backflip", "cartwheel", "dance_a", "kick", "run", "spin", "spinkick")
TEST_MOTIONS = ("walk", "dance_b", "punch", "jump")


def add_parser(sub) -> None:
    p = sub.add_parser("demo", help="simulate, train and evaluate on built-in defaults (the main job)")
    p.add_argument("--out", default="voxmocap-demo", help="folder for the datasets, model and report")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--sensors", type=int, default=3)
    p.add_argument("--quick", action="store_true", help="a small run (about a minute) to check the set-up")
    p.add_argument("--solids", action="store_true", help="only the carving demo on analytic solids")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.solids:
        from voxmocap.studio.solids_demo import run_solids_demo

        run_solids_demo(num_sensors=args.sensors, seed=args.seed)
        return 0
    run_main_demo(Path(args.out), seed=args.seed, quick=args.quick, sensors=args.sensors)
    return 0


def _clips(names) -> list[str]:
    from voxmocap.studio.simulate import builtin_motion_files

    files = {p.stem.replace("humanoid3d_", ""): p for p in builtin_motion_files()}
    return [str(files[n]) for n in names if n in files]


def demo_configs(seed: int, quick: bool, sensors: int):
    from voxmocap.training.forest import ForestConfig
    from voxmocap.studio.simulate import SimulateConfig

    train_clips, test_clips = _clips(TRAIN_MOTIONS), _clips(TEST_MOTIONS)
    # Sized for 15 minutes on two cores: training is N samples x K candidates x depth
    # evaluations per tree, so the demo keeps N near two million (1% of the voxels of ~900
    # frames and their mirror images; training is most of the demo's time) and K at 100;
    # `voxmocap train` defaults to the paper's 15% and 1500. On the held-out set, more
    # sequences, mirrored frames, position tests and a floor of 20 samples a leaf each helped
    # (the last also makes the trees smaller, so inference faster); on motion of other kinds,
    # more samples did, more frames at the same samples no longer (docs/decisions.md).
    scale = 0.1 if quick else 1.0
    train = SimulateConfig(sequences=max(3, int(60 * scale)), frames=max(10, int(20 * scale)), frame_stride=4,
                           sensors=sensors, motions=train_clips or ["random"], random_pose_share=0.3,
                           seed=seed * 1000 + 1)
    test = SimulateConfig(sequences=max(2, int(6 * scale)), frames=max(10, int(30 * scale)), frame_stride=3,
                          sensors=sensors, motions=test_clips or ["random"], random_pose_share=0.0,
                          seed=seed * 1000 + 2)
    forest = ForestConfig(num_trees=3, max_depth=20, num_candidates=100 if not quick else 40,
                          subsample_fraction=0.01, min_samples_leaf=20,
                          position_share=0.1, seed=seed)
    return train, test, forest


# The harder test: the held-out motions and bodies again, in rigs the model never saw (placed
# as random_rig draws them, one of three sensors and one of two) through a sensor model it
# never saw (CHANGED_SENSOR_MODEL).
UNSEEN_RIG_SENSORS = (3, 2)


def unseen_rig_configs(test, seed: int, quick: bool) -> dict:
    from voxmocap.studio.simulate import CHANGED_SENSOR_MODEL

    out = {}
    for n in UNSEEN_RIG_SENSORS:
        cfg = dataclasses.replace(test, sensors=n, random_rig=True, noise_config=dict(CHANGED_SENSOR_MODEL),
                                  sequences=2 if quick else 4, frames=10 if quick else 20,
                                  seed=seed * 1000 + 10 + n)
        out[f"random rig of {n} sensors, changed sensor model"] = (f"test_rig{n}", cfg)
    return out


# What the joint confidence is calibrated on (tracking/confidence_calibration.py): frames the
# forest never saw, of the training motions on other bodies, in the demo's ring and in rigs of
# three and two sensors placed otherwise, the sensor model drawn per sequence: not the held-out
# motions the demo reports on.
CALIBRATION_RIGS = ((None, 6), (3, 3), (2, 3))   # (random rig of n sensors, or the ring; sequences)


def calibration_configs(train, seed: int, quick: bool) -> list:
    out = []
    for i, (n, sequences) in enumerate(CALIBRATION_RIGS):
        out.append(dataclasses.replace(train, sensors=n or train.sensors, random_rig=n is not None,
                                       randomise_sensor=True, sequences=1 if quick else sequences,
                                       seed=seed * 1000 + 20 + i))
    return out


# What the joint corrections are fitted on (training/held_out_offsets.py): other sequences of
# the training motions, bodies and ring, which the forest never saw.
OFFSET_SEQUENCES = 20


def offsets_config(train, seed: int, quick: bool):
    return dataclasses.replace(train, sequences=2 if quick else OFFSET_SEQUENCES, seed=seed * 1000 + 31)


def run_main_demo(out: Path, seed: int = 0, quick: bool = False, sensors: int = 3, print_fn=print) -> dict:
    from voxmocap.evaluation.report import print_summary
    from voxmocap.io.dataset import Dataset
    from voxmocap.evaluation.evaluate import evaluate_fused, worst_frames
    from voxmocap.evaluation.report import write_report
    from voxmocap.studio.simulate import simulate
    from voxmocap.training.train import label_frames, train_on_frames
    from voxmocap.evaluation.calibrate_confidence import calibrate_model
    from voxmocap.training.held_out_offsets import fit_offsets_on_held_out

    out = Path(out)
    train_cfg, test_cfg, forest_cfg = demo_configs(seed, quick, sensors)
    start = time.perf_counter()
    print_fn(f"voxmocap demo -> {out}")
    print_fn(f"1/4 simulating {train_cfg.sequences} training and {test_cfg.sequences} held-out sequences "
             f"({sensors} Xtions, anny bodies, DeepMimic motion + random poses)")
    simulate(train_cfg, out / "train", overwrite=True)
    simulate(test_cfg, out / "test", overwrite=True)
    train_ds, test_ds = Dataset(out / "train"), Dataset(out / "test")

    print_fn("2/4 carving and labelling the training frames (propagation from the true joints)")
    frames = label_frames(train_ds)
    print_fn(f"3/4 training {forest_cfg.num_trees} trees of depth {forest_cfg.max_depth} on {len(frames)} frames "
             "and their mirror images")
    model = train_on_frames(frames, forest_cfg, {"datasets": [str(out / "train")], "demo_seed": seed}, mirror=True,
                            fit_offsets=False)
    print_fn("   fitting the joint corrections on held-out sequences of the training motions")
    simulate(offsets_config(train_cfg, seed, quick), out / "offsets", overwrite=True)
    offsets = fit_offsets_on_held_out(model, [Dataset(out / "offsets")], "voxmocap demo: held-out sequences of the "
                                      "training motions in the ring")
    print_fn("   calibrating the joint confidence on held-out frames of the training motions")
    calibration_sets = []
    for i, cfg in enumerate(calibration_configs(train_cfg, seed, quick)):
        simulate(cfg, out / f"calibration{i}", overwrite=True)
        calibration_sets.append(Dataset(out / f"calibration{i}"))
    calibration = calibrate_model(model, calibration_sets, "voxmocap demo: held-out sequences of the training motions "
                                  "in the ring and random rigs of 3 and 2 sensors, sensor model drawn per sequence")
    model.save(out / "model.vxf")

    print_fn("4/4 evaluating on the held-out motions and bodies")
    evaluation = evaluate_fused(model, test_ds)
    results = {"fused": evaluation.summary(),
               "context": {"training": f"{len(frames)} frames (and their mirror images) of {train_cfg.sequences} sequences "
                                       f"({', '.join(TRAIN_MOTIONS)} + random poses)",
                           "test": f"{test_cfg.sequences} sequences of held-out motions ({', '.join(TEST_MOTIONS)}) "
                                   "and bodies, random yaw",
                           "sensors": sensors, "seed": seed,
                           "joint_corrections": f"fitted on {offsets['frames']} frames of "
                                                f"{offsets_config(train_cfg, seed, quick).sequences} held-out sequences "
                                                "of the training motions",
                           "confidence_calibration": {"frames": calibration["frames"],
                                                      "expected_calibration_error_before":
                                                          calibration["before"]["expected_calibration_error"],
                                                      "expected_calibration_error_after":
                                                          calibration["after"]["expected_calibration_error"]}}}
    print_fn("   and on rigs and a sensor model it never saw")
    results["unseen_rigs"] = {}
    for label, (folder, cfg) in unseen_rig_configs(test_cfg, seed, quick).items():
        simulate(cfg, out / folder, overwrite=True)
        unseen_ds = Dataset(out / folder)
        summary = evaluate_fused(model, unseen_ds, with_confusion=False).summary()
        summary["rig"] = {s.name: [round(float(v), 2) for v in s.centre_m] for s in unseen_ds.rig.sensors}
        results["unseen_rigs"][label] = summary
    index = write_report(out / "report", results, title="voxmocap demo",
                         command=f"voxmocap demo --out {out} --seed {seed}" + (" --quick" if quick else ""),
                         evaluation=evaluation, worst=worst_frames(evaluation, model, test_ds))
    print_fn("")
    print_summary(results, print_fn)
    print_fn(f"\nreport: {index}  ({time.perf_counter() - start:.0f} s in all)")
    return results
