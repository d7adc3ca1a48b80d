"""`voxmocap simulate`: the synthetic capture studio writing a dataset folder.

A calibrated ring of virtual Xtions (or a rig.json) in a furnished room; per sequence an
anny body of a sampled adult shape performs a motion clip (BVH, DeepMimic) or a run of
random poses within joint limits; every frame is rendered into every sensor, passed
through the structured-light sensor model and written with its part labels and the 13
true joints. Sequences are independent tasks for a pool of processes; everything random
is drawn from (seed, sequence) streams, so the same seed writes the same bytes whatever
the number of workers.
"""

from __future__ import annotations

import dataclasses
import json
import math
import multiprocessing
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

MOTION_SUFFIXES = (".bvh", ".txt", ".json")


@dataclass
class SimulateConfig:
    sequences: int = 6
    frames: int = 60                 # frames per sequence, at 30 Hz
    frame_stride: int = 1            # use every k-th motion frame (more variety per frame)
    sensors: int = 3
    rig: str | None = None           # a rig.json instead of the generated ring
    random_rig: bool = False         # `sensors` placed as io.rig.random_rig draws them (seeded), not a ring
    ring_radius_m: float = 2.7
    ring_height_m: float = 1.3
    ring_jitter_m: float = 0.05
    motions: list[str] = field(default_factory=lambda: ["builtin"])  # files, folders or "builtin"
    random_pose_share: float = 0.25  # share of sequences made of random poses
    # Share of the motion sequences whose trunk, arms and head come from another clip
    # (retarget.mix_upper_body): combinations of upper and lower body no clip holds.
    mixed_pose_share: float = 0.0
    # Share of the random poses standing on one leg with the other raised (pose_sampler; None:
    # the sampler's ONE_LEG_SHARE).
    one_leg_pose_share: float | None = None
    random_yaw: bool = True
    area_half_extent_m: float = 0.3  # the root stays within this square around the centre
    adults: bool = True
    noise: bool = True
    noise_config: dict | None = None  # overrides of the sensor model's parameters (JSON form)
    # Domain randomisation: each sequence draws its sensor model's parameters uniformly within
    # SENSOR_RANGES (sensor_ranges overrides them: {"parameter": [low, high]}) over noise_config.
    randomise_sensor: bool = False
    sensor_ranges: dict | None = None
    bone_map: dict | None = None     # landmark -> joint name for BVH skeletons (skeleton_map)
    labels: bool = True
    background_frames: int = 5
    seed: int = 0
    workers: int = 2
    # A calibration session instead of people: "sphere:R" moves a ball of radius R (m) through
    # the volume, the sensors a little off their nominal poses and with offset clocks
    # (studio/calibration_session.py).
    calibration_target: str | None = None
    calibration_pose_error_deg: float = 1.5
    calibration_pose_error_m: float = 0.04
    calibration_time_offset_us: int = 15000

    def validate(self) -> None:
        if self.sequences < 1 or self.frames < 1 or self.frame_stride < 1:
            raise ValueError("simulate: sequences, frames and frame_stride must be >= 1")
        if self.sensors < 1:
            raise ValueError("simulate: sensors must be >= 1")
        if self.random_rig and self.rig:
            raise ValueError("simulate: random_rig and rig exclude each other (a rig.json is one placement)")
        if not 0.0 <= self.random_pose_share <= 1.0:
            raise ValueError("simulate: random_pose_share must be in [0, 1]")
        if not 0.0 <= self.mixed_pose_share <= 1.0:
            raise ValueError("simulate: mixed_pose_share must be in [0, 1]")
        if self.one_leg_pose_share is not None and not 0.0 <= self.one_leg_pose_share <= 1.0:
            raise ValueError("simulate: one_leg_pose_share must be in [0, 1]")
        if self.background_frames < 1:
            raise ValueError("simulate: background_frames must be >= 1 (segmentation needs them)")
        if self.workers < 1:
            raise ValueError("simulate: workers must be >= 1")
        if self.calibration_target is not None:
            from voxmocap.studio.calibration_session import parse_target

            parse_target(self.calibration_target)
            if self.calibration_pose_error_deg < 0 or self.calibration_pose_error_m < 0:
                raise ValueError("simulate: calibration pose errors must be >= 0")
            if self.calibration_time_offset_us < 0:
                raise ValueError("simulate: calibration_time_offset_us must be >= 0")
        for key, span in (self.sensor_ranges or {}).items():
            if key not in SENSOR_RANGES:
                raise ValueError(f"simulate: sensor_ranges: '{key}' cannot be randomised "
                                 f"(randomised: {sorted(SENSOR_RANGES)})")
            if not (isinstance(span, (list, tuple)) and len(span) == 2 and span[0] <= span[1]):
                raise ValueError(f"simulate: sensor_ranges: '{key}' must be [low, high], low <= high")

    @classmethod
    def from_dict(cls, data: dict) -> "SimulateConfig":
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = set(data) - known
        if unknown:
            raise ValueError(f"simulate config: unknown keys {sorted(unknown)} (known: {sorted(known)})")
        return cls(**data)

    @classmethod
    def load(cls, path: str | Path) -> "SimulateConfig":
        return cls.from_dict(json.loads(Path(path).read_text()))

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


