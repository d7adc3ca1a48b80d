"""`voxmocap demo --solids`: segmentation and carving alone, on analytic solids.

Renders a room seen by a ring of Xtion-class sensors, learns its background, puts two
people-sized stand-ins in it, segments and carves them, and reports what it found against
the known geometry (the volumes are exact, so the carving can be checked against them)."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from voxmocap import _core
from voxmocap.io.rig import ring_rig
from voxmocap.studio.scenes import render_rig, room, stand_in_person


@dataclass
class FoundPerson:
    id: int
    centroid_m: np.ndarray
    num_voxels: int
    volume_m3: float
    true_volume_m3: float
    covered_fraction: float  # share of the true solid's voxels that the carving kept


def run_solids_demo(num_sensors: int = 3, seed: int = 0, print_fn=print) -> list[FoundPerson]:
    rig = ring_rig(num_sensors=num_sensors, radius_m=2.6, height_m=1.3, jitter_m=0.05, seed=seed)
    background_solids = room()
    print_fn(f"rig: {num_sensors} sensors on a 2.6 m ring; room with floor, walls and a chair")

    t0 = time.perf_counter()
    backgrounds = []
    for depth, _ in render_rig(rig, background_solids):
        model = _core.BackgroundModel(depth.shape[1], depth.shape[0])
        model.add(depth)
        model.finalize()
        backgrounds.append(np.array(model.depth_mm))

    people = [stand_in_person(-0.6, 0.1, 20), stand_in_person(0.65, -0.2, 21, height_m=1.62)]
    frames = render_rig(rig, background_solids + [s for p in people for s in p.solids])
    depths = [d for d, _ in frames]
    t_render = time.perf_counter() - t0

    t0 = time.perf_counter()
    seg = _core.segment_frame_set(rig, depths, backgrounds)
    t_segment = time.perf_counter() - t0
    labels = seg.labels
    print_fn(f"segmentation: {len(seg.persons)} person(s) in view")

    t0 = time.perf_counter()
    results = _core.carve_persons(rig, depths, labels, len(seg.persons), voxel_size_m=0.01, padding_m=0.05)
    t_carve = time.perf_counter() - t0

    found = []
    for person, carved in zip(seg.persons, results):
        centres = carved.centres_m
        # Compare with the stand-in nearest the centroid (on the floor plane).
        truth = min(people, key=lambda p: np.hypot(*(np.subtract(p.centre_xy_m, person.centroid_m[:2]))))
        vox_vol = carved.grid.voxel_size_m ** 3
        inside_truth = _true_voxel_count(truth, carved.grid)
        kept = int(np.count_nonzero(truth.contains(centres.astype(np.float64)))) if len(centres) else 0
        found.append(FoundPerson(
            id=person.id,
            centroid_m=np.asarray(person.centroid_m),
            num_voxels=carved.num_occupied,
            volume_m3=carved.num_occupied * vox_vol,
            true_volume_m3=truth.volume_m3,
            covered_fraction=kept / max(1, inside_truth),
        ))

    print_fn("")
    print_fn("person  centroid (m)            voxels   volume (l)  true (l)  true voxels kept")
    for f in found:
        c = f.centroid_m
        print_fn(f"{f.id:>6}  ({c[0]:+.2f}, {c[1]:+.2f}, {c[2]:.2f})  {f.num_voxels:>9}"
                 f"  {f.volume_m3 * 1e3:>10.1f}  {f.true_volume_m3 * 1e3:>8.1f}  {100 * f.covered_fraction:>15.1f}%")
    print_fn("")
    print_fn(f"times: render {1e3 * t_render:.0f} ms (with background), segment {1e3 * t_segment:.1f} ms, "
             f"carve {1e3 * t_carve:.1f} ms for {len(found)} grid(s)")
    print_fn("The visual hull of a few views exceeds the solids; more sensors tighten it.")
    return found


def _true_voxel_count(stand_in, grid) -> int:
    n = np.asarray(grid.size_vox)
    idx = np.stack(np.meshgrid(*[np.arange(k) for k in n], indexing="ij"), -1).reshape(-1, 3)
    centres = np.asarray(grid.origin_m) + (idx + 0.5) * grid.voxel_size_m
    return int(np.count_nonzero(stand_in.contains(centres)))
