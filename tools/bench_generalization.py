"""Generalisation benchmark: skeletons on motion, rigs and sensors the model never saw.

Trains a forest on the studio's built-in material (the DeepMimic clips `voxmocap demo`
trains on, and random poses, in a ring of three sensors through the default sensor model),
or takes one (--model), then evaluates it on

- the studio's own held-out set: the demo's held-out DeepMimic clips, in the ring, through
  the training sensor model (what `voxmocap demo` reports);
- real motion capture of other kinds from ../shared/mocap (CMU walks and kicks, salsa,
  martial arts, MASS HumanIK clips), in the training ring through the training sensor model
  (motion alone changed), and in five rigs (a ring of 3, 3 at uneven heights and angles,
  4 ceiling-mounted looking down, 2 at 90 degrees, 2 facing each other) through a changed
  sensor model (more axial and lateral noise, more holes: CHANGED_SENSOR_MODEL);
- the unseen-motion frames of the training ring again, the same draw, through the changed
  sensor model and through one beyond every range domain randomisation draws from
  (BEYOND_SENSOR_MODEL): the sensor alone changed;

and reports mAP at 10 and 5 cm, MPJPE, per joint, by motion kind, by rig and by view (the
subject facing, side-on or with its back to the rig's first sensor) as JSON and markdown.

    python tools/bench_generalization.py --out bench-gen --quick     # ~15 min on one core
    python tools/bench_generalization.py --out bench-gen --model voxmocap-demo/model.vxf
    python tools/bench_generalization.py --out bench-gen             # the demo's training sizes

Every rig and sensor condition draws the same unseen sequences (--draw-per-condition: each
its own, as before 2026-12-24). Everything is seeded (--seed). --train-randomise-sensor trains with the sensor model drawn
per sequence (SimulateConfig.randomise_sensor) to measure domain randomisation;
--train-mixed-poses SHARE mixes upper and lower bodies across clips (mixed_pose_share).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

# The changed sensor model of the unseen conditions (studio/simulate.py says how it differs).
from voxmocap.studio.simulate import BEYOND_SENSOR_MODEL, CHANGED_SENSOR_MODEL


REPO = Path(__file__).resolve().parents[1]
DEFAULT_MOCAP = REPO.parent / "shared" / "mocap"
if not DEFAULT_MOCAP.is_dir():
    DEFAULT_MOCAP = Path("/work/shared/mocap")

# Unseen motion kinds: files under the mocap folder (those present are used).
UNSEEN_MOTIONS: dict[str, list[str]] = {
    "walk": ["cmu-daz/cmu_02_02.bvh", "cmu-daz/cmu_03_03.bvh", "mass/walk.bvh"],
    "kick": ["cmu-daz/cmu_10_03.bvh", "cmu-daz/cmu_11_01.bvh", "mass/kick.bvh"],
    "salsa": ["cmu-daz/salsa_01.bvh", "cmu-daz/salsa_05.bvh", "cmu-daz/salsa_10.bvh", "cmu-daz/salsa_17.bvh",
              "cmu-daz/salsa_22.bvh"],
    "martial": ["cmu-daz/martial_03.bvh", "cmu-daz/martial_05.bvh", "cmu-daz/martial_07.bvh"],
    "humanik_dance": ["mass/dance.bvh", "mass/pirouette.bvh", "mass/balance.bvh"],
}


# ----------------------------------------------------------------------------------------
# Rigs

def _rig(placements, name="xtion"):
    """A rig of Xtions from (eye, target) pairs (metres)."""
    from voxmocap import _core
    from voxmocap.io.rig import look_at

    k = _core.Intrinsics.xtion_default()
    return _core.Rig([_core.Sensor(f"{name}{i + 1}", k, look_at(np.asarray(e, float), np.asarray(t, float)))
                      for i, (e, t) in enumerate(placements)])


def _on_circle(angle_deg, radius_m, height_m, target=(0.0, 0.0, 0.9)):
    a = math.radians(angle_deg)
    return (radius_m * math.cos(a), radius_m * math.sin(a), height_m), target


def rigs(seed: int) -> dict:
    """The benchmark's rigs (ring3 is a ring like the training one, with its own jitter)."""
    from voxmocap.io.rig import ring_rig

    return {
        "ring3": ring_rig(3, radius_m=2.7, height_m=1.3, jitter_m=0.05, seed=seed + 101),
        "uneven3": _rig([_on_circle(-90, 2.5, 0.7), _on_circle(20, 2.9, 1.5), _on_circle(150, 2.6, 2.1)]),
        "ceiling4": _rig([_on_circle(a, 2.3, 2.6, (0.0, 0.0, 0.8)) for a in (-135, -45, 45, 135)]),
        "pair90": _rig([_on_circle(-90, 2.7, 1.3), _on_circle(0, 2.7, 1.3)]),
        "facing2": _rig([_on_circle(-90, 2.7, 1.3), _on_circle(90, 2.7, 1.3)]),
    }