# Plausible ranges of the structured-light sensor model's parameters (SensorModelConfig) for
# domain randomisation: about half to twice the defaults' noise (0.055 px axial, 0.8 px
# lateral: Nguyen et al. 2012 measure 0.6-1.2 px lateral over angles), edge holes from rare
# to most, the grazing dropout starting 60-75 deg, the shadow test's tolerance. Integer
# parameters are drawn as integers.
SENSOR_RANGES: dict[str, tuple[float, float]] = {
    "sigma_disparity_px": (0.03, 0.10),
    "lateral_sigma_px": (0.4, 1.4),
    "edge_hole_probability": (0.2, 0.8),
    "edge_hole_width_px": (1, 2),
    "grazing_start_deg": (60.0, 75.0),
    "grazing_span_deg": (10.0, 20.0),   # grazing_full_deg = start + span (at most 89.5)
    "shadow_tolerance_px": (0.1, 0.5),
}


# A noisier, holier structured-light sensor than the studio's default (sigma_disparity_px
# 0.055, lateral_sigma_px 0.8, edge_hole_probability 0.5, edge_hole_width_px 1, grazing
# 70-85 deg, shadow_tolerance_px 0.25): tests on a sensor model training did not use
# (`voxmocap demo`'s harder test, tools/bench_generalization.py).
CHANGED_SENSOR_MODEL = {"sigma_disparity_px": 0.085, "lateral_sigma_px": 1.2, "edge_hole_probability": 0.7,
                        "edge_hole_width_px": 2, "grazing_start_deg": 62.0, "grazing_full_deg": 80.0,
                        "shadow_tolerance_px": 0.15}


# A sensor beyond every range that domain randomisation draws from (SENSOR_RANGES): noisier,
# holier, losing grazing surfaces earlier and shadowing less tolerantly than any sequence of a
# model trained with randomise_sensor. CHANGED_SENSOR_MODEL lies inside those ranges, so only
# this one shows how such a model extrapolates (tools/bench_generalization.py, on the ring).
BEYOND_SENSOR_MODEL = {"sigma_disparity_px": 0.12, "lateral_sigma_px": 1.7, "edge_hole_probability": 0.9,
                       "edge_hole_width_px": 3, "grazing_start_deg": 55.0, "grazing_full_deg": 68.0,
                       "shadow_tolerance_px": 0.06}


def draw_sensor_parameters(config: "SimulateConfig", index: int) -> dict:
    """One sequence's sensor model overrides under domain randomisation, from its own
    (seed, sequence, 2) stream (so the motions and bodies drawn stay the same)."""
    rng = np.random.default_rng([config.seed, index, 2])
    ranges = {**SENSOR_RANGES, **{k: tuple(v) for k, v in (config.sensor_ranges or {}).items()}}
    out = {}
    for key, (lo, hi) in sorted(ranges.items()):
        if isinstance(lo, int) and isinstance(hi, int):
            out[key] = int(rng.integers(lo, hi + 1))
        else:
            out[key] = round(float(rng.uniform(lo, hi)), 4)
    span = out.pop("grazing_span_deg")
    out["grazing_full_deg"] = round(min(out["grazing_start_deg"] + span, 89.5), 4)
    return out


