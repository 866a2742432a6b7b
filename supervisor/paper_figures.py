#!/usr/bin/python3
"""Ours in the papers' layout, for a `hil reproduce` folder: beside_paper.md and its figures.

Usage: paper_figures.py SET_DIR
Reads SET_DIR/beside_paper.json (written by hil reproduce: every criterion the paper gives for a
run, ours beside it) and each run's signals.csv. For SPIDER4 (Escorcia-Hernandez et al.) it draws,
per forward speed, the figures the paper draws, one panel per motor as the paper does: the joint
tracking errors of every law (Figs. 9, 10, 15, 20), and for RISE FF AG its K_s in Table II's
scale (Figs. 12, 17, 22), its Λ2 (Figs. 13, 18, 23) and its torques (Figs. 14, 19, 24), with the
extents the paper's text reads off its figures dashed. For a study (a set with `sweep:`) it
draws instead every scenario's figures against the swept value (calibration.png for the
attachment offsets, against-KEY.png for another key: RMSE from the encoders and true, K_s and Λ2
peaks, the largest torque) and says, per forward speed, from which value on RISE FF AG tracks
worse than RISE FF, and where the commands reach the motors' peak torque. Uses Debian's python3-matplotlib and python3-numpy only.
"""
import collections
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from report import load_signals, plot  # noqa: E402

# The paper's figure numbers per forward speed (None: case study 1, the program's own feeds).
PAPER_FIGURES = {
    None: {"errors": "Fig. 9"},
    1200: {"errors": "Fig. 10", "ks": "Fig. 12", "lambda2": "Fig. 13", "torques": "Fig. 14"},
    2400: {"errors": "Fig. 15", "ks": "Fig. 17", "lambda2": "Fig. 18", "torques": "Fig. 19"},
    24000: {"errors": "Fig. 20", "ks": "Fig. 22", "lambda2": "Fig. 23", "torques": "Fig. 24"},
}
LAW_COLOURS = {"pid": "C3", "pid_ff": "C4", "rise": "C0", "rise_ff": "C1", "rise_ff_ag": "C2"}
LAW_NAMES = {"pid": "PID", "pid_ff": "PID FF", "rise": "RISE", "rise_ff": "RISE FF", "rise_ff_ag": "RISE FF AG"}


def table_ii_ks(k_joint, gear_ratio):
    """K_s back in Table II's motor-side scale: the inverse of the gains files' (K + 1)·r² − 1."""
    return (k_joint + 1) / gear_ratio ** 2 - 1


def four_panels(title):
    fig, axes = plt.subplots(2, 2, figsize=(11, 6.5), sharex=True)
    fig.suptitle(title)
    return fig, [axes[0][0], axes[0][1], axes[1][0], axes[1][1]]


def finish(fig, axes, ylabel, folder, png):
    for i, ax in enumerate(axes):
        ax.set_title(f"motor {i + 1}")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    for ax in axes[2:]:
        ax.set_xlabel("time (s)")
    axes[0].legend(loc="upper right", fontsize="small")
    fig.tight_layout()
    fig.savefig(os.path.join(folder, png), dpi=100)
    plt.close(fig)
    return png


def paper_extent(run, key):
    for c in run["criteria"]:
        if c["key"] == key:
            return c["paper"]
    return None


def dashed(ax, values, label):
    for k, v in enumerate(values):
        ax.axhline(v, color="k", ls="--", lw=0.8, label=label if k == 0 else None)


def draw_speed(folder, feed, runs, gear_ratio):
    """The paper's figures for one forward speed; returns [(caption, png)]."""
    figs = PAPER_FIGURES.get(feed, {})
    speed = f"{feed} mm/min" if feed else "free motion"
    tag = str(feed) if feed else "free-motion"
    out = []
    # Joint tracking errors from the encoders (the paper's way), every law overlaid.
    fig, axes = four_panels(f"Joint tracking errors, {speed} (paper: {figs.get('errors', '-')})")
    for run, s, d in runs:
        law = LAW_NAMES.get(s["controllers"][0]["law"], s["controllers"][0]["law"])
        for i, ax in enumerate(axes):
            plot(ax, d["t"], (d[f"q{i}_des"] - d[f"q{i}_enc"]) * 180 / math.pi, lw=0.6, label=law)
    out.append((f"Joint tracking errors at {speed}, from the encoders, as the paper's {figs.get('errors', '')}",
                finish(fig, axes, "error (deg)", folder, f"paper-joint-errors-{tag}.png")))
    adaptive = [(run, s, d) for run, s, d in runs if s["controllers"][0]["law"] == "rise_ff_ag"]
    if not adaptive or "ks" not in figs:
        return out
    run, s, d = adaptive[0]
    # The law's diagnostics in the order it names them: K_s 1-4, then Λ2 1-4 (eq. 17-19).
    panels = [
        ("ks", "K_s, Table II scale", lambda i: table_ii_ks(d[f"diag{i}"], gear_ratio), ["ks_floor", "ks_peak"]),
        ("lambda2", "Λ2", lambda i: d[f"diag{4 + i}"], ["lambda2_floor", "lambda2_peak"]),
        ("torques", "torque (N·m)", lambda i: d[f"u{i}"], None),
    ]
    for key, ylabel, signal, extents in panels:
        fig, axes = four_panels(f"RISE FF AG, {ylabel}, {speed} (paper: {figs[key]})")
        for i, ax in enumerate(axes):
            plot(ax, d["t"], signal(i), lw=0.7, label="simulated")
            if extents is not None:
                values = [v[0] for v in (paper_extent(run, k) for k in extents) if v]
            else:
                values = paper_extent(run, "torque_motors_1_2_nm" if i < 2 else "torque_motors_3_4_nm") or []
            dashed(ax, values, "paper's extent")
        out.append((f"RISE FF AG at {speed}: {ylabel}, as the paper's {figs[key]} (dashed: what its text reads off it)",
                    finish(fig, axes, ylabel, folder, f"paper-{key}-{tag}.png")))
    return out


