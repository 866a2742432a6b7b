#!/usr/bin/python3
"""Real-time benchmark: the bench's real-time mode at the robots' own rates, per vendor pairing,
on one host and across two hosts (network namespaces made by deploy/two-hosts.sh), and in the
same run the bare vendor ping-pong of the same payload (hil_bench_roundtrip) for comparison.

    ./hil bench realtime [--duration S] [--robots arrow,spider4] [--pairings fastdds,cyclonedds,mixed]
                         [--placements one-host,two-hosts] [--scheduling fifo,other] [--out DIR] [--domain N]

Each case is a real HIL run (hil-launch run, timing realtime): the plant steps on the wall clock
(ARROW 0.2 ms = 5 kHz, SPIDER4 0.4 ms = 2.5 kHz), the controller answers each joint state. The
plant's watchdog is set to 2000 periods so that a slow machine is measured rather than braked.
Scheduling is the launcher's (scenario key realtime_scheduling): `fifo`, its default, starts every
process of the run on SCHED_FIFO 20 with memory locked where the launcher may; `other` asks for
nothing. Listing both measures each case twice, side by side.
Reported per case: plant tick lateness (jitter p50/p99/max), overruns, command round trip
(p50/p99/p99.9/max), late commands, deadline misses, safe stops, and the bare ping-pong.
Results: DIR/bench.json and DIR/bench.md (a table), printed too. two-hosts needs root.
"""
import argparse
import json
import os
import re
import shlex
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BUILD = Path(os.environ.get("HIL_BUILD_DIR", ROOT / "build"))
LAUNCH = BUILD / "supervisor" / "hil-launch"
PING = BUILD / "tests" / "dds" / "hil_bench_roundtrip"
TWO_HOSTS = ROOT / "deploy" / "two-hosts.sh"

ROBOTS = {  # period, actuators (payload), law, program
    "arrow": (0.2e-3, 8, "pidff", ROOT / "planner" / "programs" / "arrow-pyramid.gcode"),
    "spider4": (0.4e-3, 6, "pid_ff", ROOT / "planner" / "programs" / "spider4-free-motion.gcode"),
}
PAIRINGS = {  # plant (with planner, supervisor) vendor, controller vendor
    "fastdds": ("fastdds", "fastdds"),
    "cyclonedds": ("cyclonedds", "cyclonedds"),
    "mixed": ("fastdds", "cyclonedds"),
}
HOSTS_NAME = "hbench"
TARGET_ADDRESS = "10.77.31.2"


def fail(message):
    print(f"hil bench: {message}", file=sys.stderr)
    sys.exit(2)


def scenario(path, robot, pairing, duration, policy):
    period, _, law, program = ROBOTS[robot]
    plant_vendor, controller_vendor = PAIRINGS[pairing]
    path.write_text(
        f"name: bench-{robot}-{pairing}\n"
        f"robot: {robot}\n"
        f"program: {program}\n"
        f"timing: realtime\n"
        f"duration_s: {duration}\n"
        f"controllers:\n"
        f"  - {{name: ctl, law: {law}, strength: 20, dds: {controller_vendor}}}\n"
        f"plant: {{dds: {plant_vendor}, watchdog_periods: 2000}}\n"
        f"vendors: {{planner: {plant_vendor}, supervisor: {plant_vendor}}}\n"
        # Measured, not judged: the late share is a figure of the table here.
        f"verdict: {{max_late_share: 1.0}}\n"
        f"realtime_scheduling: {{policy: {policy}}}\n")


def run_case(case_dir, scen, placement, domain):
    out = case_dir / "run"
    log = open(case_dir / "launcher.log", "w")
    if placement == "one-host":
        status = subprocess.call([str(LAUNCH), "--domain", str(domain), "run", str(scen), "--out", str(out),
                                  "--log-level", "warn"], stdout=log, stderr=subprocess.STDOUT)
    else:
        launcher = subprocess.Popen([str(TWO_HOSTS), "exec", "bench", str(LAUNCH), "--domain", str(domain), "run",
                                     str(scen), "--out", str(out), "--external", "ctl", "--log-level", "warn"],
                                    stdout=subprocess.PIPE, stderr=log, text=True)
        command = None
        for line in launcher.stdout:
            log.write(line)
            if line.startswith("external ctl: hil "):
                command = shlex.split(line[len("external ctl: hil "):])
                break
        if command is None:
            launcher.wait()
            fail(f"the launcher printed no command for the controller (see {case_dir / 'launcher.log'})")
        controller = subprocess.Popen([str(TWO_HOSTS), "exec", "target", str(LAUNCH)] + command,
                                      stdout=open(case_dir / "controller.log", "w"), stderr=subprocess.STDOUT)
        for line in launcher.stdout:
            log.write(line)
        status = launcher.wait()
        try:
            controller.wait(timeout=20)
        except subprocess.TimeoutExpired:
            controller.kill()
    log.close()
    summary_file = out / "summary.json"
    if not summary_file.exists():
        fail(f"no summary from {case_dir} (status {status}; see {case_dir / 'launcher.log'})")
    return status, json.loads(summary_file.read_text())