def builtin_motion_files() -> list[Path]:
    """The DeepMimic clips that pip's pybullet ships (empty when it is not installed)."""
    from voxmocap.io.deepmimic import pybullet_motions_dir

    folder = pybullet_motions_dir()
    if folder is None:
        return []
    return sorted(p for p in Path(folder).glob("humanoid3d_*.txt"))


def resolve_motions(entries: list[str]) -> list[Path]:
    files: list[Path] = []
    for entry in entries:
        if entry == "builtin":
            files += builtin_motion_files()
        elif entry == "random":
            continue
        else:
            p = Path(entry)
            if p.is_dir():
                files += sorted(f for f in p.rglob("*") if f.suffix.lower() in MOTION_SUFFIXES
                                and not f.name.startswith("character_"))
            elif p.is_file():
                files.append(p)
            else:
                raise FileNotFoundError(f"simulate: motion '{entry}' does not exist")
    return files


def build_rig(config: SimulateConfig):
    from voxmocap.io.rig import load_rig, random_rig, ring_rig

    if config.rig:
        return load_rig(config.rig)
    if config.random_rig:
        return random_rig(config.sensors, seed=config.seed)
    return ring_rig(num_sensors=config.sensors, radius_m=config.ring_radius_m, height_m=config.ring_height_m,
                    jitter_m=config.ring_jitter_m, seed=config.seed)


def sensor_model_config(config: SimulateConfig, overrides: dict | None = None):
    """The sensor model's configuration, or None when noise is off; ``overrides`` (a
    sequence's drawn parameters) go over noise_config."""
    from voxmocap import _core

    if not config.noise:
        return None
    model = _core.SensorModelConfig()
    changes = {**(config.noise_config or {}), **(overrides or {})}
    if changes:
        merged = json.loads(model.to_json())
        for key, value in changes.items():
            if key not in merged:
                raise ValueError(f"simulate: noise_config: unknown parameter '{key}'")
            merged[key] = value
        model = _core.SensorModelConfig.from_json(json.dumps(merged))
    return model


def noise_seed(*keys: int) -> int:
    return int(np.random.SeedSequence(list(keys)).generate_state(1, np.uint64)[0])


# ----------------------------------------------------------------------------------------
# Per-process state of the workers.

_STATE: dict = {}


def _init_worker(state: dict, limit_threads: bool = True) -> None:
    if limit_threads:
        # One process a core: the engine's and torch's own threads would only compete.
        # (Set before the engine is imported in this fresh process, so OpenMP sees it.)
        os.environ["OMP_NUM_THREADS"] = "1"
        import torch

        torch.set_num_threads(1)
    _STATE.clear()
    _STATE.update(state)


def _anny_model():
    if "model" not in _STATE:
        from voxmocap.studio.retarget import load_anny_model

        _STATE["model"] = load_anny_model()
    return _STATE["model"]


def plan_sequences(config: SimulateConfig, motion_files: list[Path]) -> list[dict]:
    """What each sequence will be, drawn from its own (seed, index) stream."""
    from voxmocap.studio.body import sample_phenotypes

    plans = []
    for i in range(config.sequences):
        rng = np.random.default_rng([config.seed, i])
        random_poses = not motion_files or rng.random() < config.random_pose_share
        plans.append({
            "index": i,
            "name": f"seq{i:04d}",
            "kind": "random_poses" if random_poses else "motion",
            "motion": None if random_poses else str(motion_files[int(rng.integers(len(motion_files)))]),
            "phenotype": sample_phenotypes(1, rng, adults=config.adults)[0],
            "stream": [config.seed, i, 1],
        })
        if config.randomise_sensor and config.noise:
            plans[-1]["sensor_model"] = draw_sensor_parameters(config, i)
        if not random_poses and config.mixed_pose_share > 0 and len(motion_files) > 1:
            # Its own stream: the rest of the plan stays what it is without mixing.
            mix = np.random.default_rng([config.seed, i, 3])
            if mix.random() < config.mixed_pose_share:
                others = [str(m) for m in motion_files if str(m) != plans[-1]["motion"]]
                plans[-1]["kind"] = "mixed"
                plans[-1]["upper_motion"] = others[int(mix.integers(len(others)))]
    return plans


