#!/usr/bin/python3
"""Failover benchmark: how fast a hot standby takes over when the owner dies or stops, in real
time, per vendor pairing, over repeated kills.

    ./hil bench failover [--kills N] [--signals kill,stop] [--pairings fastdds,cyclonedds,mixed]
                         [--duration S] [--out DIR] [--domain N]

Each repetition is a real HIL run (hil-launch run, SPIDER4 at 2.5 kHz, real time): PID FF owns the
plant at strength 20 with PID as hot standby at 10, each in its own process; after the first
progress line (about 1 s in) and a random 0-0.5 s the owner gets SIGKILL (`kill`), or SIGSTOP and
0.3 s later SIGCONT (`stop`). The plant applies the standby's answer once the owner has been
silent for plant.failover_after_missing periods (default 2) and hands it the plant when the owner's
lease (50 ms) runs out (plant/src/command_arbiter.hpp). A run whose plant braked before the owner
failed (a loaded machine) shows no takeover: counted in the last column, not in the figures.
Reported per pairing and signal, as median and worst over the repetitions: the command periods
from the owner's last applied command to the standby's first (`periods_to_standby`, 2 = the
standby's command applied the period after the first missing answer); the time until the standby
became the owner; the peak Cartesian error from the first missing answer to 0.5 s after; safe
stops; the late share of the whole run. Results: DIR/bench.json and DIR/bench.md, printed too.
"""
import argparse
import json
import os
import random
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BUILD = Path(os.environ.get("HIL_BUILD_DIR", ROOT / "build"))
LAUNCH = BUILD / "supervisor" / "hil-launch"
PROGRAM = ROOT / "planner" / "programs" / "spider4-free-motion.gcode"
PAIRINGS = {  # plant (with planner, supervisor), owner, standby
    "fastdds": ("fastdds", "fastdds", "fastdds"),
    "cyclonedds": ("cyclonedds", "cyclonedds", "cyclonedds"),
    "mixed": ("fastdds", "cyclonedds", "fastdds"),
}


def fail(message):
    print(f"hil bench: {message}", file=sys.stderr)
    sys.exit(2)


def scenario(path, pairing, duration, scheduling):
    plant, owner, standby = PAIRINGS[pairing]
    path.write_text(
        f"name: failover-{pairing}\n"
        f"robot: spider4\n"
        f"program: {PROGRAM}\n"
        f"timing: realtime\n"
        f"duration_s: {duration}\n"
        f"controllers:\n"
        f"  - {{name: ctl-owner, law: pid_ff, strength: 20, dds: {owner}}}\n"
        f"  - {{name: ctl-standby, law: pid, strength: 10, dds: {standby}}}\n"
        f"plant: {{dds: {plant}, watchdog_periods: 250}}\n"
        f"vendors: {{planner: {plant}, supervisor: {plant}}}\n"
        # Measured, not judged: a dead owner is an unrequested owner change by definition.
        f"verdict: {{max_late_share: 1.0, allow_unrequested_owner_changes: true, max_plant_stall_ms: 1000}}\n"
        + (f"realtime_scheduling: {scheduling}\n" if scheduling else ""))


def owner_pids(launcher_pid):
    # The run id ends in the launcher's pid (hil-launch), which tells this run's owner apart.
    out = subprocess.run(["pgrep", "-f", f"hil-controller.*--name ctl-owner .*--run-id [^ ]*[.]{launcher_pid}( |$)"],
                         capture_output=True, text=True).stdout
    return [int(p) for p in out.split()]


