#!/usr/bin/python3
"""batch.png for a `hil batch` folder: one figure of every run against the swept keys.

Usage: batch_plot.py BATCH_DIR [--figure KEY] [--x SWEPT_KEY]
KEY is a summary.json key (dotted for nested ones, e.g. measured_from_encoders.rmse_cartesian_m);
the x axis is the first swept key, one line per value of the others (and per scenario).
Reads every run's summary.json (its "set" holds the run's values). Uses Debian's
python3-matplotlib only.
"""
import argparse
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def figure_of(summary, key):
    value = summary
    for part in key.split("."):
        if not isinstance(value, dict) or part not in value:
            return None
        value = value[part]
    return value if isinstance(value, (int, float)) and not isinstance(value, bool) else None


def as_number(text):
    try:
        return float(text)
    except ValueError:
        return None


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("batch_dir")
    parser.add_argument("--figure", default="rmse_cartesian_m")
    parser.add_argument("--x", help="the swept key on the x axis (default: the first in the runs' 'set')")
    args = parser.parse_args()
    runs = []
    for name in sorted(os.listdir(args.batch_dir)):
        path = os.path.join(args.batch_dir, name, "summary.json")
        if os.path.isfile(path):
            with open(path) as f:
                runs.append(json.load(f))
    if not runs:
        sys.exit(f"batch_plot.py: no run folder with a summary.json in {args.batch_dir}")
    keys = list(runs[0].get("set", {}).keys())
    if not keys:
        sys.exit("batch_plot.py: the runs swept no key (no 'set' in their summary.json)")
    x_key = args.x or keys[0]
    if x_key not in keys:
        sys.exit(f"batch_plot.py: --x {x_key}: the runs swept {', '.join(keys)}")
    other = [k for k in keys if k != x_key]
    lines = {}
    for s in runs:
        y = figure_of(s, args.figure)
        if y is None:
            sys.exit(f"batch_plot.py: '{args.figure}' is not a number in the summary of {s.get('scenario')}")
        label = ", ".join([os.path.splitext(os.path.basename(s.get("scenario", "")))[0]] +
                          [f"{k}={s['set'].get(k)}" for k in other])
        lines.setdefault(label, []).append((s["set"].get(x_key), y))
    numeric = all(as_number(x) is not None for pts in lines.values() for x, _ in pts)
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for label, pts in sorted(lines.items()):
        if numeric:
            pts = sorted(pts, key=lambda p: as_number(p[0]))
            ax.plot([as_number(x) for x, _ in pts], [y for _, y in pts], "o-", label=label)
        else:
            ax.plot([x for x, _ in pts], [y for _, y in pts], "o-", label=label)
    ax.set_xlabel(x_key)
    ax.set_ylabel(args.figure)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"{args.figure} against {x_key} ({len(runs)} runs)")
    fig.tight_layout()
    out = os.path.join(args.batch_dir, "batch.png")
    fig.savefig(out, dpi=110)
    print(f"batch_plot.py: {out}")


if __name__ == "__main__":
    main()