def _pose_sequence(plan: dict, config: SimulateConfig, body, rng: np.random.Generator):
    from voxmocap.studio.pose_sampler import sample_poses
    from voxmocap.studio.retarget import load_motion, resample, retarget

    a = config.area_half_extent_m
    if plan["kind"] == "random_poses":
        one_leg = {} if config.one_leg_pose_share is None else {"one_leg_share": config.one_leg_pose_share}
        return sample_poses(config.frames, rng, body.body, yaw=config.random_yaw, area_half_extent_m=a, **one_leg), {}
    span = config.frames * config.frame_stride

    def window_of(path):
        motion = resample(load_motion(path), 30.0)
        start = int(rng.integers(0, max(1, motion.num_frames - span + 1)))
        frames = np.arange(start, min(motion.num_frames, start + span), config.frame_stride)
        return motion, motion.select_frames(frames), start

    motion, window, start = window_of(plan["motion"])
    yaw = float(rng.uniform(0, 2 * math.pi)) if config.random_yaw else 0.0
    centre = rng.uniform(-a, a, 2) if a > 0 else np.zeros(2)
    posed = retarget(window, body.body, fps=None, yaw_rad=yaw, center_xy=tuple(centre),
                     bone_map=_bone_map_for(config.bone_map, motion))
    placement = {"start_frame": start, "yaw_rad": yaw, "centre_xy_m": [float(c) for c in centre]}
    if plan["kind"] == "mixed":
        from voxmocap.studio.retarget import mix_upper_body

        upper_motion, upper_window, upper_start = window_of(plan["upper_motion"])
        upper = retarget(upper_window, body.body, fps=None, yaw_rad=yaw, center_xy=tuple(centre),
                         bone_map=_bone_map_for(config.bone_map, upper_motion))
        posed = mix_upper_body(posed, upper, body.body)
        placement["upper_start_frame"] = upper_start
    return posed, placement


def _bone_map_for(bone_map: dict | None, motion) -> dict | None:
    """The bone map for a motion of a mixed library: used where the skeleton has the joints
    it names, not at all where it has none of them; a partial match is an error."""
    if not bone_map:
        return None
    have = set(motion.names)
    found = [j for j in bone_map.values() if j in have]
    if not found:
        return None
    if len(found) < len(bone_map):
        missing = sorted(j for j in bone_map.values() if j not in have)
        raise ValueError(f"simulate: bone_map: {motion.source} lacks the joints {missing} (it has the others)")
    return bone_map


