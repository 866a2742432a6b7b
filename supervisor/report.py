#!/usr/bin/python3
"""Plots and report.md for one HIL run folder (summary.json + signals.csv).

Usage: report.py RUN_DIR
Uses Debian's python3-matplotlib and python3-numpy only.
"""
import io
import json
import math
import multiprocessing
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402



def scheduling_text(sched):
    """What the launcher asked for the run's processes and what the machine granted."""
    if not sched:
        return "not recorded (processes not started by hil run)"
    text = sched.get("asked", "")
    if sched.get("refused"):
        text += "; refused: " + "; ".join(sched["refused"])
    elif sched.get("fifo_priority", 0) > 0:
        text += "; granted"
    return text

def tick_text(tick):
    """How late the real-time plant woke for its steps (none in lockstep)."""
    if not tick:
        return "none (lockstep: the plant keeps no schedule)"
    return (f"{tick['p50']:.1f} / {tick['p99']:.1f} / {tick['p999']:.1f} / {tick['max']:.1f} µs, "
            f"worst at t = {tick['worst_at_s']:.4f} s")


def load_signals(path):
    """signals.csv as columns of numbers by header name (empty cells: NaN) and the owner column."""
    with open(path) as f:
        header = f.readline().rstrip("\n").split(",")
        body = f.read()
    lines = body.splitlines()
    if not lines:
        return None, None
    owners = [line.split(",", 2)[1] if line.count(",") >= 1 else "" for line in lines]
    # Parsed by numpy in C (a per-cell float() took 5 s of the default run's report): empty cells,
    # the diagnostics a law does not have, become "nan" first.
    # str.replace, not a regex (0.4 s of the default run's report): two passes for runs of empty cells.
    text = body.replace(",,", ",nan,").replace(",,", ",nan,").replace(",\n", ",nan\n")
    if text.endswith(","):
        text += "nan"
    kept = [j for j in range(len(header)) if j != 1]
    table = np.loadtxt(io.StringIO(text), delimiter=",", usecols=kept, ndmin=2)
    data = {header[j]: table[:, k] for k, j in enumerate(kept)}
    data["owner"] = owners
    return header, data


# A plot is 1,100 pixels wide, its axes about 950: each line is drawn through the smallest and
# largest value of each of this many slices of the run, about one per pixel column, which looks the
# same as every sample (peaks kept) and draws in a fraction of the time (drawing 35,000 points a
# line took 6 s of the default run's report).
PLOT_SLICES = 1000


def envelope(t, y):
    """t, y reduced to the minimum and maximum of each of PLOT_SLICES slices, in time order."""
    n = len(y)
    width = n // PLOT_SLICES
    if width < 2:
        return t, y
    full = PLOT_SLICES * width
    block = y[:full].reshape(PLOT_SLICES, width)
    low = np.argmin(np.where(np.isnan(block), np.inf, block), axis=1)
    high = np.argmax(np.where(np.isnan(block), -np.inf, block), axis=1)
    offsets = np.arange(PLOT_SLICES) * width
    idx = np.sort(np.concatenate([np.minimum(low, high), np.maximum(low, high)]) +
                  np.concatenate([offsets, offsets]))
    idx = np.concatenate([idx, np.arange(full, n)])
    return t[idx], y[idx]


def plot(ax, t, y, **style):
    ax.plot(*envelope(t, y), **style)


def columns(header, prefix, suffix=""):
    out = []
    i = 0
    while f"{prefix}{i}{suffix}" in header:
        out.append(f"{prefix}{i}{suffix}")
        i += 1
    return out


def tracking_figure(run_dir, s, header, d):
    robot = s.get("robot", "?")
    t = d["t"]
    joints = 6 if robot == "arrow" else 4
    angle = robot != "arrow"  # SPIDER4 actuators are rotary (rad); ARROW's linear (m)
    fig, ax = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    for i, name in zip(range(3), "xyz"):
        e = d[f"x{i}_des"] - d[f"x{i}_act"]
        plot(ax[0], t, e * 1e6, lw=0.6, label=f"e_{name}")
    ax[0].set_ylabel("Cartesian error (µm)")
    ax[0].legend(loc="upper right", ncol=3)
    ax[0].grid(alpha=0.3)
    for i in range(joints):
        e = d[f"q{i}_des"] - d[f"q{i}_act"]
        plot(ax[1], t, e * (180 / math.pi if angle else 1e6), lw=0.6, label=f"q{i + 1}")
    ax[1].set_ylabel("joint error (deg)" if angle else "joint error (µm)")
    ax[1].set_xlabel("time (s)")
    ax[1].legend(loc="upper right", ncol=joints)
    ax[1].grid(alpha=0.3)
    for sw in s.get("swaps", []):
        for a in ax:
            a.axvline(sw["time_s"], color="k", ls="--", lw=0.8)
    fig.suptitle(f"Tracking errors — {robot}, {s['controllers'][0]['law']}")
    return save(fig, run_dir, "tracking_errors.png", "Tracking errors in Cartesian and joint space")


