"""Benchmark: carving a body-sized grid (2.0 x 1.0 x 1.0 m at 1 cm) from 3 sensors at 640x480.

Prints the median time per frame set of voxmocap's carver, of its reference carver, and
of Open3D's VoxelGrid.carve_depth_map + carve_silhouette on the same grid and images,
all measured in this run, and their ratios.

    python tools/bench_carve.py [--repeats 50] [--threads 0]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from voxmocap import _core
from voxmocap.io.rig import ring_rig
from voxmocap.studio.scenes import render_rig, room, stand_in_person


def median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=50)
    parser.add_argument("--open3d-repeats", type=int, default=3)
    parser.add_argument("--threads", type=int, default=0, help="carver threads, 0 = every core")
    args = parser.parse_args()

    rig = ring_rig(num_sensors=3, radius_m=2.6, height_m=1.3, seed=0)
    empty = render_rig(rig, room())
    backgrounds = [d for d, _ in empty]
    person = stand_in_person(0.0, 0.0, 20)
    frames = render_rig(rig, room() + person.solids)
    depths = [d for d, _ in frames]
    seg = _core.segment_frame_set(rig, depths, backgrounds)
    labels = [np.array(l) for l in seg.labels]
    assert len(seg.persons) == 1, "the benchmark scene should hold one person"

    # 1.0 x 1.0 m on the floor, 2.0 m high, centred on the person.
    grid = _core.GridSpec([-0.5, -0.5, 0.0], [100, 100, 200], 0.01)
    config = _core.CarveConfig()
    config.num_threads = args.threads

    ours = _core.carve(rig, depths, labels, 1, grid, config)
    t_ours = median_time(lambda: _core.carve(rig, depths, labels, 1, grid, config), args.repeats)
    t_ref = median_time(lambda: _core.carve(rig, depths, labels, 1, grid, config, reference=True), 3)
    ref = _core.carve(rig, depths, labels, 1, grid, config, reference=True)
    assert np.array_equal(ours.occupancy, ref.occupancy), "fast and reference carvers disagree"

    print(f"grid: {grid.size_vox[0]}x{grid.size_vox[1]}x{grid.size_vox[2]} = {grid.num_voxels} voxels at 1 cm, "
          f"3 sensors at 640x480; {ours.num_occupied} voxels survive")
    print(f"voxmocap carve        median {1e3 * t_ours:8.2f} ms per frame set ({args.repeats} runs)")
    print(f"voxmocap reference    median {1e3 * t_ref:8.2f} ms per frame set (3 runs)")

    try:
        import open3d as o3d
    except ImportError:
        print("open3d is not installed (pip install open3d): no comparison")
        return

    params = []
    for sensor in rig.sensors:
        k = sensor.intrinsics
        p = o3d.camera.PinholeCameraParameters()
        p.intrinsic = o3d.camera.PinholeCameraIntrinsic(k.width, k.height, k.fx, k.fy, k.cx, k.cy)
        p.extrinsic = np.asarray(sensor.camera_from_world)
        params.append(p)
    depth_images = [o3d.geometry.Image((d.astype(np.float32) / 1000.0)) for d in depths]
    masks = [o3d.geometry.Image((l == 1).astype(np.float32)) for l in labels]
    size = np.asarray(grid.size_vox) * grid.voxel_size_m

    def open3d_carve():
        vg = o3d.geometry.VoxelGrid.create_dense(
            np.asarray(grid.origin_m), np.zeros(3), grid.voxel_size_m, size[0], size[1], size[2])
        for d, m, p in zip(depth_images, masks, params):
            vg.carve_depth_map(d, p, keep_voxels_outside_image=True)
            vg.carve_silhouette(m, p, keep_voxels_outside_image=True)
        return vg

    vg = open3d_carve()
    t_o3d = median_time(open3d_carve, args.open3d_repeats)
    n_o3d = len(vg.get_voxels())
    print(f"open3d carve          median {1e3 * t_o3d:8.2f} ms per frame set ({args.open3d_repeats} runs), "
          f"{n_o3d} voxels survive (it tests voxel corners, not centres)")
    print(f"ratio open3d / voxmocap: {t_o3d / t_ours:.0f}x")


if __name__ == "__main__":
    main()
