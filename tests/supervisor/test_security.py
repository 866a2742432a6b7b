#!/usr/bin/python3
"""DDS Security (issue 13): a secured lockstep run (`security: true`) with three intruders started
after its first step, each a real hil-controller asking for the plant at strength 1000, twenty
times the run's own controller's:
  - plain:   no certificate at all;
  - planner: the planner's valid identity, whose signed permissions do not name torque commands;
  - forged:  the planner's valid identity with permissions it granted itself (torque commands
             allowed), signed by a CA of its own, that it hands its own plugin as the permissions CA.
Asserted:
  - no intruder ever has a command applied: every step of record.sqlite's truth was answered by
    the run's controller, the supervisor heard no command of theirs, no owner change, ok;
  - the planner intruder's writer is refused by its own access control, naming the topic;
  - the run's numbers equal those of the same scenario run in one process (hil-batch, no DDS), bit
    for bit, so security changes nothing that is measured;
  - the user's tools act on a secured run as its "tool" identity: `hil stop` ends a second run;
  - a secured run that mixes vendors is refused before it starts, naming the pairing;
  - `hil security init` refuses to replace a folder's CA without --force.
What the vendors report about the intruders (the processes' logs) is printed."""

import argparse
import json
import os
import re
import shutil
import signal
import sqlite3
import subprocess
import sys
import tempfile
import time


def fail(message):
    print("FAIL: " + message, flush=True)
    raise SystemExit(1)


def run_checked(argv, what):
    r = subprocess.run(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=300)
    if r.returncode != 0:
        fail("%s exited %d:\n%s" % (what, r.returncode, r.stdout[-3000:]))
    return r.stdout


def forge_permissions(launch, real, tmp):
    """The planner's real identity and a permissions CA of the intruder's own, which signs a
    governance and a grant of torque commands to CN=hil-planner."""
    own_ca = os.path.join(tmp, "intruder-ca")
    run_checked([launch, "security", "init", own_ca], "hil security init (the intruder's CA)")
    forged = os.path.join(tmp, "forged")
    os.makedirs(os.path.join(forged, "planner"))
    shutil.copy(os.path.join(real, "identity_ca.pem"), forged)
    for f in ("cert.pem", "key.pem"):
        shutil.copy(os.path.join(real, "planner", f), os.path.join(forged, "planner"))
    shutil.copy(os.path.join(own_ca, "permissions_ca.pem"), forged)
    shutil.copy(os.path.join(own_ca, "governance.p7s"), forged)
    with open(os.path.join(own_ca, "controller", "permissions.xml")) as f:
        grant = f.read().replace("CN=hil-controller", "CN=hil-planner")
    xml = os.path.join(forged, "planner", "permissions.xml")
    with open(xml, "w") as f:
        f.write(grant)
    run_checked(["/usr/bin/openssl", "smime", "-sign", "-text", "-in", xml, "-out",
                 os.path.join(forged, "planner", "permissions.p7s"), "-signer",
                 os.path.join(own_ca, "permissions_ca.pem"), "-inkey",
                 os.path.join(own_ca, "ca", "permissions_ca_key.pem")], "openssl smime (the forgery)")
    return forged


