"""The evaluation report: a markdown page with PNG plots and the figures as JSON."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from voxmocap.io.files import write_json_atomic, write_text_atomic

from voxmocap.evaluation.metrics import CURVE_D_M, ORIENTATIONS
from voxmocap.skeleton import JOINT_NAMES, PART_NAMES


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_map_curves(curves: dict[str, list], path: Path, title: str) -> None:
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 4), dpi=100)
    for label, curve in curves.items():
        ax.plot(100 * CURVE_D_M, [np.nan if v is None else v for v in curve], label=label, lw=2)
    ax.axvline(10, color="grey", ls=":", lw=1)
    ax.set_xlabel("distance threshold D (cm)")
    ax.set_ylabel("mAP")
    ax.set_ylim(0, 1)
    ax.set_xlim(0, 20)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def plot_per_joint(values: dict[str, dict], path: Path, ylabel: str) -> None:
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 3.5), dpi=100)
    width = 0.8 / max(1, len(values))
    x = np.arange(len(JOINT_NAMES))
    for i, (label, per_joint) in enumerate(values.items()):
        ys = [np.nan if per_joint.get(j) is None else per_joint[j] for j in JOINT_NAMES]
        ax.bar(x + i * width, ys, width, label=label)
    ax.set_xticks(x + 0.4 - width / 2, JOINT_NAMES, rotation=45, ha="right", fontsize=8)
    ax.set_ylabel(ylabel)
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def plot_confusion(confusion: np.ndarray, path: Path) -> None:
    plt = _plt()
    c = np.asarray(confusion, dtype=np.float64)[1:, 1:]
    rows = c.sum(axis=1, keepdims=True)
    norm = np.divide(c, rows, out=np.zeros_like(c), where=rows > 0)
    fig, ax = plt.subplots(figsize=(8, 7), dpi=100)
    ax.imshow(norm, vmin=0, vmax=1, cmap="viridis")
    names = PART_NAMES[1:]
    ax.set_xticks(range(len(names)), names, rotation=90, fontsize=7)
    ax.set_yticks(range(len(names)), names, fontsize=7)
    ax.set_xlabel("predicted part")
    ax.set_ylabel("true part (propagated from the joints)")
    ax.set_title("per-voxel confusion, row-normalised")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


# ----------------------------------------------------------------------------------------
# Per-frame figures: how far confidence can be trusted, the worst frames, error over time

RELIABILITY_BINS = 10
WITHIN_M = 0.10


def reliability_table(confidence: np.ndarray, errors_m: np.ndarray, bins: int = RELIABILITY_BINS) -> dict:
    """Joint confidence against correctness: per confidence bin (equal widths over [0, 1]),
    how many found joints fall in it, their mean confidence and the share within 10 cm.
    errors_m as joint_errors gives them: joints not found (+inf) are counted apart, joints
    without a truth (NaN) left out."""
    c = np.asarray(confidence, dtype=np.float64).reshape(-1)
    e = np.asarray(errors_m, dtype=np.float64).reshape(-1)
    found = np.isfinite(e) & np.isfinite(c)
    not_found = int(np.isinf(e).sum())
    c, e = c[found], e[found]
    edges = np.linspace(0.0, 1.0, bins + 1)
    which = np.clip(np.digitize(c, edges[1:-1]), 0, bins - 1)
    rows = []
    for b in range(bins):
        sel = which == b
        n = int(sel.sum())
        rows.append({"from": round(float(edges[b]), 3), "to": round(float(edges[b + 1]), 3), "joints": n,
                     "mean_confidence": round(float(c[sel].mean()), 4) if n else None,
                     "share_within_10cm": round(float((e[sel] <= WITHIN_M).mean()), 4) if n else None})
    # The expected calibration error: how far, on average over the found joints, the
    # confidence of a joint's bin is from its bin's share within 10 cm (0: a confidence of 0.9
    # means 9 in 10 within 10 cm; positive bins under the diagonal are overconfident).
    gaps = [r["joints"] * abs(r["mean_confidence"] - r["share_within_10cm"]) for r in rows if r["joints"]]
    ece = round(float(sum(gaps) / found.sum()), 4) if found.any() else None
    return {"bins": rows, "found": int(found.sum()), "not_found": not_found, "expected_calibration_error": ece}


def _ece_text(table: dict) -> str:
    e = table.get("expected_calibration_error")
    return "n/a" if e is None else f"{e:.3f}"


def plot_reliability(table: dict, path: Path) -> None:
    plt = _plt()
    rows = [r for r in table["bins"] if r["joints"]]
    fig, (ax, hist) = plt.subplots(2, 1, figsize=(5, 5), dpi=100, sharex=True,
                                   gridspec_kw={"height_ratios": [3, 1]})
    ax.plot([0, 1], [0, 1], color="grey", ls=":", lw=1, label="confidence = share")
    ax.plot([r["mean_confidence"] for r in rows], [r["share_within_10cm"] for r in rows], "o-", lw=2,
            label="fused voxels")
    ax.set_ylabel("share of joints within 10 cm")
    ax.set_ylim(0, 1)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title("reliability of the joint confidence")
    centres = [0.5 * (r["from"] + r["to"]) for r in table["bins"]]
    hist.bar(centres, [r["joints"] for r in table["bins"]], width=0.9 / len(table["bins"]), color="0.5")
    hist.set_xlabel("predicted confidence")
    hist.set_ylabel("joints")
    hist.set_xlim(0, 1)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def plot_joint_error_over_time(frames: np.ndarray, errors_m: np.ndarray, path: Path, title: str) -> None:
    """Per joint the error (cm) over the frames of one sequence; a joint not found is a gap
    in its line and a cross on the top edge."""
    plt = _plt()
    fig, axes = plt.subplots(4, 1, figsize=(8, 7), dpi=100, sharex=True)
    groups = (("head", ("head",)), ("arms", ("r_shoulder", "r_elbow", "r_wrist", "l_shoulder", "l_elbow", "l_wrist")),
              ("hips and knees", ("r_hip", "r_knee", "l_hip", "l_knee")), ("feet", ("r_foot", "l_foot")))
    finite = errors_m[np.isfinite(errors_m)]
    top = min(max(20.0, 100 * float(finite.max()) if len(finite) else 20.0), 60.0)
    for ax, (label, names) in zip(axes, groups):
        for n in names:
            j = JOINT_NAMES.index(n)
            e = 100 * errors_m[:, j]
            line, = ax.plot(frames, np.minimum(e, top), lw=1.3, label=n)
            lost = ~np.isfinite(e)
            if lost.any():
                ax.plot(frames[lost], np.full(lost.sum(), top), "x", color=line.get_color(), ms=4)
        ax.axhline(100 * WITHIN_M, color="grey", ls=":", lw=1)
        ax.set_ylim(0, top * 1.05)
        ax.set_ylabel(f"{label}\nerror (cm)", fontsize=8)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6, ncol=3, loc="upper right")
    axes[-1].set_xlabel("frame")
    axes[0].set_title(title)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def plot_worst_frames(frames: list[dict], path: Path) -> None:
    """A strip of frames, each the carved voxels coloured by predicted part with the
    estimated (yellow) and true (cyan) skeleton. frames: dicts of draw_frame's arguments
    and a title."""
    from voxmocap.viewer.drawing import draw_frame

    plt = _plt()
    fig = plt.figure(figsize=(3.2 * len(frames), 3.6), dpi=100)
    for i, f in enumerate(frames):
        ax = fig.add_subplot(1, len(frames), i + 1, projection="3d")
        draw_frame(ax, voxels_m=f.get("voxels_m"), parts=f.get("parts"), estimate_m=f.get("estimate_m"),
                   truth_m=f.get("truth_m"), seed=i)
        ax.view_init(elev=10, azim=-60)
        ax.set_title(f.get("title", ""), fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _fmt(v, scale=1.0, digits=3):
    return "–" if v is None else f"{v * scale:.{digits}f}"


MAX_TIME_PLOTS = 6


def write_report(folder: str | Path, results: dict, title: str = "voxmocap evaluation",
                 command: str | None = None, evaluation=None, worst: list[dict] | None = None) -> Path:
    """results: {"fused": summary dict, optional "baseline": {...}, "context": {...}}.
    evaluation (evaluate.Evaluation): adds the reliability of joint confidence (also to
    results) and per-joint error over time for the first sequences; worst (from
    evaluate.worst_frames): a strip of those frames."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    frame_lines = []
    if evaluation is not None and evaluation.records:
        errors = evaluation.errors()
        table = reliability_table(evaluation.confidences(), errors)
        results["fused"]["reliability"] = table
        plot_reliability(table, folder / "reliability.png")
        frame_lines += ["## Per frame", "",
                        "How far the joint confidence can be trusted: joints binned by their confidence, against "
                        f"the share within 10 cm ({table['found']} joints found, {table['not_found']} not). "
                        f"Expected calibration error {_ece_text(table)}: the mean distance, over the found joints, "
                        "between a bin's confidence and its share within 10 cm (0 when a confidence of 0.9 means "
                        "9 in 10 within 10 cm).", "",
                        "![reliability of the joint confidence](reliability.png)", ""]
        names = sorted({r.sequence for r in evaluation.records})
        for name in names[:MAX_TIME_PLOTS]:
            sel = np.array([r.sequence == name for r in evaluation.records])
            frames = np.array([r.frame for r in evaluation.records])[sel]
            order = np.argsort(frames)
            png = f"joint_error_{name}.png"
            plot_joint_error_over_time(frames[order], errors[sel][order], folder / png, f"joint error over time: {name}")
            frame_lines += [f"![joint error over time, {name}]({png})", ""]
        if len(names) > MAX_TIME_PLOTS:
            frame_lines += [f"(error over time drawn for the first {MAX_TIME_PLOTS} of {len(names)} sequences)", ""]
    if worst:
        plot_worst_frames(worst, folder / "worst_frames.png")
        frame_lines += ["The frames of largest mean joint error (a joint not found counts 0.5 m): voxels by "
                        "predicted part, the estimate in yellow, the truth in cyan.", "",
                        "![worst frames](worst_frames.png)", ""]
    write_json_atomic(folder / "results.json", results)
    fused = results["fused"]
    lines = [f"# {title}", ""]
    if command:
        lines += ["Produced by:", "", f"    {command}", ""]
    ctx = results.get("context", {})
    for k, v in ctx.items():
        lines.append(f"- {k}: {v}")
    if ctx:
        lines.append("")
    ov = fused["overall"]
    lines += ["## Fused voxel method", "",
              f"mAP at 10 cm: **{_fmt(ov['map_10cm'])}** over {ov['frames']} frames.", ""]
    if "voxel_accuracy" in fused:
        lines += [f"Per-voxel accuracy against the propagated labels: {_fmt(fused['voxel_accuracy'])}.", ""]
    lines += ["| joint | AP at 10 cm | MPJPE (mm) | found |", "|---|---|---|---|"]
    for j in JOINT_NAMES:
        lines.append(f"| {j} | {_fmt(ov['ap_10cm'][j])} | {_fmt(ov['mpjpe_mm'][j], digits=0)} | "
                     f"{_fmt(ov['found_rate'][j])} |")
    lines += ["", f"By the subject's orientation to sensor {fused.get('reference_sensor')} "
              "(facing: under 45 degrees, back: beyond 135):", "",
              "| orientation | frames | mAP at 10 cm |", "|---|---|---|"]
    for o in ORIENTATIONS:
        s = fused["by_orientation"].get(o)
        if s:
            lines.append(f"| {o} | {s['frames']} | {_fmt(s['map_10cm'])} |")
    lines += ["", "| sequence | frames | mAP at 10 cm |", "|---|---|---|"]
    for name, s in fused["by_sequence"].items():
        lines.append(f"| {name} | {s['frames']} | {_fmt(s['map_10cm'])} |")
    skipped = fused.get("skipped_frames", {})
    if skipped.get("count"):
        lines += ["", f"Skipped: {skipped['count']} frames could not be read (left out of every figure):", "",
                  "| sequence | frame | error |", "|---|---|---|"]
        for k in skipped["frames"]:
            lines.append(f"| {k['sequence']} | {k['frame']} | {k['error'].replace('|', '/')} |")
    lines += ["", "Median time per frame set and stage (ms): " +
              ", ".join(f"{k} {v:.2f}" for k, v in fused["timings_ms_median"].items()), ""]

    curves = {"fused voxels": ov["map_curve"]["map"]}
    per_joint = {"fused voxels": ov["ap_10cm"]}
    baseline = results.get("baseline")
    if baseline:
        lines += ["## Single-sensor baseline (depth-pixel forest, Shotton et al.)", "",
                  "| sensor | frames | mAP at 10 cm | facing | side | back |", "|---|---|---|---|---|---|"]
        for sensor, s in baseline["per_sensor"].items():
            by = s["by_orientation"]
            lines.append(f"| {sensor} | {s['overall']['frames']} | {_fmt(s['overall']['map_10cm'])} | "
                         + " | ".join(_fmt(by.get(o, {}).get("map_10cm")) for o in ORIENTATIONS) + " |")
            curves[f"single {sensor}"] = s["overall"]["map_curve"]["map"]
            per_joint[f"single {sensor}"] = s["overall"]["ap_10cm"]
        if "fused_by_orientation" in baseline:
            lines += ["", "The fused method on the same frames, split by each sensor's view:", "",
                      "| view | fused mAP | best single | single sensors |", "|---|---|---|---|"]
            for o, row in baseline["fused_by_orientation"].items():
                lines.append(f"| {o} | {_fmt(row['fused'])} | {_fmt(row['best_single'])} | {_fmt(row['single'])} |")
        lines.append("")
    unseen = results.get("unseen_rigs")
    if unseen:
        lines += ["## Harder test: rigs and a sensor model the model never saw", "",
                  "The same held-out motions and bodies, in rigs placed otherwise than the training ring and "
                  "through a noisier, holier sensor model than the training one.", "",
                  "| set | frames | mAP at 10 cm | mAP at 5 cm | MPJPE (mm) | sensor centres (m) |",
                  "|---|---|---|---|---|---|"]
        for label, s in unseen.items():
            o = s["overall"]
            where = "; ".join(f"{k} {tuple(v)}" for k, v in s.get("rig", {}).items())
            lines.append(f"| {label} | {o['frames']} | {_fmt(o['map_10cm'])} | {_fmt(_map_at(o, 0.05))} | "
                         f"{_fmt(_mean_mpjpe(o), digits=0)} | {where} |")
            curves[label] = o["map_curve"]["map"]
        lines.append("")
    plot_map_curves(curves, folder / "map_curve.png", "mAP over the distance threshold")
    plot_per_joint(per_joint, folder / "ap_per_joint.png", "AP at 10 cm")
    lines += ["![mAP over D](map_curve.png)", "", "![AP per joint](ap_per_joint.png)", ""]
    if "confusion" in fused:
        plot_confusion(np.array(fused["confusion"]), folder / "confusion.png")
        lines += ["![confusion](confusion.png)", ""]
    lines += frame_lines
    write_text_atomic(folder / "index.md", "\n".join(lines) + "\n")
    return folder / "index.md"