def run_once(case_dir, scen, signal, domain, rng):
    out = case_dir / "run"
    log = open(case_dir / "launcher.log", "w")
    launcher = subprocess.Popen([str(LAUNCH), "--domain", str(domain), "run", str(scen), "--out", str(out),
                                 "--log-level", "warn"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    struck = False
    pids = []
    for line in launcher.stdout:
        log.write(line)
        # Looked up before the run steps: beside the run's SCHED_FIFO processes a pgrep on normal
        # scheduling took up to a second.
        if not pids:
            pids = owner_pids(launcher.pid)
        if "progress" in line and not struck:
            struck = True
            time.sleep(rng.uniform(0.0, 0.5))
            if not pids:
                launcher.kill()
                fail(f"no owner process found to signal (see {case_dir / 'launcher.log'})")
            for pid in pids:
                os.kill(pid, 9 if signal == "kill" else 19)
            if signal == "stop":
                time.sleep(0.3)
                for pid in pids:
                    os.kill(pid, 18)
    launcher.wait()
    log.close()
    summary_file = out / "summary.json"
    if not summary_file.exists():
        fail(f"no summary from {case_dir} (see {case_dir / 'launcher.log'})")
    return json.loads(summary_file.read_text())


def takeover(summary):
    """The episode in which the standby became the owner: the owner's death or stop."""
    for f in summary["failover"]["takeovers"]:
        if f["owner"] == "ctl-owner" and f["ended"] == "ctl-standby became the owner":
            return f
    return None


def main():
    parser = argparse.ArgumentParser(prog="hil bench failover", description=__doc__.split("\n\n")[0])
    parser.add_argument("what", choices=["failover"])
    parser.add_argument("--kills", type=int, default=5, help="repetitions per pairing and signal")
    parser.add_argument("--signals", default="kill,stop")
    parser.add_argument("--pairings", default="fastdds,cyclonedds,mixed")
    parser.add_argument("--duration", type=float, default=3.0, help="simulated (= wall) seconds per run")
    parser.add_argument("--out", default=None, help="results folder (default: results/bench-failover-<time>)")
    parser.add_argument("--domain", type=int, default=77)
    parser.add_argument("--seed", type=int, default=1, help="of the kill times")
    parser.add_argument("--scheduling", default=None,
                        help="the runs' realtime_scheduling, a YAML map (default: the scenario default, "
                             "SCHED_FIFO 20 with memory locked), e.g. '{policy: fifo, lock_memory: false}'")
    a = parser.parse_args()
    if not LAUNCH.exists():
        fail(f"{LAUNCH} is not built (run ./hil run once)")
    pairings = a.pairings.split(",")
    signals = a.signals.split(",")
    for p in pairings:
        if p not in PAIRINGS:
            fail(f"--pairings: '{p}' is not one of {', '.join(PAIRINGS)}")
    for s in signals:
        if s not in ("kill", "stop"):
            fail(f"--signals: '{s}' is not one of kill, stop")
    if a.kills < 1:
        fail("--kills must be at least 1")
    out = Path(a.out) if a.out else ROOT / "results" / time.strftime("bench-failover-%Y%m%d-%H%M%S")
    out.mkdir(parents=True, exist_ok=True)
    rng = random.Random(a.seed)
    rows = []
    for pairing in pairings:
        for signal in signals:
            samples = []
            for i in range(a.kills):
                case_dir = out / f"{pairing}-{signal}-{i}"
                case_dir.mkdir(parents=True, exist_ok=True)
                scen = case_dir / "scenario.yaml"
                scenario(scen, pairing, a.duration, a.scheduling)
                s = run_once(case_dir, scen, signal, a.domain, rng)
                t = takeover(s)
                samples.append({
                    "periods_to_standby": t["periods_to_standby"] if t else None,
                    "ms_to_new_owner": (t["until_s"] - t["owner_silent_from_s"]) * 1e3 if t and t.get("until_s") is not None else None,
                    "peak_error_um": t["peak_cartesian_error_m"] * 1e6 if t else None,
                    "safe_stops": s["safe_stops"],
                    "late_share": s["late_share"],
                    # The plant's own loop: its worst tick of the run (a killed process's teardown
                    # takes the CPU from it for a while).
                    "plant_worst_tick_ms": (s.get("plant_tick_lateness_us") or {}).get("max", 0.0) * 1e-3,
                    "completed": s["samples"] == s["expected_samples"],
                })
                print(f"{pairing} {signal} {i + 1}/{a.kills}: {samples[-1]}", flush=True)
            rows.append({"pairing": pairing, "signal": signal, "runs": samples})

    def stat(values, digits=0):
        v = [x for x in values if x is not None]
        if not v:
            return "-"
        return f"{statistics.median(v):.{digits}f} / {max(v):.{digits}f}"

    lines = ["| pairing (plant, owner, standby) | signal | runs | periods to standby, median / worst | "
             "ms to new owner | peak error µm | safe stops | late share, median / worst | "
             "plant's worst tick ms, median / worst | no takeover seen |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        runs = r["runs"]
        lines.append(
            f"| {r['pairing']} ({', '.join(PAIRINGS[r['pairing']])}) | {r['signal']} | {len(runs)} | "
            f"{stat([x['periods_to_standby'] for x in runs])} | {stat([x['ms_to_new_owner'] for x in runs], 1)} | "
            f"{stat([x['peak_error_um'] for x in runs], 1)} | {sum(x['safe_stops'] for x in runs)} | "
            f"{stat([100 * x['late_share'] for x in runs], 1)} % | "
            f"{stat([x['plant_worst_tick_ms'] for x in runs], 1)} | "
            f"{sum(1 for x in runs if x['periods_to_standby'] is None)} |")
    table = "\n".join(lines)
    (out / "bench.json").write_text(json.dumps(rows, indent=1) + "\n")
    (out / "bench.md").write_text(table + "\n")
    print(table)
    print(f"results in {out}")


if __name__ == "__main__":
    main()