def ping(case_dir, robot, pairing, placement, duration):
    period, actuators, _, _ = ROBOTS[robot]
    plant_vendor, controller_vendor = PAIRINGS[pairing]
    rate = round(1.0 / period)
    out = case_dir / "ping.json"
    argv = [str(PING), "--pairing", f"{plant_vendor}:{controller_vendor}", "--count", str(int(rate * min(duration, 4))),
            "--rate-hz", str(rate), "--paced-only", "--actuators", str(actuators), "--json", str(out)]
    if placement == "two-hosts":
        argv = [str(TWO_HOSTS), "exec", "bench"] + argv + [
            "--echo-wrapper", f"{TWO_HOSTS} exec target", "--udp-address", TARGET_ADDRESS]
    with open(case_dir / "ping.log", "w") as log:
        if subprocess.call(argv, stdout=log, stderr=subprocess.STDOUT) != 0:
            fail(f"the ping-pong failed (see {case_dir / 'ping.log'})")
    rows = json.loads(out.read_text())
    return {("udp" if r["pair"].startswith("raw UDP") else "dds"): r for r in rows}


def scheduling_text(sched):
    if not sched or not sched.get("fifo_priority"):
        refused = (sched or {}).get("refused")
        return "normal" + (" (FIFO refused)" if refused else "")
    return f"FIFO {sched['fifo_priority']}" + (", locked" if sched.get("memory_locked") else "")


def figures(robot, pairing, placement, status, s, pp):
    plant = s["nodes"]["plant"]
    m = re.search(r"overruns (\d+), jitter p50 ([0-9.]+) us p99 ([0-9.]+) us max ([0-9.]+) us", plant["message"])
    silence = re.search(r"longest silence (\d+) periods", plant["message"])
    lat = s["latency_us"]
    return {
        "robot": robot, "rate_hz": round(1.0 / ROBOTS[robot][0]), "pairing": pairing, "placement": placement,
        "scheduling": s.get("scheduling"),
        "plant_vendor": PAIRINGS[pairing][0], "controller_vendor": PAIRINGS[pairing][1],
        "steps": s["samples"], "expected_steps": s["expected_samples"], "wall_s": s["wall_time_s"],
        "jitter_us": {"p50": float(m.group(2)), "p99": float(m.group(3)), "max": float(m.group(4))} if m else None,
        "overruns": int(m.group(1)) if m else None,
        "longest_silence_periods": int(silence.group(1)) if silence else None,
        "round_trip_us": {k: lat[k] for k in ("p50", "p99", "p999", "max")}, "applied_in_time": lat["samples"],
        "late_commands": s["late_commands"], "deadline_misses": s["deadline_misses"], "safe_stops": s["safe_stops"],
        "run_status": status,
        "ping_pong_us": {k: pp["dds"][k + "_us"] for k in ("p50", "p99", "p999", "max")},
        "ping_pong_lost": pp["dds"]["lost"],
        "udp_us": {k: pp["udp"][k + "_us"] for k in ("p50", "p99", "p999", "max")},
    }