def _map_at(overall: dict, d_m: float) -> float | None:
    """mAP at distance d_m from a summary's mAP curve."""
    curve = overall["map_curve"]
    for d, m in zip(curve["d_m"], curve["map"]):
        if abs(d - d_m) < 1e-9:
            return m
    return None


def _mean_mpjpe(overall: dict) -> float | None:
    values = [v for v in overall["mpjpe_mm"].values() if v is not None]
    return float(np.mean(values)) if values else None


def print_summary(results: dict, out=print) -> None:
    fused = results["fused"]["overall"]
    out(f"mAP at 10 cm (fused voxels): {fused['map_10cm']:.3f} over {fused['frames']} frames")
    out(f"{'joint':<12} {'AP@10cm':>8} {'MPJPE mm':>9}")
    for j in JOINT_NAMES:
        ap, err = fused["ap_10cm"][j], fused["mpjpe_mm"][j]
        out(f"{j:<12} {ap if ap is not None else float('nan'):8.3f} {err if err is not None else float('nan'):9.0f}")
    for o, s in results["fused"]["by_orientation"].items():
        out(f"  {o:<7} mAP {s['map_10cm']:.3f} ({s['frames']} frames)")
    out("median ms per frame set: " + ", ".join(f"{k} {v:.1f}" for k, v in results["fused"]["timings_ms_median"].items()))
    reliability = results["fused"].get("reliability")
    if reliability and reliability.get("expected_calibration_error") is not None:
        out(f"joint confidence: expected calibration error {reliability['expected_calibration_error']:.3f} "
            "(0: a confidence of 0.9 is right 9 times in 10)")
    for label, s in results.get("unseen_rigs", {}).items():
        o = s["overall"]
        out(f"harder test, {label}: mAP at 10 cm {_fmt(o['map_10cm'])}, at 5 cm {_fmt(_map_at(o, 0.05))} "
            f"({o['frames']} frames)")
