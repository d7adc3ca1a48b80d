"""`voxmocap capture --model MODEL [--rig RIG] [--source ...] ...`: live capture, the same
C++ loop as the `voxmocap-capture` executable (voxmocap._core.run_capture), with the same
options, for users who drive it from Python."""

from __future__ import annotations

import argparse
import json
import signal
import sys


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("capture", help="live capture: depth streams in, skeleton lines (JSON Lines, UDP) out",
                              description=__doc__)
    p.add_argument("--model", required=True, help="a voxel model (voxmocap train; the demo writes one)")
    p.add_argument("--rig", default="", help="rig.json; needed for devices, else the folder's own unless given")
    p.add_argument("--source", default="devices", help="'devices' (OpenNI2), a recording folder or a dataset folder")
    p.add_argument("--sequence", default="", help="a dataset's sequence (default: its first)")
    p.add_argument("--background", default="",
                   help="the empty scene: N frame sets learnt at the start, or a recording or dataset folder "
                        "(default: a dataset's own background frames, else 30 frame sets)")
    p.add_argument("--record", default="", help="also record the devices' raw streams (.oni) into this folder")
    p.add_argument("--out", default=None, help="JSON Lines output, '-' for standard output "
                                               "(default: skeletons.jsonl unless --udp is given)")
    p.add_argument("--udp", default="", metavar="HOST:PORT", help="also send each line as a UDP datagram there")
    p.add_argument("--seconds", type=float, default=0.0, help="stop after this long (default: the source's end)")
    p.add_argument("--frames", type=int, default=0, help="stop after this many frame sets")
    pace = p.add_mutually_exclusive_group()
    pace.add_argument("--realtime", action="store_true",
                      help="the sensors' pace; frame sets the pipeline has no time for are skipped (default)")
    pace.add_argument("--as-fast-as-possible", action="store_true",
                      help="every frame set processed; recordings, folders and simulated sensors wait")
    p.add_argument("--voxel-size", type=float, default=0.0, help="the grid to carve: must be the model's")
    p.add_argument("--threads", type=int, default=0,
                   help="each pipeline thread's threads (default: every core)")
    p.add_argument("--pipeline-workers", type=int, default=2, metavar="N",
                   help="pipeline threads: when one falls behind the sensors, the next frame set starts beside "
                        "it on the cores it leaves idle (default 2)")
    p.add_argument("--heading-search", choices=["adaptive", "full", "light"], default="adaptive",
                   help="how a person's heading is searched from the frame set before: 'full' weighs the model's "
                        "axes (a spinning dancer is followed), 'light' the earlier axis alone (a few ms a frame set "
                        "cheaper), 'adaptive' full unless frame sets are being skipped, then light for a few "
                        "seconds (default)")
    p.add_argument("--status-interval", type=int, default=1000, help="ms between status lines")
    p.add_argument("--summary-json", help="write the run's summary as JSON")
    view = p.add_mutually_exclusive_group()
    view.add_argument("--rerun", action="store_true",
                      help="show the skeletons live in a rerun viewer (pip 'voxmocap[viewer]')")
    view.add_argument("--save-rrd", "--save", metavar="FILE.rrd", help="write what --rerun would show into a .rrd file")
    p.add_argument("--view-every", type=int, default=None, metavar="N",
                   help="with --rerun or --save-rrd: draw the depth clouds and voxels of every Nth frame set "
                        "(skeletons: every one); the viewer runs on the pipeline's thread, so a larger N keeps "
                        "capture faster")
    p.set_defaults(func=run)


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt


def run(args: argparse.Namespace) -> int:
    from voxmocap import _core

    if not hasattr(_core, "run_capture"):
        raise RuntimeError("this build of voxmocap has no capture (OpenNI2 was not found when it was built)")
    if args.view_every is not None and not (args.rerun or args.save_rrd):
        raise ValueError("--view-every needs --rerun or --save-rrd")
    if args.view_every is not None and args.view_every < 1:
        raise ValueError("--view-every must be at least 1")
    out = args.out if args.out is not None else ("" if args.udp else "skeletons.jsonl")
    tty = sys.stderr.isatty()

    def on_status(status: dict) -> None:
        for w in status["warnings"]:
            print(("\n" if tty else "") + f"warning: {w}", file=sys.stderr)
        if not args.quiet:
            print(("\r" + status["line"] + "\033[K") if tty else status["line"], end="" if tty else "\n",
                  file=sys.stderr, flush=True)

    def on_log(line: str) -> None:
        print(line, file=sys.stderr)

    viewer = None
    if args.rerun or args.save_rrd:
        from voxmocap.viewer.live import LiveSkeletonView

        viewer = LiveSkeletonView(_viewer_rig(args), save=args.save_rrd, detail_every=args.view_every or 1)
    # SIGTERM stops it as Ctrl-C does: the loop sees the interrupt, closes its files, returns.
    previous = signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        summary = _core.run_capture(args.model, rig=args.rig, source=args.source, sequence=args.sequence,
                                    background=args.background, record=args.record, out=out, udp=args.udp,
                                    seconds=args.seconds, max_frame_sets=args.frames,
                                    realtime=not args.as_fast_as_possible, voxel_size_m=args.voxel_size,
                                    threads=args.threads, status_interval_ms=args.status_interval,
                                    on_status=on_status, on_log=on_log,
                                    on_frame_set=viewer.frame_set if viewer is not None else None,
                                    keep_voxels=viewer is not None, pipeline_workers=args.pipeline_workers,
                                    heading_search=args.heading_search)
    finally:
        signal.signal(signal.SIGTERM, previous)
        if viewer is not None:
            viewer.close()
    if tty and not args.quiet:
        print(file=sys.stderr)
    print(format_summary(summary), file=sys.stderr)
    if args.summary_json:
        with open(args.summary_json, "w", encoding="utf-8") as f:
            json.dump(summary, f, indent=2)
    return 1 if summary["stop_reason"] == "outputs failed" else 0


def _viewer_rig(args: argparse.Namespace):
    """The rig whose sensors the viewer draws: --rig, else the source folder's own, else none."""
    from pathlib import Path

    from voxmocap import _core

    for path in (args.rig, str(Path(args.source) / "rig.json") if args.source != "devices" else ""):
        if path and Path(path).is_file():
            return _core.Rig.load(path)
    return None


def format_summary(s: dict) -> str:
    lat, st = s["latency_ms"], s["stage_ms"]

    def ms(v):
        return "n/a" if v is None else f"{v:.1f}"

    lines = [f"capture stopped ({s['stop_reason']}) after {s['elapsed_s']:.1f} s",
             f"  frame sets: {s['frame_sets']} formed, {s['processed']} processed ({s['incomplete']} without every "
             f"sensor), {s['skipped']} skipped (pipeline busy), {s['pipeline_errors']} failed",
             f"  lines: {s['lines_written']} written, {s['lines_dropped']} dropped",
             *([f"  heading: {s['light_heading']} frame sets followed on the earlier axis alone, the pipeline being "
                "behind (--heading-search)"] if s.get("light_heading") else []),
             "  per frame set (mean): " + ", ".join(f"{k} {ms(st[k])}" for k in st) + " ms",
             f"  latency: median {ms(lat['median'])}, p99 {ms(lat['p99'])}, max {ms(lat['max'])} ms"]
    for e in s["sensors"]:
        lines.append(f"  {e['name']}: {e['received']} received, {e['delivered']} delivered, "
                     f"{e['dropped_queue'] + e['gaps']} dropped, {e['late'] + e['duplicate']} late, "
                     f"{e['losses']} losses, {e['reconnects']} reconnects")
    lines += [f"  event at {e['time_s']:.3f} s: {e['sensor']} {e['kind']} ({e['detail']})" for e in s["events"]]
    lines += [f"  warning: {w}" for w in s["warnings"]]
    return "\n".join(lines)