def commands_figure(run_dir, s, header, d):
    fig, ax = plt.subplots(figsize=(10, 4))
    for c in columns(header, "u"):
        plot(ax, d["t"], d[c], lw=0.6, label=c)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("command (N, N·m)" if s.get("robot") == "arrow" else "command (N·m)")
    ax.legend(loc="upper right", ncol=4)
    ax.grid(alpha=0.3)
    ax.set_title("Commands applied by the plant")
    return save(fig, run_dir, "commands.png", "Commands applied")


def forces_figure(run_dir, s, header, d):
    fig, ax = plt.subplots(figsize=(10, 4))
    for c in ["fx", "fy", "fz"]:
        plot(ax, d["t"], d[c], lw=0.6, label=c)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("contact force (N)")
    ax.legend(loc="upper right")
    ax.grid(alpha=0.3)
    ax.set_title("Contact forces at the tool")
    return save(fig, run_dir, "contact_forces.png", "Contact forces")


def diagnostics_figure(run_dir, s, header, d):
    # The order each law publishes its internals in (hil-controller's diagnostic_names()).
    robot = s.get("robot", "?")
    law = s["controllers"][0]["law"]
    if robot == "spider4" and law.startswith("rise"):
        names = [f"Ks{i}" for i in range(1, 5)] + [f"Λ2_{i}" for i in range(1, 5)]  # eq. 17-19
        shown = list(range(8)) if law == "rise_ff_ag" else list(range(4))
    elif robot == "spider4":
        names = [f"KI∫e1_{i}" for i in range(1, 5)]
        shown = list(range(4))
    else:
        names = [f"Γ_I{i}" for i in range(1, 9)]  # eq. 43-45
        shown = list(range(8))
    diag = [(f"diag{i}", names[k]) for k, i in enumerate(shown)
            if f"diag{i}" in header and np.isfinite(d[f"diag{i}"]).any()]
    if not diag:
        return None
    fig, ax = plt.subplots(figsize=(10, 4))
    for c, label in diag:
        plot(ax, d["t"], d[c], lw=0.8, label=label)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("law internals")
    ax.legend(loc="upper right", ncol=4)
    ax.grid(alpha=0.3)
    ax.set_title("Controller diagnostics (for RISE FF AG: adaptive gains Ks, Λ2)")
    return save(fig, run_dir, "adaptive_gains.png", "Controller diagnostics / adaptive gains")


def latency_figure(run_dir, s, header, d):
    lat = d["latency_us"]
    lat = lat[np.isfinite(lat) & (lat > 0)]
    if not lat.size:
        return None
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.hist(lat, bins=100, log=True)
    ax.set_xlabel("command round trip (µs)")
    ax.set_ylabel("samples")
    ax.set_title("Round trip: joint state out, torque command applied")
    return save(fig, run_dir, "latency_histogram.png", "Round-trip latency histogram")


def save(fig, run_dir, png, title):
    fig.tight_layout()
    fig.savefig(os.path.join(run_dir, png), dpi=110)
    plt.close(fig)
    return title, png


FIGURES = [tracking_figure, commands_figure, forces_figure, diagnostics_figure, latency_figure]
_drawing = None  # (run_dir, summary, header, data) of the figures being drawn, for the workers


def draw(k):
    return FIGURES[k](*_drawing)


def draw_all(run_dir, s, header, d):
    """Every figure, drawn over the machine's cores: rendering is most of the report's time (2 of
    4 s on the default run, one core), and the figures share nothing but the data read once."""
    global _drawing
    _drawing = (run_dir, s, header, d)
    workers = min(len(FIGURES), os.cpu_count() or 1)
    if workers < 2:
        return [draw(k) for k in range(len(FIGURES))]
    # fork: the workers inherit the data instead of receiving a copy.
    with multiprocessing.get_context("fork").Pool(workers) as pool:
        return pool.map(draw, range(len(FIGURES)))


