"""The single-sensor baseline: Shotton et al., CVPR 2011, the published method under NiTE.

Per sensor, alone: the person's foreground pixels -> a random forest over the depth-pixel
feature f = d(x + u/d(x)) - d(x + v/d(x)) (background and off-image probes read a large
constant) gives body-part posteriors -> the pixels are back-projected to world points ->
mean shift per joint in 3D (the same MeanShiftMode / EstimateJoints as the fused method)
-> each mode is pushed back along the sensor's viewing ray by a learnt per-joint offset
(the mode lies on the visible surface, the joint inside the body).

    from voxmocap.evaluation.baseline import PixelConfig, train_pixel_forest, load_pixel_model
    model = train_pixel_forest([Dataset("train")], PixelConfig(seed=1))
    model.save("pixel.model"); model = load_pixel_model("pixel.model")
    joints_m = model.estimate(sensor, depth_mm, mask)          # (13, 3), NaN = missing
    add_baseline_to_results(results, model, dataset, fused_evaluation)

The forest is trained by the engine's one trainer (the voxel forest's) with a second
feature kind; the model file is the forest file (feature kind "depth_pixel"), and the
per-joint offsets and the mean-shift settings travel in its provenance JSON.
"""

from __future__ import annotations

import json
import logging
import os
import time
import zlib
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Callable, Iterable

import numpy as np

from voxmocap import _core
from voxmocap.io.dataset import Dataset, Sequence
from voxmocap.evaluation.metrics import (ORIENTATIONS, Summary, angle_to_sensor_deg, joint_errors, mean_average_precision,
                                 orientation_to_sensor)
from voxmocap.tracking.joint_corrections import mean_shift_from_dict, mean_shift_to_dict
from voxmocap.terminal import Progress
from voxmocap.skeleton import JOINT_NAMES, NUM_JOINTS, NUM_PARTS

log = logging.getLogger("voxmocap.evaluation.baseline")

MODEL_KIND = "voxmocap-pixel-baseline"
MIN_PERSON_PIXELS = 200  # a sensor that sees fewer of the person's pixels gives no skeleton
OCCLUSION_MARGIN_M = 0.10  # a joint is hidden from a sensor when the surface there is this far in front
OCCLUSION_BINS = (("little", 0.0, 0.25), ("some", 0.25, 0.5), ("heavy", 0.5, 1.01))


@dataclass
class PixelConfig:
    """Training parameters: the shared forest ones, the pixel feature's, the sampling."""

    num_trees: int = 3
    max_depth: int = 20
    num_candidates: int = 200          # fresh (u, v, thresholds) candidates per node
    min_samples_leaf: int = 5
    max_split_samples: int = 10000
    subsample_fraction: float = 1.0    # of each image's sampled pixels, per tree
    min_gain_nats: float = 1e-6
    seed: int = 0
    num_threads: int = 0
    pixels_per_image: int = 1000       # Shotton: 2000 pixels per training image
    max_offset_px_m: float = 200.0     # per component: 200 px m = 35 cm at fx = 570 px
    background_m: float = 10.0
    min_threshold_scale_m: float = 0.02
    max_threshold_scale_m: float = 1.0
    unary_probability: float = 0.25
    frame_step: int = 1                # every frame_step-th frame of each training sequence
    offset_images: int = 400           # images used to learn the per-joint depth offsets
    # Train only on views where the subject faces the sensor within this angle (180 = every
    # view). From one depth view front and back look alike but swap left and right, so a
    # forest trained on every heading must guess which it sees; Shotton et al. (and NiTE)
    # trained and ran on users facing the sensor.
    facing_within_deg: float = 180.0

    def forest_config(self) -> "_core.ForestTrainConfig":
        c = _core.ForestTrainConfig()
        for name in ("num_trees", "max_depth", "num_candidates", "min_samples_leaf", "max_split_samples",
                     "subsample_fraction", "min_gain_nats", "seed", "num_threads"):
            setattr(c, name, getattr(self, name))
        c.num_classes = NUM_PARTS
        c.test_family = _core.TestFamily.THRESHOLD
        c.validate()
        return c

    def feature_config(self) -> "_core.PixelFeatureConfig":
        c = _core.PixelFeatureConfig()
        for name in ("max_offset_px_m", "background_m", "min_threshold_scale_m", "max_threshold_scale_m",
                     "unary_probability"):
            setattr(c, name, getattr(self, name))
        c.validate()
        return c

    @classmethod
    def from_dict(cls, data: dict) -> "PixelConfig":
        known = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in data.items() if k in known})


