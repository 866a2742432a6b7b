#!/usr/bin/env bash
# deploy/rt/check-target.sh tells the truth about this machine: its JSON parses; the kernel
# release and preemption model are what uname shows; rlimits are what ulimit shows; SCHED_FIFO
# is reported permitted exactly when chrt can get it; the isolated CPUs are the kernel's; the
# cyclictest figures are consistent (min <= avg <= max, the number of samples the period and
# duration give) and judged against the period's budget; the exit status is 0 exactly when
# nothing is missing. Without privileges it says what it could not check. Bad options give
# exit 2 and a message naming the option.
#
#   check_target_test.sh CHECK_TARGET
set -uo pipefail
check=$1
work=$(mktemp -d "${TMPDIR:-/tmp}/hil-check-test.XXXXXX")
trap 'rm -rf "$work"' EXIT
failures=0
bad() { echo "FAIL: $*"; failures=$((failures + 1)); }

"$check" --json --robot spider4 --duration-s 2 --cpu 0 >"$work/out.json" 2>"$work/err"
rc=$?
[ $rc -eq 0 ] || [ $rc -eq 1 ] || bad "exit status $rc, expected 0 or 1: $(cat "$work/err")"
python3 -m json.tool "$work/out.json" >/dev/null || bad "the JSON does not parse"

# The facts, taken independently of the script.
fifo_ok=false
chrt -f 80 true 2>/dev/null && fifo_ok=true
python3 - "$work/out.json" "$rc" "$(uname -r)" "$(uname -v)" "$(ulimit -r)" "$(ulimit -l)" "$fifo_ok" \
  "$(cat /sys/devices/system/cpu/isolated 2>/dev/null)" "$(cat /sys/kernel/realtime 2>/dev/null)" <<'PY' || failures=$((failures + 1))
import json, sys
path, rc, release, version, rtprio, memlock, fifo_ok, isolated, realtime = sys.argv[1:]
d = json.load(open(path))
errors = []
def expect(cond, what):
    if not cond:
        errors.append(what)
k = d["kernel"]
words = version.split()
model = next((w for w in ("PREEMPT_RT", "PREEMPT_DYNAMIC", "PREEMPT_LAZY", "PREEMPT") if w in words), "none")
expect(k["release"] == release, f"kernel release {k['release']} != uname -r {release}")
expect(k["version"] == version, f"kernel version {k['version']!r} != uname -v {version!r}")
expect(k["preempt_model"] == model, f"preemption model {k['preempt_model']} but uname -v says {model} ({version})")
expect(k["preempt_rt"] == (model == "PREEMPT_RT" or realtime == "1"), "preempt_rt disagrees with uname -v / /sys/kernel/realtime")
if not k["preempt_rt"]:
    expect(any("PREEMPT_RT kernel" in m for m in d["missing"]), "a non-RT kernel is not reported missing")
lim = d["limits"]
expect(str(lim["rtprio"]) == rtprio, f"rtprio {lim['rtprio']} != ulimit -r {rtprio}")
expect(str(lim["memlock_kib"]) == memlock, f"memlock {lim['memlock_kib']} != ulimit -l {memlock}")
expect(d["sched_fifo"]["permitted"] == (fifo_ok == "true"), f"SCHED_FIFO permitted {d['sched_fifo']['permitted']}, chrt says {fifo_ok}")
expect(d["cpus"]["isolated"] == isolated, f"isolated CPUs {d['cpus']['isolated']!r} != kernel's {isolated!r}")
expect(d["period_us"] == 400 and d["budget_us"] == 100, "spider4: period 400 µs, budget 25% = 100 µs")
c = d["cyclictest"]
if fifo_ok == "true":
    expect(c["ran"], "cyclictest did not run although SCHED_FIFO is permitted")