def table(rows):
    head = ("| robot | rate | vendors (plant/controller) | hosts | scheduling | tick lateness p50/p99/max µs | overruns | "
            "round trip p50/p99/p99.9/max µs | late | longest silence (periods) | deadline misses | safe stops | bare DDS ping-pong "
            "p50/p99/p99.9/max µs | raw UDP p50/p99 µs |")
    lines = [head, "|" + "---|" * 14]
    for r in rows:
        j = r["jitter_us"]
        rt, pp, udp = r["round_trip_us"], r["ping_pong_us"], r["udp_us"]
        late_share = 100.0 * r["late_commands"] / max(r["steps"], 1)
        lines.append(
            f"| {r['robot']} | {r['rate_hz']} Hz | {r['plant_vendor']}/{r['controller_vendor']} | {r['placement']} | "
            f"{scheduling_text(r['scheduling'])} | "
            + (f"{j['p50']:.0f}/{j['p99']:.0f}/{j['max']:.0f}" if j else "-") + f" | {r['overruns']} | "
            f"{rt['p50']:.0f}/{rt['p99']:.0f}/{rt['p999']:.0f}/{rt['max']:.0f} | "
            f"{r['late_commands']} ({late_share:.1f} %) | {r['longest_silence_periods']} | {r['deadline_misses']} | {r['safe_stops']} | "
            f"{pp['p50']:.0f}/{pp['p99']:.0f}/{pp['p999']:.0f}/{pp['max']:.0f} | {udp['p50']:.0f}/{udp['p99']:.0f} |")
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(prog="hil bench realtime", description=__doc__.split("\n\n")[0])
    parser.add_argument("what", choices=["realtime"])
    parser.add_argument("--duration", type=float, default=5.0, help="simulated (= wall) seconds per run")
    parser.add_argument("--robots", default="arrow,spider4")
    parser.add_argument("--pairings", default="fastdds,cyclonedds,mixed")
    parser.add_argument("--placements", default="one-host,two-hosts")
    parser.add_argument("--scheduling", default="fifo", help="fifo, other or both (fifo,other)")
    parser.add_argument("--out", default=None, help="results folder (default: results/bench-realtime-<time>)")
    parser.add_argument("--domain", type=int, default=77)
    a = parser.parse_args()
    robots, pairings, placements = a.robots.split(","), a.pairings.split(","), a.placements.split(",")
    policies = a.scheduling.split(",")
    for name, given, known in (("--robots", robots, ROBOTS), ("--pairings", pairings, PAIRINGS),
                               ("--scheduling", policies, ("fifo", "other")),
                               ("--placements", placements, ("one-host", "two-hosts"))):
        for g in given:
            if g not in known:
                fail(f"{name}: '{g}' is not one of {', '.join(known)}")
    if not (0 < a.duration <= 600):
        fail(f"--duration {a.duration}: expected 0 < S <= 600")
    for exe in (LAUNCH, PING):
        if not exe.exists():
            fail(f"{exe} is missing: build first (./hil build)")
    if "two-hosts" in placements and os.geteuid() != 0:
        fail("--placements two-hosts needs root (network namespaces); run as root or leave it out")
    out = Path(a.out or ROOT / "results" / ("bench-realtime-" + time.strftime("%Y%m%d-%H%M%S")))
    out.mkdir(parents=True, exist_ok=True)
    os.environ["HIL_TWO_HOSTS_NAME"] = HOSTS_NAME
    os.environ["HIL_TWO_HOSTS_STATE"] = str(out / "hosts")
    rows = []
    try:
        if "two-hosts" in placements:
            subprocess.run([str(TWO_HOSTS), "down", "--name", HOSTS_NAME], capture_output=True)
            subprocess.check_call([str(TWO_HOSTS), "up", "--name", HOSTS_NAME, "--subnet", "31"])
        for placement in placements:
            for robot in robots:
                for pairing in pairings:
                    for policy in policies:
                        case_dir = out / f"{robot}-{pairing}-{placement}-{policy}"
                        case_dir.mkdir(exist_ok=True)
                        scen = case_dir / "scenario.yaml"
                        scenario(scen, robot, pairing, a.duration, policy)
                        print(f"bench: {robot} at {round(1 / ROBOTS[robot][0])} Hz, {pairing}, {placement}, "
                              f"scheduling {policy} ...", flush=True)
                        status, s = run_case(case_dir, scen, placement, a.domain)
                        pp = ping(case_dir, robot, pairing, placement, a.duration)
                        rows.append(figures(robot, pairing, placement, status, s, pp))
                        (out / "bench.json").write_text(json.dumps(rows, indent=2) + "\n")
    finally:
        if "two-hosts" in placements:
            subprocess.run([str(TWO_HOSTS), "down", "--name", HOSTS_NAME], capture_output=True)
    text = table(rows)
    (out / "bench.md").write_text(text + "\n")
    print()
    print(text)
    print(f"\nresults in {out}")


if __name__ == "__main__":
    main()