def mean_shift_config() -> "_core.MeanShiftConfig":
    """Mean shift for back-projected pixels: the fused method's, except the support, which
    counts pixels (a far sensor sees a hand with a few dozen)."""
    c = _core.MeanShiftConfig()
    c.min_support = 10.0
    return c


# --- segmentation and images -------------------------------------------------------------

def person_masks(dataset: Dataset, depths: list[np.ndarray], target_m: np.ndarray | None) -> list[np.ndarray]:
    """Per sensor the (H, W) uint8 mask (1 = the person) of the segmented person nearest the
    floor point target_m (the true pelvis), or of the largest one without a target. The
    segmentation is the pipeline's (DESIGN: 'we use the same segmentation as NiTE')."""
    seg = _core.segment_frame_set(dataset.rig, depths, dataset.backgrounds())
    empty = [np.zeros(d.shape, np.uint8) for d in depths]
    if not seg.persons:
        return empty
    if target_m is None:
        person = max(seg.persons, key=lambda p: sum(p.pixels_per_sensor))
    else:
        person = min(seg.persons, key=lambda p: float(np.hypot(*(np.asarray(p.centroid_m)[:2] - target_m[:2]))))
        if float(np.hypot(*(np.asarray(person.centroid_m)[:2] - target_m[:2]))) > 0.6:
            return empty
    return [(np.asarray(lab) == person.id).astype(np.uint8) for lab in seg.labels]


def _pelvis(joints_m: np.ndarray) -> np.ndarray:
    return (joints_m[JOINT_NAMES.index("l_hip")] + joints_m[JOINT_NAMES.index("r_hip")]) / 2


def _crop(depth: np.ndarray, mask: np.ndarray, pixels_rc: np.ndarray):
    """The mask's bounding box: outside it every probe reads the constant anyway (not the
    person), so the feature is the same on the crop; pixels shift with it."""
    r0, c0 = pixels_rc.min(axis=0)
    r1, c1 = pixels_rc.max(axis=0) + 1
    d = np.ascontiguousarray(depth[r0:r1, c0:c1])
    m = np.ascontiguousarray(mask[r0:r1, c0:c1])
    return d, m, np.array([c0, r0], np.int32)


@dataclass
class TrainingImage:
    sequence: str
    frame: int
    sensor: int
    depth_mm: np.ndarray   # cropped
    mask: np.ndarray       # cropped, 1 = person
    pixels: np.ndarray     # (N, 2) int32 (col, row) in the crop, sampled
    labels: np.ndarray     # (N,) uint8 part ids
    origin: np.ndarray     # (col, row) of the crop in the image
    truth_m: np.ndarray    # (13, 3)


