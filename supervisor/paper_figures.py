#!/usr/bin/python3
"""Ours in the papers' layout, for a `hil reproduce` folder: beside_paper.md and its figures.

Usage: paper_figures.py SET_DIR
Reads SET_DIR/beside_paper.json (written by hil reproduce: every criterion the paper gives for a
run, ours beside it) and each run's signals.csv. For SPIDER4 (Escorcia-Hernandez et al.) it draws,
per forward speed, the figures the paper draws, one panel per motor as the paper does: the joint
tracking errors of every law (Figs. 9, 10, 15, 20), and for RISE FF AG its K_s in Table II's
scale (Figs. 12, 17, 22), its Λ2 (Figs. 13, 18, 23) and its torques (Figs. 14, 19, 24), with the
extents the paper's text reads off its figures dashed. Uses Debian's python3-matplotlib and
python3-numpy only.
"""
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
LAW_NAMES = {"pid": "PID", "pid_ff": "PID FF", "rise": "RISE", "rise_ff": "RISE FF", "rise_ff_ag": "RISE FF AG"}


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
        ("ks", "K_s, Table II scale", lambda i: (d[f"diag{i}"] + 1) / gear_ratio ** 2 - 1, ["ks_floor", "ks_peak"]),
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
    by_feed = {}
    for run in record["runs"]:
        run_dir = os.path.join(folder, run["run"])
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
    lines = [f"# {record['title']}", "",
             "Ours beside the paper, criterion by criterion: errors from the encoders through the nominal",
             "kinematics, as the paper measured; K_s in Table II's motor-side scale; ratio = ours / paper.", ""]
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
