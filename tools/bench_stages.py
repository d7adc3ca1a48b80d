#!/usr/bin/env python3
"""Per-stage times of two builds of voxmocap-capture on the same dataset, alternated in one run.

Each round runs the candidate and the baseline executable (for example a build of the previous
commit) over every frame set of the dataset's sequences, as fast as possible, and reads the
stage means from their --summary-json; the report gives per stage the median over rounds of
each build and their ratio (candidate / baseline). Alternating the two in one run is what
makes the ratio worth quoting on a machine whose load changes. Both must give the same
skeletons for the ratio to mean a speed-up: --check compares their JSON lines (joints to
--atol metres; the default 0 demands the same bytes of every position).

    python tools/bench_stages.py --candidate build/ctest/bin/voxmocap-capture \\
        --baseline /tmp/base/bin/voxmocap-capture --dataset DEMO/test --model DEMO/model.vxf \\
        [--sequences 3] [--rounds 3] [--threads 2] [--pipeline-workers 1] [--check] [--atol 0]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import subprocess
import tempfile
from pathlib import Path

STAGES = ("segment", "carve", "turn", "classify", "joints", "total")


def run_once(executable: str, dataset: Path, model: Path, sequence: str, threads: int, workers: int, work: Path,
             tag: str):
    out, summary = work / f"{tag}-{sequence}.jsonl", work / f"{tag}-{sequence}.json"
    cmd = [executable, "--model", str(model), "--source", str(dataset), "--sequence", sequence,
           "--as-fast-as-possible", "--quiet", "--out", str(out), "--summary-json", str(summary),
           "--pipeline-workers", str(workers)]
    if threads:
        cmd += ["--threads", str(threads)]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    s = json.loads(summary.read_text())
    return s["processed"], s["stage_ms"], out.read_text().splitlines()


def joints_of(line: str) -> list:
    d = json.loads(line)
    return [(p["id"], name, xyz) for p in d["persons"] for name, xyz in sorted(p["joints"].items())]


def compare_lines(a: list[str], b: list[str], atol: float) -> float:
    """The largest joint difference (m) between two runs' lines; exits when they disagree on
    frame sets, people or found joints, or differ by more than atol."""
    if len(a) != len(b):
        raise SystemExit(f"bench_stages: {len(a)} lines against {len(b)}")
    worst = 0.0
    for la, lb in zip(a, b):
        ja, jb = joints_of(la), joints_of(lb)
        if [(i, n, x is None) for i, n, x in ja] != [(i, n, y is None) for i, n, y in jb]:
            raise SystemExit("bench_stages: the two builds found different people or joints")
        for (_, _, x), (_, _, y) in zip(ja, jb):
            if x is not None:
                worst = max(worst, max(abs(u - v) for u, v in zip(x, y)))
    if worst > atol:
        raise SystemExit(f"bench_stages: joints differ by {worst * 1000:.3f} mm (> --atol {atol} m)")
    return worst


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--candidate", required=True, help="the voxmocap-capture build to measure")
    ap.add_argument("--baseline", required=True, help="the voxmocap-capture build to compare with")
    ap.add_argument("--dataset", required=True, type=Path)
    ap.add_argument("--model", required=True, type=Path)
    ap.add_argument("--sequences", type=int, default=3, help="the dataset's first N sequences")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--threads", type=int, default=0, help="the pipeline's threads (0: every core)")
    ap.add_argument("--pipeline-workers", type=int, default=1,
                    help="frame sets in flight (default 1: with two, each set's stages share the cores with "
                         "another's and its stage times double)")
    ap.add_argument("--check", action="store_true", help="fail unless both give the same skeletons")
    ap.add_argument("--atol", type=float, default=0.0, help="--check's joint tolerance (m)")
    args = ap.parse_args()

    sequences = [s["name"] for s in json.loads((args.dataset / "dataset.json").read_text())["sequences"]]
    sequences = sequences[: args.sequences]
    per_round = {"candidate": {k: [] for k in STAGES}, "baseline": {k: [] for k in STAGES}}
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for r in range(args.rounds):
            # Alternate which build goes first, so neither always meets a warm or a cold cache.
            order = ("candidate", "baseline") if r % 2 == 0 else ("baseline", "candidate")
            lines = {}
            for tag in order:
                exe = args.candidate if tag == "candidate" else args.baseline
                sums = {k: 0.0 for k in STAGES}
                count = 0
                lines[tag] = []
                for seq in sequences:
                    n, stage_ms, seq_lines = run_once(exe, args.dataset, args.model, seq, args.threads, args.pipeline_workers,
                                                           work, tag)
                    for k in STAGES:
                        sums[k] += stage_ms[k] * n
                    count += n
                    lines[tag] += seq_lines
                for k in STAGES:
                    per_round[tag][k].append(sums[k] / max(count, 1))
            if args.check and r == 0:
                worst = compare_lines(lines["candidate"], lines["baseline"], args.atol)
                print(f"same skeletons: {len(lines['candidate'])} lines, joints within {worst * 1000:.3f} mm")
    print(f"{len(sequences)} sequences x {args.rounds} rounds; stage means a frame set (ms), median over rounds")
    print(f"{'stage':>9} {'baseline':>9} {'candidate':>9} {'ratio':>6}")
    for k in STAGES:
        b, c = statistics.median(per_round["baseline"][k]), statistics.median(per_round["candidate"][k])
        ratio = c / b if b > 0 else math.nan
        print(f"{k:>9} {b:9.1f} {c:9.1f} {ratio:6.2f}")


if __name__ == "__main__":
    main()
