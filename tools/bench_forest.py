#!/usr/bin/env python3
"""Benchmark of the body-part forest.

(a) inference: a carved stand-in person (~100,000 voxels, 3 sensors) through 3 trees of
    depth 20; median milliseconds of model.predict for each occupancy layout and kernel
    (scalar, AVX2 and AVX-512 where the CPU has them), 1 and 2 threads, interleaved, with the load
    average (the budget is 10 ms).
(b) training throughput in samples x candidate features per second, against scikit-learn's
    RandomForestClassifier on the same samples with the same candidate features
    precomputed as columns (the 5-bit codes of the same offset sets), in one run.
(c) threshold vs subset tests: held-out accuracy on the known-answer (box) scenes and the
    body-like scenes, same seeds and budgets.

(e) with --model FILE --dataset DIR: a trained model (the demo's, say) on 70,000 voxels of
    the largest carved person of the dataset's first frames, 1 and 2 threads: the issue's
    70k-voxel target on a really trained forest, not (a)'s stand-in one; the default
    against the scalar kernel on either layout and the vector kernels, interleaved in one run.
(d) with --large DATASET: one tree on at least --large-samples training voxels of a dataset
    folder (carved and labelled as `voxmocap train` does), with the per-level log: the
    seconds a level costs under the level budget (ForestConfig.level_split_samples), and the
    same tree's time extrapolated to more candidates (the split search scales with them,
    the routing of every sample does not).

    PYTHONPATH=<folder with voxmocap and its _core> python tools/bench_forest.py [--quick]
        [--large DATASET --large-samples 10000000 --candidates 100] [--model FILE --dataset DIR]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

from voxmocap import _core
from voxmocap.training.forest import ForestConfig, train_forest

BODY_CLASSES = 12
BOX_CLASSES = 5


def carved_person():
    """Occupancy and voxels of a stand-in person carved from a 3-sensor ring (the solids demo's recipe)."""
    from voxmocap.io.rig import ring_rig
    from voxmocap.studio.scenes import render_rig, room, stand_in_person

    rig = ring_rig(num_sensors=3, radius_m=2.6, height_m=1.3, seed=0)
    backgrounds = [d for d, _ in render_rig(rig, room())]
    person = stand_in_person(0.0, 0.0, 20)
    depths = [d for d, _ in render_rig(rig, room() + person.solids)]
    seg = _core.segment_frame_set(rig, depths, backgrounds)
    carved = _core.carve_persons(rig, depths, [np.array(l) for l in seg.labels], len(seg.persons),
                                 voxel_size_m=0.01, padding_m=0.05)[0]
    return np.ascontiguousarray(carved.occupancy), np.ascontiguousarray(carved.indices)


def bench_inference(repeats: int) -> None:
    print("== (a) inference")
    occupancy, indices = carved_person()
    print(f"carved stand-in: grid {occupancy.shape}, {len(indices)} voxels")
    # A depth-20 forest: body-like scenes, few candidates and small leaves so that it grows deep.
    # 12 classes (the scenes' labels) and the pipeline's NUM_PARTS (wider posterior rows).
    train = [_core.forest_body_scene(300 + i) for i in range(4)]
    for num_classes in (BODY_CLASSES, int(_core.NUM_PARTS)):
        t0 = time.perf_counter()
        model = train_forest(train, ForestConfig(num_trees=3, max_depth=20, num_candidates=40, min_samples_leaf=1,
                                                 subsample_fraction=0.3, num_classes=num_classes, seed=2))
        print(f"model: {model!r}, {num_classes} classes (trained in {time.perf_counter() - t0:.1f} s)")
        ref = model.predict(occupancy, indices, reference=True)
        print(f"  load average before: {os.getloadavg()[0]:.2f} (2-thread numbers mean little above ~0.5)")
        print(f"  default kernel on this CPU: {_core.vector_kernel_name()} (a kernel the CPU lacks runs the next "
              f"one it has: AVX-512, AVX2, scalar)")
        # (layout, kernel): "scalar", or a vector kernel's VectorIsa name.
        variants = [(name, kernel) for name in ("BIT_PACKED", "PADDED_BYTES", "DIRECT")
                    for kernel in (("scalar", "AVX2", "AVX512") if name != "DIRECT" else ("scalar",))]
        for threads in (1, 2):
            # Interleaved, one call of each variant in turn, so that a slow spell of a shared
            # host weighs on all of them alike.
            times = {v: [] for v in variants}
            for _ in range(repeats):
                for name, kernel in variants:
                    vector = kernel != "scalar"
                    isa = getattr(_core.VectorIsa, kernel) if vector else _core.VectorIsa.BEST
                    t0 = time.perf_counter()
                    post, labels = model._core.predict(occupancy, indices, num_threads=threads,
                                                       layout=getattr(_core.GridLayout, name), vector_kernel=vector,
                                                       vector_isa=isa)
                    times[(name, kernel)].append(time.perf_counter() - t0)
                    assert post.tobytes() == ref[0].tobytes() and np.array_equal(labels, ref[1])
            base = statistics.median(times[("PADDED_BYTES", "scalar")])
            for (name, kernel), ts in times.items():
                med = statistics.median(ts)
                print(f"  {name:12s} {kernel:6s} {threads} thread{'s' if threads > 1 else ' '}: "
                      f"median {1e3 * med:6.2f} ms  (min {1e3 * min(ts):.2f}) over {repeats}, "
                      f"{base / med:.2f}x scalar padded bytes")
        print(f"  load average after: {os.getloadavg()[0]:.2f}")
        t0 = time.perf_counter()
        model.predict(occupancy, indices, reference=True)
        print(f"  reference implementation: {1e3 * (time.perf_counter() - t0):.1f} ms")


def bench_training(num_frames: int, num_candidates: int, max_depth: int) -> None:
    print("== (b) training throughput")
    try:
        from sklearn.ensemble import RandomForestClassifier
    except ImportError:
        print("  scikit-learn is not installed (pip install scikit-learn): skipped")
        return
    frames = [_core.forest_body_scene(500 + i) for i in range(num_frames)]
    rng = np.random.default_rng(0)
    # The same samples for both: 15% of each frame's voxels.
    samples = []
    for occ, idx, lab in frames:
        keep = np.sort(rng.choice(len(idx), int(0.15 * len(idx)), replace=False))
        samples.append((occ, np.ascontiguousarray(idx[keep]), np.ascontiguousarray(lab[keep])))
    n = sum(len(l) for _, _, l in samples)
    half = 35
    offsets = rng.integers(-half, half + 1, size=(num_candidates, 15), dtype=np.int32)
    t0 = time.perf_counter()
    x = np.concatenate([_core.voxel_feature_codes(o, i, offsets) for o, i, _ in samples])
    y = np.concatenate([l for _, _, l in samples])
    t_codes = time.perf_counter() - t0
    trees = 2
    print(f"  {n} samples, {num_candidates} candidates a node, {trees} trees, max depth {max_depth}, "
          f"min_samples_leaf 5 (codes for sklearn precomputed in {t_codes:.2f} s, not counted)")

    def ours(max_split_samples, family):
        cfg = ForestConfig(num_trees=trees, max_depth=max_depth, num_candidates=num_candidates, min_samples_leaf=5,
                           subsample_fraction=1.0, max_split_samples=max_split_samples, test_family=family,
                           num_classes=BODY_CLASSES, seed=4)
        levels = []
        t0 = time.perf_counter()
        model = train_forest(samples, cfg, progress=levels.append)
        dt = time.perf_counter() - t0
        # Work actually done: each level's samples x candidates (an upper bound where a node
        # chose on a subset or stopped early).
        work = sum(min(p.level_samples, max_split_samples * p.level_nodes) for p in levels) * num_candidates
        return dt, work, model

    results = {}
    for label, mss, family in (("ours, threshold, all samples", n, "threshold"),
                               ("ours, subset, all samples", n, "subset"),
                               ("ours, subset, <=10000 a node", 10000, "subset")):
        dt, work, model = ours(mss, family)
        results[label] = dt
        print(f"  {label:30s}: {dt:6.2f} s, {work / dt / 1e6:7.1f} M sample-candidates/s, "
              f"{model._core.num_nodes} nodes, depth {model._core.max_depth}")
    clf = RandomForestClassifier(n_estimators=trees, max_depth=max_depth, max_features=None, min_samples_leaf=5,
                                 bootstrap=False, criterion="entropy", n_jobs=2, random_state=0)
    t0 = time.perf_counter()
    clf.fit(x, y)
    dt = time.perf_counter() - t0
    nodes = sum(e.tree_.node_count for e in clf.estimators_)
    depth = max(e.tree_.max_depth for e in clf.estimators_)
    # sklearn looks at the same K columns at every node: the same samples x candidates a level.
    work = n * num_candidates * trees * (depth + 1)
    print(f"  {'sklearn RandomForestClassifier':30s}: {dt:6.2f} s, ~{work / dt / 1e6:6.1f} M sample-candidates/s "
          f"(upper bound), {nodes} nodes, depth {depth}")
    for label, t in results.items():
        print(f"  speed ratio {label} vs sklearn (wall time, same samples/candidates/trees/depth): {dt / t:.2f}x")


def bench_test_families(quick: bool) -> None:
    print("== (c) threshold vs subset tests (held-out accuracy)")
    setups = [("box (known answer)", _core.forest_box_scene, BOX_CLASSES, 10, 4, 300),
              ("body-like", _core.forest_body_scene, BODY_CLASSES, 6 if quick else 12, 4, 100 if quick else 300)]
    for name, gen, classes, n_train, n_test, k in setups:
        train = [gen(100 + i) for i in range(n_train)]
        test = [gen(900 + i) for i in range(n_test)]
        for family in ("threshold", "subset"):
            cfg = ForestConfig(num_trees=3, max_depth=20, num_candidates=k, test_family=family,
                               subsample_fraction=0.3 if classes == BOX_CLASSES else 0.15, num_classes=classes, seed=1)
            t0 = time.perf_counter()
            model = train_forest(train, cfg)
            dt = time.perf_counter() - t0
            acc = np.mean([np.mean(model.predict(o, i)[1] == l) for o, i, l in test])
            print(f"  {name:20s} {family:9s}: accuracy {acc:.4f}, {model._core.num_nodes} nodes, "
                  f"train {dt:.1f} s ({n_train} frames, {k} candidates, window 70)")


def bench_large(dataset: str, samples: int, candidates: int) -> None:
    from voxmocap.io.dataset import Dataset
    from voxmocap.training.train import label_frames

    frames = label_frames(Dataset(dataset))
    voxels = sum(int((f.labels > 0).sum()) for f in frames)
    fraction = min(1.0, samples / max(1, voxels))
    levels = []
    config = ForestConfig(num_trees=1, max_depth=20, num_candidates=candidates, subsample_fraction=fraction, seed=0)
    t0 = time.perf_counter()
    model = train_forest([(f.occupancy, f.indices[f.labels > 0], f.labels[f.labels > 0]) for f in frames], config,
                         progress=lambda p: levels.append((p.depth, p.level_nodes, p.level_samples, p.elapsed_s)))
    seconds = time.perf_counter() - t0
    drawn = levels[0][2]
    print(f"(d) one tree of depth 20 on {drawn:,} samples ({len(frames)} frames, {fraction:.3%} of {voxels:,} voxels), "
          f"{candidates} candidates, level budget {config.level_split_samples:,}: {seconds:.0f} s, {model.metadata['num_nodes']:,} nodes")
    previous = 0.0
    for depth, nodes, level_samples, elapsed in levels:
        print(f"    depth {depth:2d}: {nodes:8,} nodes {level_samples:11,} samples {elapsed - previous:6.1f} s")
        previous = elapsed


def bench_trained_model(model_path: str, dataset: str, voxels: int = 70_000, repeats: int = 15) -> None:
    from voxmocap.io.dataset import Dataset
    from voxmocap.io.model_file import load_forest
    from voxmocap.training.train import label_frames

    model = load_forest(model_path)
    ds = Dataset(dataset)
    frames = label_frames(ds, sequences=ds.sequence_names[:3], frame_step=10, progress=False)
    if not frames:
        print("(e) no carved person in the dataset's first sequences: skipped")
        return
    f = max(frames, key=lambda fr: len(fr.indices))
    pick = np.linspace(0, len(f.indices) - 1, min(voxels, len(f.indices))).astype(int)
    indices = np.ascontiguousarray(f.indices[pick])
    print(f"(e) {model!r} on {len(indices):,} voxels of a carved person ({len(f.indices):,} in all), "
          f"load average {os.getloadavg()[0]:.2f}")
    ref = f.position_reference if model.uses_position else None
    expect = model._core.predict(f.occupancy, indices, reference=True, position_reference=ref)
    # The default (bit-packed copy, the vector kernel where the CPU has it) against the
    # scalar kernel on either layout (the kernel any CPU has), interleaved.
    variants = {"default": {}, "scalar padded bytes": {"layout": _core.GridLayout.PADDED_BYTES, "vector_kernel": False},
                "scalar bit-packed": {"layout": _core.GridLayout.BIT_PACKED, "vector_kernel": False},
                "AVX2 bit-packed": {"layout": _core.GridLayout.BIT_PACKED, "vector_isa": _core.VectorIsa.AVX2},
                "AVX-512 bit-packed": {"layout": _core.GridLayout.BIT_PACKED, "vector_isa": _core.VectorIsa.AVX512}}
    for threads in (1, 2):
        times = {k: [] for k in variants}
        for _ in range(repeats):
            for name, kw in variants.items():
                t0 = time.perf_counter()
                post, _ = model._core.predict(f.occupancy, indices, num_threads=threads, position_reference=ref, **kw)
                times[name].append(time.perf_counter() - t0)
                assert post.tobytes() == expect[0].tobytes()
        med = {k: statistics.median(v) for k, v in times.items()}
        base = med["scalar padded bytes"]
        print(f"    {threads} thread{'s' if threads > 1 else ' '}, median over {repeats} (x: scalar padded bytes' "
              f"time over its): " + ", ".join(f"{k} {1e3 * v:.1f} ms {base / v:.2f}x" for k, v in med.items()))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="smaller training runs")
    ap.add_argument("--skip", default="", help="comma list of a,b,c to skip")
    ap.add_argument("--large", default="", help="(d): a dataset folder to train one large tree on")
    ap.add_argument("--large-samples", type=int, default=10_000_000)
    ap.add_argument("--candidates", type=int, default=100, help="(d): candidates per node")
    ap.add_argument("--model", default="", help="(e): a trained voxel model file")
    ap.add_argument("--dataset", default="", help="(e): a dataset folder to carve a person from")
    args = ap.parse_args()
    skip = set(args.skip.split(",")) - {""}
    print(f"voxmocap forest benchmark, {os.cpu_count()} cores")
    if "a" not in skip:
        bench_inference(repeats=30)
    if "b" not in skip:
        bench_training(num_frames=3 if args.quick else 6, num_candidates=50 if args.quick else 100, max_depth=20)
    if "c" not in skip:
        bench_test_families(args.quick)
    if args.large:
        bench_large(args.large, args.large_samples, args.candidates)
    if args.model or args.dataset:
        if not (args.model and args.dataset):
            ap.error("(e) needs both --model and --dataset")
        bench_trained_model(args.model, args.dataset, repeats=30)


if __name__ == "__main__":
    main()