# ----------------------------------------------------------------------------------------
# Figures

def figures(errors_m: np.ndarray) -> dict:
    """mAP at 10 and 5 cm, mean MPJPE (mm), and per joint, of (F, 13) joint errors."""
    from voxmocap.evaluation.metrics import average_precision, mean_average_precision, mpjpe_m
    from voxmocap.skeleton import JOINT_NAMES

    def clean(v):
        return None if v is None or not np.isfinite(v) else round(float(v), 4)
    if errors_m.shape[0] == 0:
        return {"frames": 0}
    mp = 1000 * mpjpe_m(errors_m)
    return {"frames": int(errors_m.shape[0]),
            "map_10cm": clean(mean_average_precision(errors_m, 0.10)),
            "map_5cm": clean(mean_average_precision(errors_m, 0.05)),
            "mpjpe_mm": clean(np.nanmean(mp)) if np.any(np.isfinite(mp)) else None,
            "ap_10cm": {j: clean(v) for j, v in zip(JOINT_NAMES, average_precision(errors_m, 0.10))},
            "ap_5cm": {j: clean(v) for j, v in zip(JOINT_NAMES, average_precision(errors_m, 0.05))},
            "mpjpe_mm_per_joint": {j: clean(v) for j, v in zip(JOINT_NAMES, mp)}}


@dataclass
class Block:
    """Evaluated frames of one test dataset."""

    condition: str      # studio / motion / rig_<name>
    rig: str
    sensor: str         # training / changed
    errors: np.ndarray  # (F, 13)
    kinds: list[str]    # motion kind per frame
    views: list[str]    # facing / side / back per frame
    confidence: np.ndarray | None = None  # (F, 13) the joints' confidences, 0 where not found


def _kind_of(motion_path: str | None, kinds_by_file: dict[str, str]) -> str:
    if not motion_path:
        return "random"
    name = Path(motion_path).name
    return kinds_by_file.get(name, Path(motion_path).stem.replace("humanoid3d_", "deepmimic_"))


def evaluate_dataset(model, path: Path, condition: str, rig: str, sensor: str, kinds_by_file: dict) -> Block:
    from voxmocap.evaluation.evaluate import evaluate_fused
    from voxmocap.io.dataset import Dataset
    from voxmocap.tracking.joint_corrections import limb_repair_of_model

    ds = Dataset(path)
    ev = evaluate_fused(model, ds, progress=False, limb_repair=limb_repair_of_model(model), with_confusion=False)
    motion_of = {s.name: s.info.provenance.get("motion_path") for s in ds.sequences()}
    kinds = [_kind_of(motion_of.get(r.sequence), kinds_by_file) for r in ev.records]
    views = list(ev.orientations()) if ev.records else []
    return Block(condition, rig, sensor, ev.errors(), kinds, views, ev.confidences() if ev.records else None)


def _pool(blocks: list[Block], keep=lambda b: True):
    sel = [b for b in blocks if keep(b)]
    if not sel:
        return np.zeros((0, 13)), [], []
    return (np.concatenate([b.errors for b in sel]), sum((b.kinds for b in sel), []),
            sum((b.views for b in sel), []))