def gains_peaks(s, gear_ratio):
    """The highest K_s (Table II scale) and Λ2 of a run's law over its motors, or None."""
    d = max((s.get("diagnostics") or {}).values(), key=lambda x: x.get("steps_applied", 0), default=None)
    if not d:
        return None, None
    ranges = d.get("range", {})
    ks = [r["max"] for n, r in ranges.items() if n.startswith("Ks")]
    l2 = [r["max"] for n, r in ranges.items() if n.startswith("Lambda2_")]
    return (table_ii_ks(max(ks), gear_ratio) if ks else None), (max(l2) if l2 else None)


def peak_positioning_torque(s):
    """The largest |command| of the four positioning motors over the run, or None."""
    d = max((s.get("diagnostics") or {}).values(), key=lambda x: x.get("steps_applied", 0), default=None)
    ranges = (d or {}).get("command_range") or []
    values = [max(abs(r["min"]), abs(r["max"])) for r in ranges[:4]]
    return max(values) if values else None


# One run of a study: the swept value and what is plotted against it.
SweepPoint = collections.namedtuple("SweepPoint", "value rmse_encoders rmse_true ks l2 torque law feed")

# A study's figure, by the key it sweeps; calibration.png for the attachment offsets.
def study_png(key):
    return "calibration.png" if key == "plant.geometry_offset_m" else f"against-{key.split('.')[-1]}.png"


def draw_sweep(folder, record):
    """Every scenario's figures against the first swept key; returns (captions and pngs, findings)."""
    key = record["sweep"][0]
    series = {}  # scenario -> [SweepPoint]
    for run in record["runs"]:
        path = os.path.join(folder, run["folder"], "summary.json")
        if not os.path.exists(path):
            continue
        with open(path) as f:
            s = json.load(f)
        value = float((s.get("scenario_set") or {}).get(key, "nan"))
        rmse = (s.get("measured_from_encoders") or {}).get("rmse_cartesian_m", float("nan"))
        ks, l2 = gains_peaks(s, record["gear_ratio"])
        series.setdefault(run["scenario"], []).append(SweepPoint(
            value, rmse, s.get("rmse_cartesian_m", float("nan")), ks, l2, peak_positioning_torque(s),
            s["controllers"][0]["law"], s.get("feed_mm_min")))
    if not series:
        return [], []
    micro = key.endswith("_m")  # lengths in µm
    scale = 1e6 if micro else 1.0
    fig, axes = plt.subplots(3, 2, figsize=(13, 13))
    axes = [axes[0][0], axes[0][1], axes[1][0], axes[1][1], axes[2][0]]
    fig.delaxes(fig.axes[-1])
    feeds = sorted({p.feed or 0 for points in series.values() for p in points})
    for name, points in sorted(series.items()):
        points.sort(key=lambda p: p.value)
        x = [p.value * scale for p in points]
        law, feed = points[0].law, points[0].feed
        style = {"marker": "o", "ms": 3, "lw": 1.0, "color": LAW_COLOURS.get(law),
                 "ls": ["-", "--", ":", "-."][feeds.index(feed or 0) % 4],
                 "label": f"{LAW_NAMES.get(law, law)}, {int(feed) if feed else '-'} mm/min"}
        axes[0].plot(x, [p.rmse_encoders * 1e6 for p in points], **style)
        axes[1].plot(x, [p.rmse_true * 1e6 for p in points], **style)
        if law == "rise_ff_ag":
            axes[2].plot(x, [p.ks for p in points], **style)
            axes[3].plot(x, [p.l2 for p in points], **style)
        axes[4].plot(x, [p.torque for p in points], **style)
    axes[4].axhline(record.get("torque_limit_nm", 3100), color="k", ls="--", lw=0.8, label="motor peak torque")
    titles = ["Cartesian RMSE from the encoders, as the paper (µm)", "Cartesian RMSE, true pose (µm)",
              "RISE FF AG: K_s peak, Table II scale", "RISE FF AG: Λ2 peak",
              "largest |torque| of motors 1-4 (N·m)"]
    values = sorted({p.value * scale for points in series.values() for p in points})
    for ax, title in zip(axes, titles):
        if values[0] > 0:
            ax.set_xscale("log")
        else:
            ax.set_xscale("symlog", linthresh=1.0 if micro else 1e-6)
        ax.set_xlim(values[0], values[-1])
        ax.set_yscale("log")
        ax.set_xlabel(key + (" (µm)" if micro else ""))
        ax.set_title(title)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize="small")
    fig.suptitle(record["title"])
    fig.tight_layout()
    png = study_png(key)
    fig.savefig(os.path.join(folder, png), dpi=100)
    plt.close(fig)
    # Per forward speed: from which value on the adaptive law's RMSE exceeds RISE FF's and RISE's.
    findings = []
    unit = " µm" if micro else ""
    for measured, field in (("from the encoders", "rmse_encoders"), ("true pose", "rmse_true")):
        by_feed = {}
        for points in series.values():
            for p in points:
                by_feed.setdefault(p.feed, {}).setdefault(p.value, {})[p.law] = getattr(p, field)
        findings += where_adaptive_loses(by_feed, scale, unit, measured)
    findings += where_torque_saturates(series, scale, unit, record.get("torque_limit_nm", 3100))
    return [("Against " + key, png)], findings