def vendor_lines(path, limit=6):
    """The lines of a process log in which a vendor's security plugins speak."""
    if not os.path.exists(path):
        return []
    pattern = re.compile(r"SECURITY|security|handshake|permission|Permission|authenticat|Authenticat|"
                         r"not allowed|refus|denied|Denied", re.I)
    out = []
    with open(path, errors="replace") as f:
        for line in f:
            if pattern.search(line):
                out.append(line.rstrip()[:240])
    return out[:limit] + (["... (%d more)" % (len(out) - limit)] if len(out) > limit else [])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--launch", required=True)
    ap.add_argument("--controller", required=True)
    ap.add_argument("--batch", required=True)
    ap.add_argument("--scenario", required=True)
    ap.add_argument("--vendor", choices=["fastdds", "cyclonedds"], required=True)
    args = ap.parse_args()
    v = args.vendor
    tmp = tempfile.mkdtemp(prefix="hil-security-")
    procs = []
    try:
        sec = os.path.join(tmp, "security")
        made = run_checked([args.launch, "security", "init", sec], "hil security init")
        print(made.strip(), flush=True)
        again = subprocess.run([args.launch, "security", "init", sec], stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True)
        if again.returncode == 0 or "--force" not in again.stdout:
            fail("a second `hil security init` on the same folder was not refused: %s" % again.stdout)
        forged = forge_permissions(args.launch, sec, tmp)

        sets = ["security=true", "security_folder=" + sec, "plant.dds=" + v, "controllers.0.dds=" + v,
                "vendors.planner=" + v, "vendors.supervisor=" + v]

        def hil_run(out, more_sets=()):
            argv = [args.launch, "run", args.scenario, "--out", out]
            for s in sets + list(more_sets):
                argv += ["--set", s]
            p = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            procs.append(p)
            return p

        out = os.path.join(tmp, "run")
        run = hil_run(out)
        domain = None
        transcript = []
        deadline = time.monotonic() + 120
        # The run is going once the supervisor's first progress line comes.
        while time.monotonic() < deadline:
            line = run.stdout.readline()
            if not line:
                break
            transcript.append(line)
            m = re.search(r"on DDS domain (\d+)", line)
            if m:
                domain = m.group(1)
            if domain and re.search(r"\bt\s*=|sim|progress|%", line) and "hil run:" not in line:
                break
        if domain is None:
            fail("the secured run did not start:\n" + "".join(transcript))
        print("the secured run is going on domain %s; starting the intruders" % domain, flush=True)

        intruders = {
            "intruder-plain": [],
            "intruder-planner": ["--security", sec, "--security-identity", "planner"],
            "intruder-forged": ["--security", forged, "--security-identity", "planner"],
        }
        logs = {}
        for name, extra in intruders.items():
            logs[name] = os.path.join(tmp, name + ".log")
            # The run's timing and step timeout, as `hil node --run` would give: with another step
            # timeout its joint-state reader would not match, and it would be harmless anyway.
            p = subprocess.Popen([args.controller, "--robot", "spider4", "--law", "pid_ff", "--name", name,
                                  "--strength", "1000", "--timing", "lockstep", "--step-timeout", "2",
                                  "--dds", v, "--domain", domain, "--log-level", "debug"] + extra,
                                 stdout=subprocess.DEVNULL, stderr=open(logs[name], "w"))
            procs.append(p)
            intruders[name] = p
        try:
            rest, _ = run.communicate(timeout=180)
        except subprocess.TimeoutExpired:
            fail("the run did not end within 180 s (a 12 s lockstep run takes 5-20 s here)")
        transcript.append(rest)
        code = run.returncode
        planner_code = intruders["intruder-planner"].wait(timeout=30) if intruders["intruder-planner"].poll() is None \
            else intruders["intruder-planner"].returncode
        for name in ("intruder-plain", "intruder-forged"):
            p = intruders[name]
            if p.poll() is not None:
                print("%s exited on its own with %d" % (name, p.returncode))
            else:
                p.send_signal(signal.SIGTERM)
                p.wait(timeout=20)

        said = {}
        for line in "".join(transcript).splitlines():
            if re.search(r"SECURITY|handshake|permission", line):
                key = re.sub(r"\x1b\[[0-9;]*m", "", line)
                key = re.sub(r"^\S+ \S+ ", "", key)[:200]
                said[key] = said.get(key, 0) + 1
        print("--- what the run's processes' vendor said on the terminal about security:")
        for key, n in said.items() or [("(nothing)", 1)]:
            print("   %dx %s" % (n, key))
        for name in intruders:
            print("--- %s, what it was told:" % name)
            for line in vendor_lines(logs[name]) or ["(nothing about security)"]:
                print("   " + line)
        for proc in ("plant", "supervisor", "ctl-main"):
            lines = vendor_lines(os.path.join(out, "logs", proc + ".log"))
            if lines:
                print("--- %s's log on security:" % proc)
                for line in lines:
                    print("   " + line)
        if code != 0:
            fail("the secured run exited %d; its terminal's last lines:\n%s" %
                 (code, "\n".join("".join(transcript).splitlines()[-40:])))

        with open(os.path.join(out, "summary.json")) as f:
            summary = json.load(f)
        if not summary.get("ok"):
            fail("summary.json says not ok: %s" % summary.get("reasons"))
        if not summary.get("security") or summary["security"].get("folder") != os.path.abspath(sec):
            fail("summary.json does not name the security folder: %s" % summary.get("security"))
        if summary.get("unrequested_owner_changes", 0) != 0:
            fail("the owner changed %d times unasked" % summary["unrequested_owner_changes"])

        db = sqlite3.connect(os.path.join(out, "record.sqlite"))
        owners = dict(db.execute("SELECT owner, count(*) FROM truth GROUP BY owner").fetchall())
        # Step 0 goes out before any answer: nobody's is applied to it.
        others = db.execute("SELECT seq, owner FROM truth WHERE owner != 'ctl-main'").fetchall()
        heard = dict(db.execute("SELECT controller, count(*) FROM commands GROUP BY controller").fetchall())
        steps = db.execute("SELECT count(*) FROM truth").fetchone()[0]
        db.close()
        print("applied answers by owner: %s; commands the supervisor heard, by controller: %s" % (owners, heard))
        if others != [(0, "")] or owners.get("ctl-main") != steps - 1:
            fail("a step was not answered by the run's controller: %s of %d steps (first others: %s)"
                 % (owners, steps, others[:5]))
        if any(name.startswith("intruder") for name in heard):
            fail("the supervisor heard an intruder's commands: %s" % heard)

        # A controller makes its readers first: the planner's permissions stop it at the first topic
        # they do not name (joint states), before it could ask for the torque-command writer they do
        # not name either. Cyclone DDS refuses the topic itself, Fast DDS the reader on it.
        planner_log = open(logs["intruder-planner"], errors="replace").read()
        refused = re.search(r"could not create (a reader on|a writer on|topic) '([^']+)' \(security is on", planner_log)
        if planner_code == 0 or not refused:
            fail("the planner identity's controller was not refused by its access control (exit %s):\n%s"
                 % (planner_code, planner_log[-1500:]))
        print("intruder-planner refused by its own access control: %s '%s' (exit %d)"
              % (refused.group(1), refused.group(2), planner_code))

        # The same scenario in one process: security must change no number.
        bout = os.path.join(tmp, "batch")
        bargv = [args.batch, "--scenario", args.scenario, "--out", bout]
        for s in sets:
            bargv += ["--set", s]
        run_checked(bargv, "hil-batch")
        with open(os.path.join(bout, "summary.json")) as f:
            batch = json.load(f)
        for key in ("rmse_cartesian_m", "rmse_joint", "max_cartesian_error_m"):
            a, b = summary[key], batch[key]
            if a != b:
                fail("%s: secured DDS run %r, in one process %r" % (key, a, b))
        if summary["samples"] != batch["samples"]:
            fail("samples: secured DDS run %r, in one process %r" % (summary["samples"], batch["samples"]))

        # The tools join a secured run with the folder the run's description names.
        out2 = os.path.join(tmp, "stopped")
        second = hil_run(out2)
        while True:
            line = second.stdout.readline()
            if not line or line.startswith("progress"):
                break
        stop = subprocess.run([args.launch, "stop", "--run", out2], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                              text=True, timeout=60)
        second.communicate(timeout=120)
        if stop.returncode != 0 or second.returncode != 5:
            fail("hil stop on the secured run: %s (exit %d), the run exited %s (5 expected: interrupted)"
                 % (stop.stdout.strip(), stop.returncode, second.returncode))
        print(stop.stdout.strip())

        other = "cyclonedds" if v == "fastdds" else "fastdds"
        mixed = hil_run(os.path.join(tmp, "mixed"), ["controllers.0.dds=" + other])
        mixed_said, _ = mixed.communicate(timeout=60)
        if mixed.returncode != 2 or "one DDS vendor" not in mixed_said or "ctl-main on " + other not in mixed_said:
            fail("a secured run across vendors was not refused (exit %d): %s" % (mixed.returncode, mixed_said[-800:]))
        said = [l for l in mixed_said.splitlines() if "one DDS vendor" in l][0]
        print("refused as it should be: " + said[:200] + " ...")
        print("PASS: %s, secured: %d steps all by ctl-main, RMSE %.6g um equal to the run in one process"
              % (v, steps, summary["rmse_cartesian_m"] * 1e6))
    finally:
        # The launcher stops its processes on SIGTERM; a SIGKILL would leave them behind.
        for p in procs:
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        if os.environ.get("HIL_KEEP_TEST_FILES"):
            print("kept " + tmp)
        else:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    signal.signal(signal.SIGTERM, lambda *_: fail("terminated"))
    main()