def training_images(dataset: Dataset, config: PixelConfig, progress: bool = True,
                    threads: int = 2) -> list[TrainingImage]:
    """Every frame_step-th frame of every sequence with labels and joints, every sensor: the
    person's pixels (segmentation mask and a part label > 0), pixels_per_image drawn at random."""
    if not 0.0 < config.facing_within_deg <= 180.0:
        raise ValueError(f"facing_within_deg must be in (0, 180], got {config.facing_within_deg}")
    seqs = [s for s in dataset.sequences() if s.info.has_labels and s.joints_m is not None]
    if not seqs:
        raise ValueError(f"{dataset.path}: no sequence with per-pixel labels and joints to train the baseline on")
    dataset.backgrounds()
    jobs = [(s, f) for s in seqs for f in range(0, s.num_frames, config.frame_step)
            if not np.isnan(s.joints_m[f]).any()]
    bar = Progress(len(jobs), "pixel images", enabled=progress)

    def one(job) -> list[TrainingImage]:
        seq, f = job
        depths = seq.depth(f)
        parts = seq.labels(f)
        truth = seq.joints_m[f]
        masks = person_masks(dataset, depths, _pelvis(truth))
        out = []
        for s, (d, m, p) in enumerate(zip(depths, masks, parts)):
            if config.facing_within_deg < 180.0:
                angle = angle_to_sensor_deg(truth[None], np.asarray(dataset.rig.sensors[s].centre_m))[0]
                if not angle <= config.facing_within_deg:
                    continue
            keep = (m != 0) & (d != 0)
            rc = np.argwhere(keep & (p > 0))
            if len(rc) < 50:
                continue
            # crc32, not hash(): str hashes change from process to process.
            rng = np.random.default_rng([config.seed, zlib.crc32(seq.name.encode()), f, s])
            if len(rc) > config.pixels_per_image:
                rc = rc[np.sort(rng.choice(len(rc), config.pixels_per_image, replace=False))]
            dc, mc, origin = _crop(d, keep.astype(np.uint8), np.argwhere(keep))
            pixels = np.ascontiguousarray((rc[:, ::-1] - origin).astype(np.int32))
            labels = np.ascontiguousarray(p[rc[:, 0], rc[:, 1]].astype(np.uint8))
            out.append(TrainingImage(seq.name, f, s, dc, mc, pixels, labels, origin, truth))
        return out

    images: list[TrainingImage] = []
    with ThreadPoolExecutor(max_workers=threads) as pool:
        for r in pool.map(one, jobs):
            images += r
            bar.update()
    bar.close()
    return images


# --- the model ---------------------------------------------------------------------------

