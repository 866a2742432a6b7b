#!/usr/bin/env bash
# deploy/rt/hil-controller@.service is a unit systemd accepts, and what it starts is a
# controller that gets every real-time setting it asks for: the unit's ExecStart is expanded
# with controller.env.example exactly as systemd does (${VAR} one word, $VAR split on spaces),
# started with the unit's scheduling (SCHED_FIFO at CPUSchedulingPriority on CPUAffinity) inside
# a fresh network namespace (loopback only), and must log memory lock, SCHED_FIFO and CPU pinning
# as granted (it runs with --rt-insist, so a refusal would be exit 3), run its control thread at
# --rt-priority above the other threads, and exit 0 on SIGTERM as `systemctl stop` sends.
#
#   systemd_unit_test.sh RT_DIR PROJECT_DIR [CONTROLLER_BINARY]
set -euo pipefail
rt=$1 project=$2 controller=${3:-}
unit=$rt/hil-controller@.service
envfile=$rt/controller.env.example
work=$(mktemp -d "${TMPDIR:-/tmp}/hil-unit-test.XXXXXX")
ns=hdu$$
pid=""
cleanup() {
  [ -z "$pid" ] || kill "$pid" 2>/dev/null || true
  for p in $(ip netns pids "$ns" 2>/dev/null); do kill -9 "$p" 2>/dev/null || true; done
  ip netns del "$ns" 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

setting() { sed -n "s/^$1=//p" "$unit" | tail -1; }
envval() { sed -n "s/^$1=//p" "$envfile" | tail -1; }

# 1. The real-time settings are there and agree with the example environment.
[ "$(setting CPUSchedulingPolicy)" = fifo ] || fail "CPUSchedulingPolicy is not fifo"
[ "$(setting LimitMEMLOCK)" = infinity ] || fail "LimitMEMLOCK is not infinity"
unit_prio=$(setting CPUSchedulingPriority) rtprio_limit=$(setting LimitRTPRIO) affinity=$(setting CPUAffinity)
ctl_prio=$(envval HIL_RT_PRIORITY) ctl_cpu=$(envval HIL_CPU)
[ "$ctl_prio" -le "$rtprio_limit" ] || fail "HIL_RT_PRIORITY $ctl_prio is above LimitRTPRIO $rtprio_limit"
[ "$unit_prio" -lt "$ctl_prio" ] || fail "the control thread ($ctl_prio) must run above the other threads ($unit_prio)"
[[ " $affinity " == *" $ctl_cpu "* ]] || fail "HIL_CPU $ctl_cpu is not in CPUAffinity ($affinity)"
grep -q -- '--rt-insist' "$unit" || fail "ExecStart lacks --rt-insist"
echo "ok: FIFO $unit_prio for the process, $ctl_prio for the control thread (LimitRTPRIO $rtprio_limit), CPU $ctl_cpu in CPUAffinity $affinity"

# 2. systemd itself accepts the unit (paths pointed at this build, the user at root). Both are
#    required: a test that skips what it cannot do would pass without having checked the unit.
command -v systemd-analyze >/dev/null 2>&1 || fail "systemd-analyze not found (Debian package systemd, in deploy/debian-packages.txt)"
[ -n "$controller" ] && [ -x "$controller" ] || fail "no controller binary given (expected the built hil-controller as the third argument)"
sed -e "s#/opt/hil/bin/hil-controller#$controller#" -e "s#/etc/hil/controller-%i.env#$envfile#" \
    -e 's#^User=hil#User=root#' -e 's#^Group=hil#Group=root#' "$unit" >"$work/hil-controller@test.service"
diag=$(systemd-analyze verify "$work/hil-controller@test.service" 2>&1 || true)
[ -z "$diag" ] || fail "systemd-analyze verify: $diag"
echo "ok: systemd-analyze verify has nothing to say"

# 3. Start what the unit starts.
"$project/deploy/transport/render.sh" --vendor cyclonedds --layout loopback --out "$work/cyclonedds.xml" >/dev/null
"$project/deploy/transport/render.sh" --vendor fastdds --layout loopback --out "$work/fastdds.xml" >/dev/null
mapfile -t argv < <(python3 - "$unit" "$envfile" "$controller" "$work" <<'PY'
import re, sys
unit, envfile, controller, work = sys.argv[1:]
text = open(unit).read().replace("\\\n", " ")
line = next(l for l in text.splitlines() if l.startswith("ExecStart="))[len("ExecStart="):]
env = {}
for l in open(envfile):
    l = l.strip()
    if l and not l.startswith("#") and "=" in l:
        k, v = l.split("=", 1)
        env[k] = v
out = []
for tok in line.split():
    m = re.fullmatch(r"\$\{(\w+)\}", tok)
    if m:
        out.append(env[m.group(1)])        # ${VAR}: exactly one word
        continue
    m = re.fullmatch(r"\$(\w+)", tok)
    if m:
        out.extend(env.get(m.group(1), "").split())  # $VAR: split, nothing if empty
        continue
    out.append(tok)
out[0] = controller
print("\n".join(out))
PY
)
echo "ExecStart expands to: ${argv[*]}"
ip netns add "$ns"
ip netns exec "$ns" ip link set lo up
log=$work/controller.log
# The example points the transport at /etc/hil; here at this tree's loopback files.
ip netns exec "$ns" env -i PATH="$PATH" HIL_DOMAIN_ID=101 HIL_GAINS_DIR="$project/controller/gains" \
  HIL_ROBOTS_DIR="$project/robots" CYCLONEDDS_URI="file://$work/cyclonedds.xml" \
  FASTRTPS_DEFAULT_PROFILES_FILE="$work/fastdds.xml" \
  taskset -c "${affinity// /,}" chrt -f "$unit_prio" "${argv[@]}" >"$log" 2>&1 &
pid=$!
for i in $(seq 50); do
  grep -q "real-time cpu affinity" "$log" && break
  kill -0 "$pid" 2>/dev/null || break
  sleep 0.1
done
sleep 0.5
kill -0 "$pid" 2>/dev/null || { sed 's/^/  | /' "$log" >&2; fail "the controller exited at start"; }
threads=$(ps -L -o cls=,rtprio=,psr= -p "$(pgrep -P "$pid" -x hil-controller || echo "$pid")" || true)
kill -TERM "$pid"
rc=0
wait "$pid" || rc=$?
pid=""
sed 's/^/  | /' "$log"
grep -q "mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT) granted" "$log" || fail "memory lock not granted"
grep -q "SCHED_FIFO priority $ctl_prio granted for the control thread" "$log" || fail "SCHED_FIFO $ctl_prio not granted"
grep -q "pin the control thread to CPU $ctl_cpu granted" "$log" || fail "CPU $ctl_cpu not granted"
[ "$rc" -eq 0 ] || fail "the controller exited $rc on SIGTERM (expected 0)"
echo "threads (policy, rt priority, cpu):"
echo "$threads" | sed 's/^/  /'
echo "$threads" | grep -Eq "^ *FF +$ctl_prio +$ctl_cpu *$" || fail "no thread at FIFO $ctl_prio on CPU $ctl_cpu"
echo "$threads" | grep -Eq "^ *FF +$unit_prio " || fail "no thread at the unit's FIFO $unit_prio"
if echo "$threads" | grep -Eqv "^ *FF "; then fail "a thread is not SCHED_FIFO"; fi
echo "systemd_unit_test: ok"