if c["ran"]:
    expect(c["min_us"] <= c["avg_us"] <= c["max_us"], f"min {c['min_us']} avg {c['avg_us']} max {c['max_us']} out of order")
    expected = 2 * 1_000_000 // 400
    expect(abs(c["samples"] - expected) <= expected // 50, f"{c['samples']} samples, expected about {expected}")
    expect(c["cpu"] == 0 and "-a 0" in c["command"], "cyclictest not pinned to --cpu 0")
    late = c["max_us"] > d["budget_us"]
    expect(late == any("wake-up latency" in m for m in d["missing"]), "latency over budget not reported missing, or reported when within")
else:
    expect(any("wake-up latency" in m or "cyclictest" in m for m in d["not_checked"]), "no cyclictest and not said so")
expect(d["ready"] == (len(d["missing"]) == 0), "ready disagrees with the missing list")
expect((rc == "0") == d["ready"], f"exit status {rc} but ready is {d['ready']}")
for e in errors:
    print("FAIL:", e)
print(f"checked: {k['preempt_model']} kernel {k['release']}, FIFO {d['sched_fifo']['permitted']}, "
      f"cyclictest max {c['max_us']} µs, ready {d['ready']}, exit {rc}")
sys.exit(1 if errors else 0)
PY

# The text report gives the same verdict and says it plainly.
"$check" --robot spider4 --duration-s 1 >"$work/out.txt" 2>&1
rc_text=$?
if [ $rc_text -eq 0 ]; then grep -q '^READY' "$work/out.txt" || bad "exit 0 without READY"
else grep -q '^NOT READY. Missing:' "$work/out.txt" || bad "exit $rc_text without 'NOT READY. Missing:'"; fi
grep -q "^preemption    $(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["kernel"]["preempt_model"])' "$work/out.json")" "$work/out.txt" ||
  bad "the text report shows another preemption model"

# Without privileges: nothing it cannot know is claimed.
if [ "$(id -u)" -eq 0 ] && command -v setpriv >/dev/null 2>&1; then
  (cd / && setpriv --reuid=65534 --regid=65534 --clear-groups "$check" --json --duration-s 1 >"$work/nobody.json" 2>&1)
  rc_nobody=$?
  python3 - "$work/nobody.json" "$rc_nobody" <<'PY' || failures=$((failures + 1))
import json, sys
d = json.load(open(sys.argv[1])); rc = sys.argv[2]
errors = []
if d["limits"]["euid"] != 65534: errors.append("not run as nobody")
if d["sched_fifo"]["permitted"]: errors.append("nobody cannot have SCHED_FIFO here, yet it says permitted")
if d["cyclictest"]["ran"]: errors.append("cyclictest cannot run unprivileged")
if not any("cyclictest" in m for m in d["not_checked"]): errors.append("does not say the latency was not checked")
if rc != "1" or d["ready"]: errors.append(f"unprivileged: exit {rc}, ready {d['ready']}; expected not ready")
for e in errors: print("FAIL (nobody):", e)
print("unprivileged run: not ready, not checked:", "; ".join(d["not_checked"]))
sys.exit(1 if errors else 0)
PY
fi

usage_error() {  # EXPECTED ARGS...
  local expected=$1
  shift
  local msg rc
  msg=$("$check" "$@" 2>&1)
  rc=$?
  [ $rc -eq 2 ] || { bad "check-target.sh $* exited $rc, expected 2"; return; }
  [[ $msg == *"$expected"* ]] || { bad "check-target.sh $*: message does not name '$expected': $msg"; return; }
  echo "ok usage error: ${msg%%$'\n'*}"
}
usage_error "--period-us '10': expected a whole number of microseconds" --period-us 10
usage_error "--period-us 'fast'" --period-us fast
usage_error "--robot 'scara': expected arrow or spider4" --robot scara
usage_error "--duration-s '0'" --duration-s 0
usage_error "--cpu '999': no such online CPU" --cpu 999
usage_error "--cpu 'x'" --cpu x
usage_error "--priority '100': expected a whole number 1-99" --priority 100
usage_error "unknown option '--jsn'" --jsn
usage_error "option --duration-s needs a value" --duration-s
usage_error "--period-us and --robot both set the period" --period-us 200 --robot arrow

[ $failures -eq 0 ] || { echo "check_target_test: $failures failure(s)"; exit 1; }
echo "check_target_test: ok"