def where_torque_saturates(series, scale, unit, limit):
    """Per scenario, at which swept values its commands reach the motors' peak torque."""
    findings = []
    for name, points in sorted(series.items()):
        at_limit = [p.value for p in points if p.torque is not None and p.torque >= limit * (1 - 1e-9)]
        if at_limit:
            law, feed = points[0].law, points[0].feed
            findings.append(f"{LAW_NAMES.get(law, law)} at {int(feed) if feed else '-'} mm/min commands the motors' "
                            f"peak torque ({limit:g} N·m) at " + ", ".join(f"{v * scale:g}{unit}" for v in at_limit))
    return findings


def where_adaptive_loses(by_feed, scale, unit, measured):
    """Per forward speed, from which swept value on RISE FF AG's RMSE exceeds RISE FF's, RISE's."""
    findings = []
    for feed, values in sorted(by_feed.items(), key=lambda kv: kv[0] or 0):
        for other in ("rise_ff", "rise"):
            swept = sorted(v for v, laws in values.items() if "rise_ff_ag" in laws and other in laws)
            worse = [v for v in swept if values[v]["rise_ff_ag"] > values[v][other]]
            if not worse:
                where = "at no value swept"
            elif worse == [v for v in swept if v >= worse[0]]:
                where = f"from {worse[0] * scale:g}{unit} on"
            else:
                where = "at " + ", ".join(f"{v * scale:g}{unit}" for v in worse)
            findings.append(f"{int(feed) if feed else '-'} mm/min: RISE FF AG tracks worse than "
                            f"{LAW_NAMES[other]} {where} (Cartesian RMSE, {measured})")
    return findings


def table(record):
    lines = ["| run | criterion | simulated | paper | ratio |", "|---|---|---|---|---|"]
    for run in record["runs"]:
        for c in run["criteria"]:
            ours = "..".join(f"{v:.4g}" for v in c["ours"]) or "(not in summary)"
            paper = "..".join(f"{v:.4g}" for v in c["paper"])
            lines.append(f"| {run['run']} | {c['criterion']} | {ours} | {paper} | {c['ratio']} |")
    return lines


def main(folder):
    with open(os.path.join(folder, "beside_paper.json")) as f:
        record = json.load(f)
    if record.get("sweep"):
        figures, findings = draw_sweep(folder, record)
        for line in findings:
            print(line)
        write_md(folder, record, figures, findings)
        return
    by_feed = {}
    for run in record["runs"]:
        run_dir = os.path.join(folder, run["folder"])
        if run["robot"] != "spider4" or not os.path.exists(os.path.join(run_dir, "signals.csv")):
            continue
        with open(os.path.join(run_dir, "summary.json")) as f:
            s = json.load(f)
        header, d = load_signals(os.path.join(run_dir, "signals.csv"))
        if d is None:
            continue
        feed = s.get("feed_mm_min")
        by_feed.setdefault(int(feed) if feed else None, []).append((run, s, d))
    figures = []
    for feed in sorted(by_feed, key=lambda f: f or 0):
        figures += draw_speed(folder, feed, by_feed[feed], record["gear_ratio"])
    write_md(folder, record, figures, [])


def write_md(folder, record, figures, findings):
    lines = [f"# {record['title']}", "",
             "Ours beside the paper, criterion by criterion: errors from the encoders through the nominal",
             "kinematics, as the paper measured; K_s in Table II's motor-side scale; ratio = ours / paper.", ""]
    lines += [f"- {f}" for f in findings] + ([""] if findings else [])
    if any(run["criteria"] for run in record["runs"]):
        lines += table(record) + [""]
    for caption, png in figures:
        lines += [f"## {caption}", "", f"![{caption}]({png})", ""]
    with open(os.path.join(folder, "beside_paper.md"), "w") as f:
        f.write("\n".join(lines))
    print(f"paper's layout: {os.path.join(folder, 'beside_paper.md')} ({len(figures)} figures)")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