def main(run_dir):
    with open(os.path.join(run_dir, "summary.json")) as f:
        s = json.load(f)
    header, d = load_signals(os.path.join(run_dir, "signals.csv"))
    robot = s.get("robot", "?")
    plots = [] if d is None else [p for p in draw_all(run_dir, s, header, d) if p is not None]

    lat = s.get("latency_us", {})
    lines = [
        f"# HIL run: {os.path.basename(os.path.abspath(run_dir))}",
        "",
        f"- Result: **{'ok' if s.get('ok') else 'FAILED'}** "
        + "; ".join(s.get("verdict", {}).get("reasons", []) or [s.get("failure", "")]),
        f"- Robot: {robot}; program: `{s.get('program')}`; feed: {s.get('feed_mm_min') or 'as programmed'} mm/min",
        f"- Timing: {s.get('timing')}; seed {s.get('seed')}; vendors: {json.dumps(s.get('vendors'))}",
        f"- Run id: `{s.get('run_id') or '-'}` on DDS domain {s.get('domain')}",
        "- Controllers: " + ", ".join(f"{c['name']} ({c['law']}, strength {c['strength']}, {c['dds']})"
                                      for c in s.get("controllers", [])),
        f"- Samples: {s.get('samples')} of {s.get('expected_samples')}; simulated {s.get('duration_s', 0):.3f} s "
        f"in {s.get('wall_time_s', 0):.1f} s wall",
        "",
        "## Tracking (papers' criteria over every sample)",
        "",
        "As the papers measured: desired against the encoder readings, and against the pose the",
        "nominal kinematics give for them; beside it, against the true state only a simulation knows.",
        "",
        "| criterion | from the encoders | true pose |",
        "|---|---|---|",
    ]
    enc = s.get("measured_from_encoders") or {}
    joint_unit = "m" if robot == "arrow" else "rad"

    def row(label, key, scale, form, unit):
        def cell(source):
            return f"{source[key] * scale:{form}} {unit}" if key in source else "n/a"
        lines.append(f"| {label} | {cell(enc)} | {cell(s)} |")

    row("RMSE Cartesian (ARROW eq. 55, SPIDER4 eq. 57)", "rmse_cartesian_m", 1e6, ".3f", "µm")
    row("MSE Cartesian (SPIDER4 eq. 59)", "mse_cartesian_m", 1e6, ".3f", "µm")
    row("RMSE joint (ARROW eq. 57, SPIDER4 eq. 58)", "rmse_joint", 1, ".6g", joint_unit)
    row("MSE joint (SPIDER4 eq. 60)", "mse_joint", 1, ".6g", joint_unit)
    if robot == "arrow":
        row("RMSE rotational (eq. 56)", "rmse_rotational_deg", 1, ".5f", "deg")
        row("RMSE turntable joints (eq. 58)", "rmse_turntable_joint_rad", 1, ".6g", "rad")
    row("max Cartesian error", "max_cartesian_error_m", 1e6, ".3f", "µm")
    lines += [
        "",
        "## Timing and faults",
        "",
        "| item | value |",
        "|---|---|",
        f"| command round trip p50 / p99 / p99.9 / max | {lat.get('p50', 0):.1f} / {lat.get('p99', 0):.1f} / "
        f"{lat.get('p999', 0):.1f} / {lat.get('max', 0):.1f} µs |",
        f"| scheduling | {scheduling_text(s.get('scheduling'))} |",
        f"| plant tick lateness p50 / p99 / p99.9 / max | {tick_text(s.get('plant_tick_lateness_us'))} |",
        f"| deadline misses (all nodes) | {s.get('deadline_misses')} |",
        f"| late commands | {s.get('late_commands')} |",
        f"| rejected commands | {s.get('rejected_commands')} |",
        f"| saturated steps | {s.get('saturation_count')} |",
        f"| safe stops | {s.get('safe_stops')} |",
        f"| milling wrench segments | {s.get('milling_segments')} |",
        "",
    ]
    if s.get("swaps"):
        lines += ["## Controller swaps", "",
                  "| time (s) | from | to | peak Cartesian error 0.5 s before / after (µm) | largest command step |",
                  "|---|---|---|---|---|"]
        for sw in s["swaps"]:
            lines.append(f"| {sw['time_s']:.3f} | {sw['from']} | {sw['to']} | "
                         f"{sw.get('peak_cartesian_error_before_m', 0) * 1e6:.2f} / {sw['peak_cartesian_error_m'] * 1e6:.2f} | "
                         f"{sw['peak_command_jump']:.3g} |")
        lines.append("")
    if s.get("events"):
        lines += ["## Events", ""]
        for e in s["events"][:200]:
            lines.append(f"- t = {e['time_s']:.4f} s: {e['event']}")
        lines.append("")
    if s.get("foreign_participants"):
        lines += [f"## Participants of other runs on domain {s.get('domain')}", "",
                  "Seen on this run's domain and left out of its record:", "",
                  "| node | role | vendor | run id | first seen (simulated s) |", "|---|---|---|---|---|"]
        for f in s["foreign_participants"]:
            lines.append(f"| {f['node']} | {f['role']} | {f['vendor']} | {f['run_id'] or '(none)'} | "
                         f"{f['seen_at_sim_time_s']:.3f} |")
        lines.append("")
    if s.get("observed_events"):
        lines += ["## Observed as they happened", "",
                  "Node states, requests from tools, strangers (times are where the run was when the "
                  "supervisor saw them: they depend on the wall clock):", ""]
        for e in s["observed_events"][:200]:
            lines.append(f"- t = {e['time_s']:.4f} s: {e['event']}")
        lines.append("")
    for title, png in plots:
        lines += [f"## {title}", "", f"![{title}]({png})", ""]
    with open(os.path.join(run_dir, "report.md"), "w") as f:
        f.write("\n".join(lines))


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: report.py RUN_DIR")
    main(sys.argv[1])