class PixelModel:
    """The depth-pixel forest plus what turns its posteriors into joints."""

    def __init__(self, forest: "_core.PixelForest", joint_offsets_m: np.ndarray | None = None,
                 mean_shift: "_core.MeanShiftConfig | None" = None, provenance: dict | None = None):
        self.forest = forest
        self.joint_offsets_m = (np.zeros(NUM_JOINTS) if joint_offsets_m is None
                                else np.asarray(joint_offsets_m, dtype=np.float64).reshape(NUM_JOINTS))
        self.mean_shift = mean_shift or mean_shift_config()
        # The same repair of limb joints as the fused method's (joints/limb_repair.h), so
        # that the comparison measures the two methods' labels, not their post-processing.
        self.limb_repair = _core.LimbRepairConfig()
        self.provenance = dict(provenance or {})

    @property
    def config(self) -> dict:
        return json.loads(self.forest.training_config_json)

    def predict(self, depth_mm: np.ndarray, mask: np.ndarray, num_threads: int = 0,
                reference: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(pixels (N, 2) int32 (col, row), posteriors (N, NUM_PARTS), labels (N,)) of every
        foreground pixel (mask != 0 and a reading), in row-major order."""
        depth_mm = np.ascontiguousarray(depth_mm, dtype=np.uint16)
        keep = (np.asarray(mask) != 0) & (depth_mm != 0)
        rc = np.argwhere(keep)
        if len(rc) == 0:
            return np.zeros((0, 2), np.int32), np.zeros((0, NUM_PARTS), np.float32), np.zeros(0, np.uint8)
        d, m, origin = _crop(depth_mm, keep.astype(np.uint8), rc)
        pixels = np.ascontiguousarray((rc[:, ::-1] - origin).astype(np.int32))
        post, labels = self.forest.predict(d, m, pixels, num_threads=num_threads, reference=reference)
        return pixels + origin, post, labels

    def modes(self, sensor: "_core.Sensor", depth_mm: np.ndarray, mask: np.ndarray,
              num_threads: int = 0) -> tuple[np.ndarray, dict]:
        """(13, 3) mean-shift modes in world metres before the push-back (NaN = missing), timings."""
        t0 = time.perf_counter()
        depth_mm = np.ascontiguousarray(depth_mm, dtype=np.uint16)
        keep = ((np.asarray(mask) != 0) & (depth_mm != 0)).astype(np.uint8)
        if int(keep.sum()) < MIN_PERSON_PIXELS:
            return np.full((NUM_JOINTS, 3), np.nan), {"classify": 0.0, "joints": 0.0}
        _, post, _ = self.predict(depth_mm, keep, num_threads=num_threads)
        t1 = time.perf_counter()
        points = _core.back_project(sensor, depth_mm, keep, 1)
        if len(points) != len(post):
            raise RuntimeError("baseline: back-projection and prediction disagree on the person's pixels")
        joints = _core.estimate_joints(np.ascontiguousarray(points, dtype=np.float32), post, self.mean_shift,
                                        self.limb_repair)
        t2 = time.perf_counter()
        return np.asarray(joints["positions_m"], dtype=np.float64), {"classify": 1e3 * (t1 - t0),
                                                                     "joints": 1e3 * (t2 - t1)}

    def push_back(self, sensor: "_core.Sensor", modes_m: np.ndarray) -> np.ndarray:
        """Each mode moved away from the sensor along its viewing ray by the joint's offset."""
        centre = np.asarray(sensor.centre_m, dtype=np.float64)
        ray = modes_m - centre
        with np.errstate(invalid="ignore", divide="ignore"):
            ray /= np.linalg.norm(ray, axis=1, keepdims=True)
        return modes_m + self.joint_offsets_m[:, None] * ray

    def estimate(self, sensor: "_core.Sensor", depth_mm: np.ndarray, mask: np.ndarray,
                 num_threads: int = 0) -> np.ndarray:
        """(13, 3) world joints of the person `mask` seen by `sensor` alone (NaN = missing)."""
        modes, _ = self.modes(sensor, depth_mm, mask, num_threads)
        return self.push_back(sensor, modes)

    def _provenance_json(self) -> str:
        p = dict(self.provenance)
        p["kind"] = MODEL_KIND
        p["joint_offsets_m"] = {j: round(float(v), 6) for j, v in zip(JOINT_NAMES, self.joint_offsets_m)}
        p["mean_shift"] = mean_shift_to_dict(self.mean_shift)
        return json.dumps(p, sort_keys=True)

    def to_bytes(self) -> bytes:
        self.forest.provenance_json = self._provenance_json()
        return self.forest.to_bytes()

    def save(self, path: str | os.PathLike) -> None:
        self.forest.provenance_json = self._provenance_json()
        self.forest.save(os.fspath(path))

    @classmethod
    def _from_core(cls, forest) -> "PixelModel":
        p = json.loads(forest.provenance_json)
        if forest.feature_kind != "depth_pixel":
            raise ValueError(f"not a pixel-baseline model (feature kind {forest.feature_kind})")
        offsets = p.pop("joint_offsets_m", {})
        ms = mean_shift_from_dict(p.pop("mean_shift", {})) if "mean_shift" in p else None
        p.pop("kind", None)
        return cls(forest, np.array([float(offsets.get(j, 0.0)) for j in JOINT_NAMES]), ms, p)

    @classmethod
    def from_bytes(cls, data: bytes) -> "PixelModel":
        return cls._from_core(_core.PixelForest.from_bytes(data))

    def __repr__(self) -> str:
        f = self.forest
        return f"PixelModel({f.num_trees} trees, depth {f.max_depth}, {f.num_nodes} nodes)"


def load_pixel_model(path: str | os.PathLike) -> PixelModel:
    """RuntimeError if the file cannot be read, ValueError if it is not a pixel model."""
    return PixelModel._from_core(_core.PixelForest.load(os.fspath(path)))


MAX_PUSH_BACK_M = 0.15
MAX_PUSH_FORWARD_M = 0.05


def learn_joint_offsets(model: PixelModel, dataset_images: list[tuple[Dataset, TrainingImage]],
                        progress: bool = True, threads: int = 2) -> tuple[np.ndarray, dict]:
    """Per joint the median of (true joint depth - mode depth) along the viewing ray through
    the mode, over the images given; 0 for a joint never found. Also per-joint counts."""
    cache: dict = {}
    bar = Progress(len(dataset_images), "joint offsets", enabled=progress)

    def one(item):
        ds, im = item
        key = (id(ds), im.sequence, im.frame)
        seq = cache.get(key)
        if seq is None:
            seq = ds.sequence(im.sequence)
            cache[key] = seq
        depth = seq.depth(im.frame)[im.sensor]
        mask = np.zeros(depth.shape, np.uint8)
        h, w = im.mask.shape
        c0, r0 = im.origin
        mask[r0:r0 + h, c0:c0 + w] = im.mask
        sensor = ds.rig.sensors[im.sensor]
        modes, _ = model.modes(sensor, depth, mask, num_threads=1)
        centre = np.asarray(sensor.centre_m)
        ray = modes - centre
        t_mode = np.linalg.norm(ray, axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            t_true = np.sum((im.truth_m - centre) * ray, axis=1) / t_mode
        return t_true - t_mode

    diffs = []
    with ThreadPoolExecutor(max_workers=threads) as pool:
        for d in pool.map(one, dataset_images):
            diffs.append(d)
            bar.update()
    bar.close()
    diffs = np.array(diffs) if diffs else np.zeros((0, NUM_JOINTS))
    offsets = np.zeros(NUM_JOINTS)
    counts = {}
    for j in range(NUM_JOINTS):
        v = diffs[:, j][np.isfinite(diffs[:, j])] if len(diffs) else np.zeros(0)
        counts[JOINT_NAMES[j]] = int(len(v))
        if len(v):
            # A joint lies at most a body's half thickness behind the surface a sensor
            # sees; a larger median comes from modes on the wrong part, and pushing those
            # further back would only move them further off.
            offsets[j] = float(np.clip(np.median(v), -MAX_PUSH_FORWARD_M, MAX_PUSH_BACK_M))
    return offsets, counts


def train_pixel_forest(datasets: Iterable[Dataset | str | os.PathLike], config: PixelConfig | None = None,
                       progress: bool = True, provenance: dict | None = None,
                       on_level: Callable | None = None) -> PixelModel:
    """Trains the baseline on every sensor of every dataset (which need per-pixel labels),
    then learns the per-joint depth offsets on a subset of the training images."""
    config = config or PixelConfig()
    datasets = [d if isinstance(d, Dataset) else Dataset(d) for d in datasets]
    images: list[tuple[Dataset, TrainingImage]] = []
    for ds in datasets:
        images += [(ds, im) for im in training_images(ds, config, progress)]
    if not images:
        raise ValueError("train_pixel_forest: no training images (nobody segmented with labelled pixels)")
    n_pixels = int(sum(len(im.labels) for _, im in images))
    log.info("baseline: %d images, %d pixels", len(images), n_pixels)
    bar = Progress(config.num_trees * (config.max_depth + 1), "train pixel forest", enabled=progress)

    def report(p):
        log.info(p.message)
        bar.update(1, p.message[:60])
        if on_level is not None:
            on_level(p)

    t0 = time.perf_counter()
    forest = _core.train_pixel_forest([(im.depth_mm, im.mask, im.pixels, im.labels) for _, im in images],
                                      config.forest_config(), config.feature_config(), report)
    bar.close()
    train_s = time.perf_counter() - t0
    model = PixelModel(forest)
    rng = np.random.default_rng(config.seed)
    pick = rng.choice(len(images), min(len(images), config.offset_images), replace=False)
    offsets, counts = learn_joint_offsets(model, [images[i] for i in sorted(pick)], progress)
    model.joint_offsets_m = offsets
    model.provenance = {
        "datasets": [{"dataset": str(Path(ds.path).resolve()), "sequences": ds.sequence_names} for ds in datasets],
        "images": len(images), "pixels": n_pixels, "train_s": round(train_s, 1),
        "offset_images": int(len(pick)), "offset_counts": counts, "config": asdict(config), **(provenance or {})}
    return model


# --- evaluation --------------------------------------------------------------------------

def occluded_share(sensor: "_core.Sensor", depth_mm: np.ndarray, joints_m: np.ndarray,
                   margin_m: float = OCCLUSION_MARGIN_M) -> float:
    """Share of the true joints hidden from the sensor: the measured depth at the joint's
    pixel lies more than margin_m in front of the joint (or the joint is off the image)."""
    cam = np.asarray(sensor.camera_from_world)
    p = joints_m @ cam[:3, :3].T + cam[:3, 3]
    k = sensor.intrinsics
    hidden = 0
    n = 0
    for q in p:
        if not np.all(np.isfinite(q)):
            continue
        n += 1
        if q[2] <= 0.05:
            hidden += 1
            continue
        u, v = k.project(np.ascontiguousarray(q[None, :], dtype=np.float64))[0]
        c, r = int(round(u)), int(round(v))
        if not (0 <= c < k.width and 0 <= r < k.height):
            hidden += 1
            continue
        d = depth_mm[r, c] * 1e-3
        hidden += int(d > 0 and d < q[2] - margin_m)
    return hidden / max(1, n)


def evaluate_sensors(model: PixelModel, dataset: Dataset, jobs: list[tuple[str, int]], progress: bool = True,
                     threads: int = 2) -> tuple[dict, dict]:
    """Per sensor the FrameRecords of the baseline on the (sequence, frame) jobs, and per
    sensor the occluded share per job."""
    from voxmocap.evaluation.evaluate import FrameRecord

    seqs = {n: dataset.sequence(n) for n in sorted({s for s, _ in jobs})}
    dataset.backgrounds()
    bar = Progress(len(jobs), "baseline", enabled=progress)

    def one(job):
        name, f = job
        seq = seqs[name]
        truth = seq.joints_m[f]
        depths = seq.depth(f)
        masks = person_masks(dataset, depths, None if np.isnan(truth).any() else _pelvis(truth))
        out = []
        for s, sensor in enumerate(dataset.rig.sensors):
            modes, timings = model.modes(sensor, depths[s], masks[s], num_threads=1)
            est = model.push_back(sensor, modes)
            occ = occluded_share(sensor, depths[s], truth) if not np.isnan(truth).all() else np.nan
            out.append((FrameRecord(name, f, truth, est, timings), occ))
        return out

    records = {s.name: [] for s in dataset.rig.sensors}
    occlusion = {s.name: [] for s in dataset.rig.sensors}
    with ThreadPoolExecutor(max_workers=threads) as pool:
        for res in pool.map(one, jobs):
            for sensor, (rec, occ) in zip(dataset.rig.sensors, res):
                records[sensor.name].append(rec)
                occlusion[sensor.name].append(occ)
            bar.update()
    bar.close()
    return records, occlusion


def _occlusion_summary(errors: np.ndarray, shares: np.ndarray) -> dict:
    out = {}
    for name, lo, hi in OCCLUSION_BINS:
        sel = (shares >= lo) & (shares < hi)
        if np.any(sel):
            out[name] = Summary.of(errors[sel]).to_dict()
    return out


def add_baseline_to_results(results: dict, model: PixelModel, dataset: Dataset, fused_evaluation=None,
                            frame_step: int = 1, progress: bool = True) -> dict:
    """Evaluates every sensor alone on the fused evaluation's frames (or every frame_step-th
    frame without one) and fills results["baseline"]:
      per_sensor[sensor]: a summary like Evaluation.summary(), orientation to that sensor,
                          plus by_occlusion (share of true joints hidden from that sensor);
      fused_by_orientation[o]: on the (frame, sensor) pairs where the subject shows view o to
                          the sensor: fused (the fused method's mAP on those frames), single
                          (each sensor's own estimate on its pairs, pooled) and best_single
                          (the best one sensor's mAP on its frames of that view);
      fused_by_occlusion[bin]: the same by the occluded share."""
    from voxmocap.evaluation.evaluate import Evaluation

    if fused_evaluation is not None:
        fused_records = [r for r in fused_evaluation.records]
        jobs = [(r.sequence, r.frame) for r in fused_records]
    else:
        fused_records = None
        jobs = [(s.name, f) for s in dataset.sequences() if s.joints_m is not None
                for f in range(0, s.num_frames, frame_step)]
    records, occlusion = evaluate_sensors(model, dataset, jobs, progress)
    centres = {s.name: np.asarray(s.centre_m) for s in dataset.rig.sensors}
    per_sensor = {}
    errors = {}
    orient = {}
    for name, recs in records.items():
        ev = Evaluation(f"single {name}", recs, name, centres)
        summary = ev.summary()
        errs = ev.errors()
        occ = np.asarray(occlusion[name], dtype=float)
        summary["by_occlusion"] = _occlusion_summary(errs, occ)
        summary["occluded_share_mean"] = round(float(np.nanmean(occ)), 4) if np.any(np.isfinite(occ)) else None
        per_sensor[name] = summary
        errors[name] = errs
        orient[name] = ev.orientations()
    baseline = {"method": "depth-pixel forest (Shotton et al. 2011), each sensor alone", "per_sensor": per_sensor,
                "model": {"joint_offsets_m": {j: round(float(v), 4) for j, v in zip(JOINT_NAMES, model.joint_offsets_m)},
                          **{k: model.provenance.get(k) for k in ("images", "pixels", "train_s")}}}
    if fused_records is not None and fused_records:
        fused_err = joint_errors(np.stack([r.estimate_m for r in fused_records]),
                                 np.stack([r.truth_m for r in fused_records]))
        by_o = {}
        for o in ORIENTATIONS:
            fused_rows, single_rows, per = [], [], {}
            for name in records:
                sel = orient[name] == o
                if np.any(sel):
                    fused_rows.append(fused_err[sel])
                    single_rows.append(errors[name][sel])
                    per[name] = mean_average_precision(errors[name][sel])
            if fused_rows:
                best = max(per, key=lambda k: per[k] if np.isfinite(per[k]) else -1)
                by_o[o] = {"pairs": int(sum(len(r) for r in fused_rows)),
                           "fused": round(mean_average_precision(np.concatenate(fused_rows)), 4),
                           "single": round(mean_average_precision(np.concatenate(single_rows)), 4),
                           "best_single": round(per[best], 4), "best_sensor": best,
                           "per_sensor": {k: round(v, 4) for k, v in per.items()}}
        baseline["fused_by_orientation"] = by_o
        by_occ = {}
        for bin_name, lo, hi in OCCLUSION_BINS:
            fused_rows, single_rows = [], []
            for name in records:
                occ = np.asarray(occlusion[name], dtype=float)
                sel = (occ >= lo) & (occ < hi)
                if np.any(sel):
                    fused_rows.append(fused_err[sel])
                    single_rows.append(errors[name][sel])
            if fused_rows:
                by_occ[bin_name] = {"pairs": int(sum(len(r) for r in fused_rows)),
                                    "fused": round(mean_average_precision(np.concatenate(fused_rows)), 4),
                                    "single": round(mean_average_precision(np.concatenate(single_rows)), 4)}
        baseline["fused_by_occlusion"] = by_occ
    results["baseline"] = baseline
    return results
