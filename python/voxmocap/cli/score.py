"""`voxmocap score SKELETONS DATASET`: a skeleton stream (live capture's JSON Lines, or
`voxmocap evaluate --save-skeletons`) scored against the dataset's true joints, frame by
frame at the lines' timestamps, with a report."""

from __future__ import annotations

import argparse


def add_parser(sub) -> None:
    p = sub.add_parser("score", help="score a skeleton stream (JSON Lines) against a dataset's true joints",
                       description=__doc__)
    p.add_argument("skeletons", help="JSON Lines file of frame sets")
    p.add_argument("dataset", help="the dataset folder the skeletons were captured from")
    p.add_argument("--sequence", help="the sequence of lines that do not name one (default: the dataset's first)")
    p.add_argument("--report", default="report", help="report folder")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from voxmocap.evaluation.report import print_summary, write_report
    from voxmocap.evaluation.stream_score import score_stream
    from voxmocap.export.stream import read_skeleton_stream
    from voxmocap.io.dataset import Dataset

    stream = read_skeleton_stream(args.skeletons)
    if stream.message:
        print(f"voxmocap score: {stream.message}")
    score = score_stream(stream, Dataset(args.dataset), args.sequence)
    if not score.evaluation.records:
        raise ValueError(f"{args.skeletons}: none of its {score.lines} lines matches a frame of {args.dataset} "
                         f"with true joints (by timestamp)")
    results = {"fused": score.evaluation.summary(),
               "context": {"skeletons": str(args.skeletons), "dataset": str(args.dataset),
                           "coverage": score.coverage()}}
    index = write_report(args.report, results, title="voxmocap: a skeleton stream scored",
                         command=args.command_line, evaluation=score.evaluation)
    print_summary(results)
    c = score.coverage()
    without = sum(c["frames_without_line"].values())
    print(f"scored {c['scored']} of {c['lines']} lines ({c['unmatched_lines']} matched no frame); "
          f"{without} frames of the dataset had no line")
    print(f"report: {index}")
    return 0