def summarise(blocks: list[Block]) -> dict:
    out = {}
    studio = [b for b in blocks if b.condition == "studio"]
    if studio:
        out["studio_heldout"] = figures(_pool(studio)[0])
    motion = [b for b in blocks if b.condition == "motion"]
    if motion:
        out["unseen_motion_training_rig_and_sensor"] = figures(_pool(motion)[0])
    for condition, key in (("sensor", "unseen_motion_training_rig_changed_sensor"),
                           ("beyond", "unseen_motion_training_rig_sensor_beyond_ranges")):
        chosen = [b for b in blocks if b.condition == condition]
        if chosen:
            out[key] = figures(_pool(chosen)[0])
    unseen = [b for b in blocks if b.condition.startswith("rig_")]
    if unseen:
        err, kinds, views = _pool(unseen)
        out["unseen"] = figures(err)
        out["by_rig"] = {r: figures(_pool(unseen, lambda b, r=r: b.rig == r)[0])
                         for r in dict.fromkeys(b.rig for b in unseen)}
        out["by_motion"] = {k: figures(err[np.asarray(kinds) == k]) for k in sorted(set(kinds))}
        out["by_view"] = {v: figures(err[np.asarray(views) == v]) for v in ("facing", "side", "back")
                          if v in views}
        three = [b for b in unseen if b.rig in ("ring3", "uneven3")]
        two = [b for b in unseen if b.rig in ("pair90", "facing2")]
        if three:
            out["unseen_3_sensors"] = figures(_pool(three)[0])
        if two:
            out["unseen_2_sensors"] = figures(_pool(two)[0])
    # How far the joint confidence means what it says, where the training never looked.
    for key, chosen in (("reliability_studio", studio), ("reliability_unseen", unseen)):
        with_conf = [b for b in chosen if b.confidence is not None and len(b.errors)]
        if with_conf:
            from voxmocap.evaluation.report import reliability_table

            out[key] = reliability_table(np.concatenate([b.confidence for b in with_conf]),
                                         np.concatenate([b.errors for b in with_conf]))
    if "studio_heldout" in out and "unseen" in out:
        s, u = out["studio_heldout"]["map_10cm"], out["unseen"]["map_10cm"]
        if s is not None and u is not None:
            out["gap_map_10cm_studio_minus_unseen"] = round(s - u, 4)
    return out


def markdown(summary: dict, context: dict) -> str:
    from voxmocap.skeleton import JOINT_NAMES

    def row(name, f):
        if not f or not f.get("frames"):
            return f"| {name} | 0 | | | |"
        return (f"| {name} | {f['frames']} | {f['map_10cm']:.3f} | {f['map_5cm']:.3f} | "
                f"{f['mpjpe_mm']:.0f} |" if f["mpjpe_mm"] is not None else f"| {name} | {f['frames']} | | | |")
    lines = ["# Generalisation benchmark", "", f"Command: `{context['command']}`", "",
             f"Model: {context['model']}", f"Changed sensor model: `{json.dumps(context['changed_sensor'])}`",
             *([f"Sensor beyond the randomised ranges: `{json.dumps(context['beyond_sensor'])}`"]
               if context.get("beyond_sensor") else []), "",
             "| set | frames | mAP@10cm | mAP@5cm | MPJPE mm |", "|---|---:|---:|---:|---:|"]
    for key, label in (("studio_heldout", "studio held-out (DeepMimic, ring, training sensor)"),
                       ("unseen_motion_training_rig_and_sensor", "unseen motion, training rig and sensor"),
                       ("unseen_motion_training_rig_changed_sensor", "  the same frames, changed sensor"),
                       ("unseen_motion_training_rig_sensor_beyond_ranges",
                        "  the same frames, sensor beyond the randomised ranges"),
                       ("unseen", "unseen motion, all rigs, changed sensor"),
                       ("unseen_3_sensors", "  of which 3 sensors"), ("unseen_2_sensors", "  of which 2 sensors")):
        if key in summary:
            lines.append(row(label, summary[key]))
    if "gap_map_10cm_studio_minus_unseen" in summary:
        lines += ["", f"Gap (studio held-out minus unseen), mAP@10cm: {summary['gap_map_10cm_studio_minus_unseen']:+.3f}"]
    for title, key in (("By rig (unseen motion, changed sensor)", "by_rig"), ("By motion", "by_motion"),
                       ("By view (to the rig's first sensor)", "by_view")):
        if key in summary:
            lines += ["", f"## {title}", "", "| | frames | mAP@10cm | mAP@5cm | MPJPE mm |", "|---|---:|---:|---:|---:|"]
            lines += [row(k, v) for k, v in summary[key].items()]
    if "reliability_unseen" in summary:
        lines += ["", "## Reliability of the joint confidence (unseen)", "",
                  "Found joints binned by their confidence, against the share within 10 cm; the expected "
                  "calibration error is the mean distance between the two over the found joints (0: a confidence "
                  "of 0.9 means 9 in 10 within 10 cm).", ""]
        for key, label in (("reliability_unseen", "unseen"), ("reliability_studio", "studio held-out")):
            if key in summary and summary[key].get("expected_calibration_error") is not None:
                lines.append(f"- {label}: expected calibration error {summary[key]['expected_calibration_error']:.3f} "
                             f"({summary[key]['found']} joints found, {summary[key]['not_found']} not)")
        lines += ["", "![reliability of the joint confidence, unseen](reliability_unseen.png)", "",
                  "| confidence | joints | mean confidence | share within 10 cm |", "|---|---:|---:|---:|"]
        for r in summary["reliability_unseen"]["bins"]:
            if r["joints"]:
                lines.append(f"| {r['from']:.1f}-{r['to']:.1f} | {r['joints']} | {r['mean_confidence']:.3f} | "
                             f"{r['share_within_10cm']:.3f} |")
    if "unseen" in summary and summary["unseen"].get("frames"):
        u = summary["unseen"]
        s = summary.get("studio_heldout", {})
        lines += ["", "## Per joint (unseen)", "", "| joint | AP@10cm | AP@5cm | MPJPE mm | studio AP@10cm |",
                  "|---|---:|---:|---:|---:|"]
        for j in JOINT_NAMES:
            def f(v, fmt):
                return format(v, fmt) if v is not None else ""
            lines.append(f"| {j} | {f(u['ap_10cm'][j], '.3f')} | {f(u['ap_5cm'][j], '.3f')} | "
                         f"{f(u['mpjpe_mm_per_joint'][j], '.0f')} | {f(s.get('ap_10cm', {}).get(j), '.3f')} |")
    return "\n".join(lines) + "\n"


