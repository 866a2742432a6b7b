#!/usr/bin/python3
"""A long run, watched from outside (issue 13, item 4): run by hand, not by the suite.

Usage: soak.py [--timing lockstep|realtime] [--minutes M] [--feed MM_MIN] [--every S] [--out DIR]

Runs the default scenario for M minutes of simulated time (its paper-length part at a slow feed,
so that the machine keeps moving) through the launcher, and samples every process of the run
(plant, planner, controller, supervisor, launcher) each S seconds: resident memory, open file
descriptors and threads, from /proc. At the end it writes DIR/soak.csv (every sample) and
DIR/soak.md (per process: the first sample after a minute's warm-up, the last, the largest, the
growth over the run), with the run's own counters from summary.json (samples against expected,
lost, late, safe stops). Uses Debian's python3 only.
"""
import argparse
import csv
import json
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
WARM_UP_S = 60.0


def children_of(pid):
    """Every descendant of pid, by walking /proc's parent links."""
    parents = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
            parents[int(entry)] = int(fields[1])
        except (OSError, IndexError, ValueError):
            continue
    found, frontier = [], [pid]
    while frontier:
        p = frontier.pop()
        kids = [c for c, parent in parents.items() if parent == p]
        found += kids
        frontier += kids
    return found


def sample(pid):
    """(name, rss kB, fds, threads) of a live process, or None."""
    try:
        status = {}
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                key, _, value = line.partition(":")
                status[key] = value.strip()
        fds = len(os.listdir(f"/proc/{pid}/fd"))
        return status["Name"], int(status["VmRSS"].split()[0]), fds, int(status["Threads"])
    except (OSError, KeyError, ValueError):
        return None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--timing", choices=["lockstep", "realtime"], default="lockstep")
    ap.add_argument("--minutes", type=float, default=30.0)
    ap.add_argument("--feed", type=float, default=95.0, help="mm/min: slow enough to mill for the whole run")
    ap.add_argument("--every", type=float, default=10.0, help="seconds between samples")
    ap.add_argument("--out", default=None)
    ap.add_argument("--record", action="store_true", help="also write record.sqlite (about 2.8 MB per simulated second)")
    a = ap.parse_args()
    out = a.out or os.path.join(ROOT, "results", f"soak-{a.timing}-{time.strftime('%Y%m%d-%H%M%S')}")
    os.makedirs(out, exist_ok=True)
    run_dir = os.path.join(out, "run")
    cmd = [os.path.join(ROOT, "build", "supervisor", "hil-launch"), "run",
           os.path.join(ROOT, "supervisor", "scenarios", "default.yaml"), "--out", run_dir, "--log-level", "warn",
           "--set", f"timing={a.timing}", "--set", f"duration_s={a.minutes * 60.0:g}",
           "--set", "program=planner/programs/spider4-milling-paper.gcode", "--set", f"feed_mm_min={a.feed:g}"]
    if not a.record:
        # 2.8 MB per simulated second: 5 GB in 30 minutes.
        cmd += ["--set", "record.topics=false"]
    if a.timing == "realtime":
        # The machine's jitter is not what a soak measures: a watchdog that rides through it.
        cmd += ["--set", "plant.watchdog_periods=250"]
    print("soak:", " ".join(cmd), flush=True)
    with open(os.path.join(out, "launcher.log"), "w") as log:
        launcher = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)
    start = time.monotonic()
    rows = []
    while launcher.poll() is None:
        t = time.monotonic() - start
        for pid in [launcher.pid] + children_of(launcher.pid):
            s = sample(pid)
            if s is not None:
                rows.append({"t_s": round(t, 1), "pid": pid, "name": s[0], "rss_kb": s[1], "fds": s[2], "threads": s[3]})
        time.sleep(a.every)
    wall = time.monotonic() - start
    with open(os.path.join(out, "soak.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["t_s", "pid", "name", "rss_kb", "fds", "threads"])
        w.writeheader()
        w.writerows(rows)
    summary = {}
    try:
        with open(os.path.join(run_dir, "summary.json")) as f:
            summary = json.load(f)
    except (OSError, ValueError) as e:
        print(f"soak: no summary.json ({e})", file=sys.stderr)

    lines = [f"# Soak, {a.timing}, {a.minutes:g} min simulated ({wall / 60:.1f} min wall), "
             f"sampled every {a.every:g} s", "",
             f"launcher exit status {launcher.returncode}; summary: samples {summary.get('samples')} of "
             f"{summary.get('expected_samples')}, lost {summary.get('lost_samples')}, late "
             f"{summary.get('late_commands')}, safe stops {summary.get('safe_stops')}, deadline misses "
             f"{summary.get('deadline_misses')}, ok {summary.get('ok')}", "",
             f"| process | RSS after {WARM_UP_S:g} s (MB) | RSS at the end | largest | growth | fds first / last / most "
             f"| threads first / last / most |", "|---|---|---|---|---|---|---|"]
    by_process = {}
    for r in rows:
        by_process.setdefault((r["name"], r["pid"]), []).append(r)
    verdict = []
    for (name, pid), rs in sorted(by_process.items()):
        warm = [r for r in rs if r["t_s"] >= WARM_UP_S] or rs
        first, last = warm[0], warm[-1]
        growth = (last["rss_kb"] - first["rss_kb"]) / first["rss_kb"] if first["rss_kb"] else 0.0
        lines.append(f"| {name} ({pid}) | {first['rss_kb'] / 1024:.1f} | {last['rss_kb'] / 1024:.1f} | "
                     f"{max(r['rss_kb'] for r in rs) / 1024:.1f} | {growth * 100:+.1f} % | "
                     f"{first['fds']} / {last['fds']} / {max(r['fds'] for r in rs)} | "
                     f"{first['threads']} / {last['threads']} / {max(r['threads'] for r in rs)} |")
        if len(warm) > 2 and (growth > 0.10 or last["fds"] > first["fds"] or last["threads"] > first["threads"]):
            verdict.append(f"{name} grew: RSS {growth * 100:+.1f} %, fds {first['fds']} -> {last['fds']}, "
                           f"threads {first['threads']} -> {last['threads']}")
    lines += ["", "flat" if not verdict else "NOT FLAT: " + "; ".join(verdict), ""]
    with open(os.path.join(out, "soak.md"), "w") as f:
        f.write("\n".join(lines))
    print("\n".join(lines))
    return 0 if not verdict and launcher.returncode == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