def simulate_sequence(plan: dict) -> dict:
    """Renders and writes one sequence; returns its SequenceInfo fields."""
    from voxmocap import _core
    from voxmocap.io.dataset import SequenceWriter
    from voxmocap.studio.body import StudioBody

    config: SimulateConfig = _STATE["config"]
    rig = _core.Rig.from_json(_STATE["rig_json"])
    noise = sensor_model_config(config, plan.get("sensor_model"))
    backgrounds = _STATE["backgrounds"]
    rng = np.random.default_rng(plan["stream"])
    body = StudioBody.create(plan["phenotype"], model=_anny_model())
    retargeted, placement = _pose_sequence(plan, config, body, rng)
    posed = body.pose(retargeted)
    vertices, joints = posed["vertices"], posed["joints"]

    writer = SequenceWriter(_STATE["out"], plan["name"], [s.name for s in rig.sensors], config.labels)
    period_us = int(round(1e6 / 30.0))
    for f in range(vertices.shape[0]):
        mesh = [(vertices[f], body.faces, body.face_parts, 1)]
        depths, labels = [], []
        for s, sensor in enumerate(rig.sensors):
            bg_depth, bg_ids = backgrounds[s]
            depth, parts, _ = _core.render_meshes(sensor, mesh, bg_depth, bg_ids)
            if noise is not None:
                depth = _core.apply_sensor_model(sensor.intrinsics, depth, noise,
                                                 noise_seed(config.seed, plan["index"], f, s))
            # A label only where the sensor still reads: what a real labelling would see.
            parts[depth == 0] = 0
            depths.append(depth)
            labels.append(parts)
        stamps = [f * period_us + sensor.time_offset_us for sensor in rig.sensors]
        writer.write_frame(f, depths, labels, joints[f], f * period_us, stamps)
    provenance = {
        "kind": plan["kind"],
        "motion": Path(plan["motion"]).name if plan["motion"] else None,
        "motion_path": plan["motion"],
        **({"upper_body_motion": Path(plan["upper_motion"]).name} if "upper_motion" in plan else {}),
        "phenotype": plan["phenotype"],
        "body_height_m": round(float(body.height_m), 4),
        "seed_stream": plan["stream"],
        **({"sensor_model": plan["sensor_model"]} if "sensor_model" in plan else {}),
        **placement,
    }
    info = writer.close(provenance)
    return dataclasses.asdict(info)


def render_backgrounds(rig, furnished: bool = True) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per sensor the static room (depth mm, object ids): rendered once, reused every frame."""
    from voxmocap.studio.scenes import render_rig, room

    return render_rig(rig, room(chair=furnished))


def simulate(config: SimulateConfig, out: str | Path, progress: bool = True, overwrite: bool = False) -> Path:
    """Writes the dataset of `config` into `out`; returns the dataset.json path."""
    from voxmocap import __version__, _core
    from voxmocap.io.dataset import DatasetWriter, SequenceInfo
    from voxmocap.terminal import Progress

    config.validate()
    if config.calibration_target is not None:
        from voxmocap.studio.calibration_session import simulate_calibration

        return simulate_calibration(config, build_rig(config), sensor_model_config(config), out,
                                    progress=progress, overwrite=overwrite)
    rig = build_rig(config)
    motion_files = resolve_motions(config.motions)
    plans = plan_sequences(config, motion_files)
    noise = sensor_model_config(config)
    provenance = {
        "generator": "voxmocap simulate",
        "voxmocap_version": __version__,
        "config": config.to_dict(),
        "sensor_model": json.loads(noise.to_json()) if noise is not None else None,
        "body_model": "anny (cmu_mb rig)",
        "motion_files": [str(p) for p in motion_files],
    }
    writer = DatasetWriter(out, rig, 30.0, provenance, overwrite=overwrite)
    backgrounds = render_backgrounds(rig)
    for f in range(config.background_frames):
        frames = []
        for s, sensor in enumerate(rig.sensors):
            depth = backgrounds[s][0]
            if noise is not None:
                depth = _core.apply_sensor_model(sensor.intrinsics, depth, noise, noise_seed(config.seed, 1_000_003, f, s))
            frames.append(depth)
        writer.write_background(f, frames)

    state = {"config": config, "rig_json": rig.to_json(), "backgrounds": backgrounds, "out": str(writer.path)}
    bar = Progress(len(plans), f"simulate {config.sequences} x {config.frames} frames", enabled=progress)
    results = []
    if config.workers == 1:
        _init_worker(state, limit_threads=False)
        for plan in plans:
            results.append(simulate_sequence(plan))
            bar.update()
    else:
        ctx = multiprocessing.get_context("spawn")
        with ctx.Pool(min(config.workers, len(plans)), initializer=_init_worker, initargs=(state,)) as pool:
            for result in pool.imap_unordered(simulate_sequence, plans):
                results.append(result)
                bar.update()
    bar.close()
    for r in results:
        writer.add_sequence(SequenceInfo(**r))
    return writer.close()
