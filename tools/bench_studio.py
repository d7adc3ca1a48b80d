"""Benchmark of the studio: posing anny, rendering 3 sensors at 640x480 over the room, and
the sensor model, per frame set; rendering alone too. Compared in the same run with
ray casting the same body-free room (the analytic renderer), the alternative that needs
no rasteriser.

    python tools/bench_studio.py [--frames 120]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from voxmocap import _core
from voxmocap.io.rig import ring_rig
from voxmocap.studio.scenes import render_rig, room
from voxmocap.studio.body import StudioBody
from voxmocap.studio.pose_sampler import sample_poses
from voxmocap.studio.retarget import load_anny_model


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--frames", type=int, default=120)
    parser.add_argument("--batch", type=int, default=60, help="frames posed per anny call")
    args = parser.parse_args()

    rig = ring_rig(3, radius_m=2.7, height_m=1.3, seed=0)
    backgrounds = render_rig(rig, room())
    body = StudioBody.create({"gender": 0.3, "height": 0.6}, model=load_anny_model())
    poses = sample_poses(args.frames, np.random.default_rng(0), body.body, area_half_extent_m=0.3)
    noise = _core.SensorModelConfig() if hasattr(_core, "SensorModelConfig") else None

    t0 = time.perf_counter()
    vertices = []
    for start in range(0, args.frames, args.batch):
        vertices.append(body.pose(poses.select_frames(np.arange(start, min(args.frames, start + args.batch))))["vertices"])
    vertices = np.concatenate(vertices)
    t_pose = (time.perf_counter() - t0) / args.frames

    render_times, noise_times = [], []
    for f in range(args.frames):
        mesh = [(vertices[f], body.faces, body.face_parts, 1)]
        t0 = time.perf_counter()
        depths = [r[0] for r in _core.render_meshes_rig(rig, mesh, backgrounds)]
        t1 = time.perf_counter()
        if noise is not None:
            _core.apply_sensor_model_rig(rig, depths, noise, [3 * f, 3 * f + 1, 3 * f + 2])
        t2 = time.perf_counter()
        render_times.append(t1 - t0)
        noise_times.append(t2 - t1)
    t_render = statistics.median(render_times)
    t_noise = statistics.median(noise_times)

    scene = _core.AnalyticScene(room())
    t0 = time.perf_counter()
    for _ in range(5):
        for s in rig.sensors:
            scene.render(s, 8.0)
    t_raycast_room = (time.perf_counter() - t0) / 5

    total = t_pose + t_render + t_noise
    print(f"3 sensors at 640x480, anny body ({body.num_vertices} vertices, {len(body.faces)} triangles), "
          f"{args.frames} random poses")
    print(f"pose (batches of {args.batch})   {1e3 * t_pose:7.2f} ms per frame")
    print(f"render 3 sensors           {1e3 * t_render:7.2f} ms per frame set  -> {1 / t_render:6.0f} frame sets/s")
    print(f"sensor model 3 sensors     {1e3 * t_noise:7.2f} ms per frame set" + ("" if noise else " (not built)"))
    print(f"pose + render + noise      {1e3 * total:7.2f} ms per frame set  -> {1 / total:6.0f} frame sets/s")
    print(f"for comparison: ray casting the empty room into 3 sensors {1e3 * t_raycast_room:.1f} ms "
          f"({t_raycast_room / t_render:.1f}x the rasterised body over the cached room)")


if __name__ == "__main__":
    main()