# ----------------------------------------------------------------------------------------
# The run

def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="bench-generalization", help="folder for datasets, model and report")
    parser.add_argument("--quick", action="store_true", help="small sizes (~15 min on one core)")
    parser.add_argument("--model", help="evaluate this model instead of training one")
    parser.add_argument("--mocap", default=str(DEFAULT_MOCAP), help="folder of the shared motion capture")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=1, help="simulation processes")
    parser.add_argument("--train-randomise-sensor", action="store_true",
                        help="train with the sensor model drawn per sequence (domain randomisation)")
    parser.add_argument("--train-mixed-poses", type=float, default=0.0, metavar="SHARE",
                        help="train with this share of motion sequences mixed across clips (mixed_pose_share)")
    parser.add_argument("--sequences-per-kind", type=int, help="unseen sequences per motion kind and rig")
    parser.add_argument("--frames", type=int, help="frames per test sequence")
    parser.add_argument("--draw-per-condition", action="store_true",
                        help="each rig its own draw of the unseen sequences (the benchmark before "
                             "2026-12-24), not the same sequences in every rig")
    args = parser.parse_args(argv)

    from voxmocap.cli.demo import TEST_MOTIONS, demo_configs
    from voxmocap.io.dataset import Dataset
    from voxmocap.io.model_file import load_forest
    from voxmocap.studio.simulate import SimulateConfig, simulate
    from voxmocap.training.train import label_frames, train_on_frames

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    mocap = Path(args.mocap)
    start = time.perf_counter()
    log = lambda msg: print(f"[{time.perf_counter() - start:6.0f} s] {msg}", flush=True)  # noqa: E731
    train_cfg, studio_cfg, forest_cfg = demo_configs(args.seed, False, 3)
    if args.quick:
        train_cfg.sequences, train_cfg.frames = 16, 16          # 256 frames (and their mirror images)
        forest_cfg.num_candidates, forest_cfg.subsample_fraction = 40, 0.01
        studio_cfg.sequences, studio_cfg.frames = 4, 8
    seq_per_kind = args.sequences_per_kind or 1
    frames = args.frames or (8 if args.quick else 20)
    train_cfg.workers = studio_cfg.workers = args.workers
    train_cfg.randomise_sensor = bool(args.train_randomise_sensor)
    train_cfg.mixed_pose_share = args.train_mixed_poses

    if args.model:
        model_path = Path(args.model)
        model = load_forest(model_path)
        log(f"model {model_path}: {model}")
    else:
        log(f"simulating {train_cfg.sequences} x {train_cfg.frames} training frames")
        simulate(train_cfg, out / "train", progress=False, overwrite=True)
        labelled = label_frames(Dataset(out / "train"), progress=False)
        log(f"training on {len(labelled)} frames and their mirror images")
        model = train_on_frames(labelled, forest_cfg, {"datasets": [str(out / "train")], "bench": "generalization"},
                                progress=False, mirror=True)
        model_path = out / "model.vxf"
        model.save(model_path)
    kinds_by_file = {Path(f).name: k for k, files in UNSEEN_MOTIONS.items() for f in files}
    unseen = {k: [str(mocap / f) for f in files if (mocap / f).is_file()] for k, files in UNSEEN_MOTIONS.items()}
    unseen = {k: v for k, v in unseen.items() if v}
    if not unseen:
        print(f"bench_generalization: no motion capture under {mocap}: only the studio set", file=sys.stderr)

    blocks: list[Block] = []
    # The studio's own held-out set, as the demo makes it.
    log(f"studio held-out set: {studio_cfg.sequences} x {studio_cfg.frames} frames ({', '.join(TEST_MOTIONS)})")
    simulate(studio_cfg, out / "test_studio", progress=False, overwrite=True)
    blocks.append(evaluate_dataset(model, out / "test_studio", "studio", "training ring", "training", kinds_by_file))
    log(f"  mAP@10cm {figures(blocks[-1].errors)['map_10cm']}")

    rig_list = rigs(args.seed)
    conditions = ([("motion", "ring3", None)] + [(f"rig_{r}", r, CHANGED_SENSOR_MODEL) for r in rig_list] +
                  [("sensor", "ring3", CHANGED_SENSOR_MODEL), ("beyond", "ring3", BEYOND_SENSOR_MODEL)])
    # Every condition draws the motion condition's sequences (its seed: the same clips' windows,
    # bodies and turns; the noise has streams of its own), so that a rig's or a sensor's figure
    # differs from the others' by the rig or the sensor alone: with a draw of their own, which
    # windows of a clip a condition got moved its figures more than the rig or sensor did
    # (docs/decisions.md). --draw-per-condition gives the earlier draws.
    same_draw = {} if args.draw_per_condition else {condition: 0 for condition, _, _ in conditions}
    same_draw.update({"sensor": 0, "beyond": 0})
    for c, (condition, rig_name, sensor) in enumerate(conditions):
        rig_path = out / f"rig_{rig_name}.json"
        rig_path.write_text(rig_list[rig_name].to_json())
        for k, (kind, files) in enumerate(unseen.items()):
            cfg = SimulateConfig(sequences=seq_per_kind, frames=frames, frame_stride=3, rig=str(rig_path),
                                 motions=files, random_pose_share=0.0, noise_config=sensor,
                                 seed=args.seed * 1000 + 500 + 10 * same_draw.get(condition, c) + k,
                                 workers=args.workers)
            path = out / f"test_{condition}_{kind}"
            simulate(cfg, path, progress=False, overwrite=True)
            sensor_label = "training" if sensor is None else "beyond" if condition == "beyond" else "changed"
            blocks.append(evaluate_dataset(model, path, condition, rig_name, sensor_label, kinds_by_file))
        done = [b for b in blocks if b.condition == condition]
        log(f"{condition}: mAP@10cm {figures(_pool(done)[0])['map_10cm']}")

    summary = summarise(blocks)
    command = "python tools/bench_generalization.py " + " ".join(sys.argv[1:] if argv is None else argv)
    context = {"command": command, "model": str(model_path), "changed_sensor": CHANGED_SENSOR_MODEL,
               "beyond_sensor": BEYOND_SENSOR_MODEL,
               "unseen_motions": {k: [Path(f).relative_to(mocap).as_posix() for f in v] for k, v in unseen.items()},
               "training": None if args.model else {"sequences": train_cfg.sequences, "frames": train_cfg.frames,
                                                     "randomise_sensor": train_cfg.randomise_sensor,
                                                     "mixed_pose_share": train_cfg.mixed_pose_share,
                                                     "forest": dataclasses.asdict(forest_cfg)},
               "sequences_per_kind_and_rig": seq_per_kind, "draw_per_condition": bool(args.draw_per_condition),
               "frames_per_sequence": frames, "seed": args.seed,
               "seconds": round(time.perf_counter() - start, 1)}
    if "reliability_unseen" in summary:
        from voxmocap.evaluation.report import plot_reliability

        plot_reliability(summary["reliability_unseen"], out / "reliability_unseen.png")
    (out / "generalization.json").write_text(json.dumps({"context": context, **summary}, indent=2) + "\n")
    (out / "generalization.md").write_text(markdown(summary, context))
    print(markdown(summary, context))
    log(f"report: {out / 'generalization.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
