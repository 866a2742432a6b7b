#!/usr/bin/env bash
# The controller on a separate host, as a user deploys it: two network namespaces joined by a veth
# pair stand in for the bench host (plant, planner, supervisor, launched by `hil run --external`)
# and the real-time target (the controller, started by hand with the `hil node` line the launcher
# prints). Real UDP between them, no shared memory, each side with its own rendered
# deploy/transport file (the mixed layout: Fast DDS and Cyclone DDS together without multicast).
#
#  0. A run whose external controller never appears fails after --wait-external, naming it.
#  1. Lockstep, controller on Cyclone DDS and on Fast DDS (the rest on the other vendor): the
#     run across hosts gives the same numbers, bit for bit, as the same scenario on one host.
#  2. Lockstep with 10 % of the target's UDP packets dropped both ways (nftables, counted): the
#     middleware repairs every loss, so the numbers are again the same (or a late step is
#     counted by the plant and the controller).
#  3. Real time, clean and with the same loss: the clean run completes and reports its misses;
#     the lossy one completes or brakes to a safe stop; either way every step is accounted for:
#     applied in time, counted late, or held while braked.
#  4. Secured (DDS Security, every process on Cyclone DDS): the bench makes the security folder,
#     the target gets a copy without the CAs' keys, and the run across hosts gives the numbers of
#     the unsecured one-host run of step 1, bit for bit.
#
#   two_hosts_run.sh SUBNET DOMAIN RENDER LAUNCH SCENARIO_DIR
set -euo pipefail
subnet=$1 domain=$2 RENDER=$3 LAUNCH=$4 scenarios=$5
# The hosts are made and removed with the user's tool, deploy/two-hosts.sh (RENDER's parent dir).
TWO_HOSTS=$(cd "$(dirname "$RENDER")/.." && pwd)/two-hosts.sh
name=t$(($$ % 10000000))
work=$(mktemp -d "${TMPDIR:-/tmp}/hil-two-hosts-test.XXXXXX")
export HIL_TWO_HOSTS_STATE=$work/state HIL_TWO_HOSTS_NAME=$name
started=()
cleanup() {
  local pid
  for pid in "${started[@]+"${started[@]}"}"; do kill "$pid" 2>/dev/null || true; done
  "$TWO_HOSTS" down --name "$name" >/dev/null 2>&1 || true
  rm -rf "$work"
}
trap cleanup EXIT
trap 'exit 130' INT TERM
fail() {
  echo "FAIL: $*" >&2
  exit 1
}
start_on() {  # HOST LOGFILE CMD...: in the background on that host, with its DDS files
  local host=$1 log=$2
  shift 2
  "$TWO_HOSTS" exec "$host" "$@" >"$log" 2>&1 &
  started+=($!)
  last_pid=$!
}
"$TWO_HOSTS" up --name "$name" --subnet "$subnet" || fail "could not make the two hosts"

one_host() {  # SCENARIO OUT: everything on this machine, loopback defaults
  "$LAUNCH" --domain "$domain" run "$1" --out "$2" --log-level warn >"$2.log" 2>&1 ||
    { sed 's/^/  | /' "$2.log" >&2; fail "one-host run of $1 failed"; }
}

two_hosts() {  # SCENARIO OUT -> launcher's exit status in $status
  local scenario=$1 out=$2 line cmd
  start_on bench "$out.launcher.log" "$LAUNCH" --domain "$domain" run "$scenario" \
    --out "$out" --external ctl-target --wait-external 60 --log-level info
  local launcher=$last_pid
  for _ in $(seq 200); do
    line=$(grep -m1 '^external ctl-target: ' "$out.launcher.log" || true)
    [ -n "$line" ] && break
    sleep 0.05
  done
  [ -n "$line" ] || { sed 's/^/  | /' "$out.launcher.log" >&2; fail "the launcher printed no command for ctl-target"; }
  # What a user copies to the target's shell: `hil node controller ...`, `hil` being ./hil.
  cmd=${line#external ctl-target: hil }
  # A secured run's line names the bench's security folder; the target has its own copy.
  if [ -n "${TARGET_SECURITY_FROM:-}" ]; then cmd=${cmd//"$TARGET_SECURITY_FROM"/"$TARGET_SECURITY_TO"}; fi
  eval "set -- $cmd"
  start_on target "$out.controller.log" "$LAUNCH" "$@"
  status=0
  wait "$launcher" || status=$?
  grep -q "ctl-target on .* user-configured transport" "$out.controller.log" ||
    { sed 's/^/  | /' "$out.controller.log" >&2; fail "the controller did not run on the target's file"; }
}

metrics() {  # SUMMARY -> the accuracy figures, exactly as recorded
  python3 -c 'import json,sys; s=json.load(open(sys.argv[1]))
print(" ".join(repr(s[k]) for k in ("samples","rmse_cartesian_m","rmse_joint","mse_cartesian_m","mse_joint","max_cartesian_error_m","saturation_count")))' "$1"
}

# What could make two lockstep runs differ, as each run recorded it.
explain() {  # SUMMARY
  python3 -c 'import json,sys; s=json.load(open(sys.argv[1]))
ctl=[n for n in s["nodes"] if n.startswith("ctl")]
print("late", s["late_commands"], "rejected", s["rejected_commands"], "without desired", s["samples_without_desired"],
      "safe stops", s["safe_stops"], "foreign", [f["node"] + "/" + f["run_id"] for f in s.get("foreign_participants", [])],
      "events", s["events"], "controller:", [s["nodes"][c]["message"][:160] for c in ctl], "plant:", s["nodes"]["plant"]["message"])' "$1"
}

same_numbers() {  # LABEL ONE_HOST_OUT TWO_HOSTS_OUT
  local a b kept
  a=$(metrics "$2/summary.json") b=$(metrics "$3/summary.json")
  echo "$1: one host: $a"
  echo "$1: two hosts: $b"
  if [ "$a" != "$b" ]; then
    echo "  one host:  $(explain "$2/summary.json")" >&2
    echo "  two hosts: $(explain "$3/summary.json")" >&2
    # Kept for whoever looks next (the work folder goes on exit).
    kept=${TMPDIR:-/tmp}/hil-two-hosts-differed-$name
    mkdir -p "$kept" && cp -r "$2" "$3" "$kept/" && echo "  both runs kept in $kept" >&2
    fail "$1: the run across hosts differs from the one-host run"
  fi
}

dropped() { "$TWO_HOSTS" dropped --name "$name"; }

# 0. An external process that never appears: the run fails after --wait-external, naming it.
status=0
"$TWO_HOSTS" exec bench "$LAUNCH" --domain "$domain" run "$scenarios/two-hosts-cyclone-controller.yaml" \
  --out "$work/absent" --external ctl-target --wait-external 3 --log-level warn >"$work/absent.log" 2>&1 || status=$?
[ "$status" -ne 0 ] || fail "a run whose external controller never came did not fail"
grep -q "discovery timed out after 3 s waiting for: ctl-target (not seen)" "$work/absent/logs/supervisor.log" ||
  { sed 's/^/  | /' "$work/absent.log" "$work/absent/logs/supervisor.log" >&2; fail "the failure does not name ctl-target"; }
echo "absent external process: $(grep -o 'discovery timed out.*' "$work/absent/logs/supervisor.log" | head -1)"

# 1. Across hosts equals one host, with either vendor on the target.
for which in cyclone fastdds; do
  scenario=$scenarios/two-hosts-$which-controller.yaml
  one_host "$scenario" "$work/one-$which"
  two_hosts "$scenario" "$work/two-$which"
  [ "$status" -eq 0 ] || { sed 's/^/  | /' "$work/two-$which.launcher.log" >&2; fail "two-host run ($which) failed"; }
  same_numbers "lockstep, controller on $which" "$work/one-$which" "$work/two-$which"
done

check_realtime() {  # LABEL OUT STATUS: the run completed or braked, and every step is accounted for
  python3 - "$1" "$2/summary.json" "$3" <<'EOF'
import json, re, sys
label, s, status = sys.argv[1], json.load(open(sys.argv[2])), int(sys.argv[3])
plant = s["nodes"]["plant"]
late, rejected, safe_stops = plant["late_commands"], plant["rejected_commands"], s["safe_stops"]
jitter = re.search(r"jitter p50 ([0-9.]+) us p99 ([0-9.]+) us max ([0-9.]+) us", plant["message"])
print(f"{label}: {s['samples']} of {s['expected_samples']} steps, late {s['late_commands']}, "
      f"deadline misses {s['deadline_misses']}, safe stops {safe_stops}, "
      f"round trip p50 {s['latency_us']['p50']:.0f} us p99 {s['latency_us']['p99']:.0f} us"
      + (f", plant tick lateness p50 {jitter.group(1)} us p99 {jitter.group(2)} us" if jitter else "")
      + f"; exit status {status}")
assert s["samples"] == s["expected_samples"], "steps missing from the record"
assert s["late_commands"] == late, "the summary's late count is the plant's"
assert status == 0 or safe_stops > 0, f"the run failed without braking: {s.get('failure')}"
applied = s["latency_us"]["samples"]  # steps whose command was applied in time
# Truth k+1 shows how step k's command went, so the truths show steps 0 .. n-2; the plant's late
# count also covers the last step, n-1.
accounted = applied + late + rejected
if safe_stops == 0:
    # Every step either applied an answer in time or held the last command.
    assert s["samples"] - 1 <= accounted <= s["samples"], (applied, late, rejected, s["samples"])
else:
    assert accounted <= s["samples"], (applied, late, rejected, s["samples"])
EOF
}

# Real time across hosts, clean link: the run completes (the scenario's watchdog is 0.8 s wide,
# so a loaded machine's stalls are counted rather than braked on) and reports its misses.
two_hosts "$scenarios/two-hosts-realtime.yaml" "$work/realtime"
check_realtime "real time" "$work/realtime" "$status"
[ "$status" -eq 0 ] || fail "the real-time run across hosts did not complete"

# 2. Lossy link, lockstep: still the same numbers.
"$TWO_HOSTS" loss 10 --name "$name"
# The same scenario with a 30 s step timeout: the plant waits for a repair instead of holding
# the command after 2 s (a slower repair was seen once), so no step may be late and the numbers
# must equal the clean run's: 10 % loss changes nothing in lockstep, enforced.
scenario=$work/two-hosts-lossy.yaml
sed -e "s#^program: \.\./#program: $scenarios/../#" "$scenarios/two-hosts-cyclone-controller.yaml" >"$scenario"
echo "step_timeout_s: 30" >>"$scenario"
two_hosts "$scenario" "$work/lossy"
[ "$status" -eq 0 ] || { sed 's/^/  | /' "$work/lossy.launcher.log" >&2; fail "lockstep run over the lossy link failed"; }
lost_lockstep=$(dropped)
[ "$lost_lockstep" -gt 0 ] || fail "the loss rule dropped nothing"
late=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["late_commands"])' "$work/lossy/summary.json")
[ "$late" -eq 0 ] || fail "lockstep over the lossy link: $late step(s) late even with a 30 s step timeout"
same_numbers "lockstep, 10 % loss ($lost_lockstep packets dropped)" "$work/one-cyclone" "$work/lossy"

# 3. Real time over the lossy link: completes or brakes, every step accounted for.
two_hosts "$scenarios/two-hosts-realtime.yaml" "$work/realtime-lossy"
check_realtime "real time, 10 % loss ($(($(dropped) - lost_lockstep)) packets dropped)" "$work/realtime-lossy" "$status"
"$TWO_HOSTS" loss 0 --name "$name"

# 4. Secured across hosts: one vendor (a secured run refuses a mix), the target with the folder
# minus ca/ (deploy/security/README.md).
"$LAUNCH" security init "$work/security" >/dev/null || fail "hil security init failed"
cp -r "$work/security" "$work/target-security" && rm -rf "$work/target-security/ca"
scenario=$work/two-hosts-secured.yaml
sed -e "s#^program: \.\./#program: $scenarios/../#" -e 's/dds: fastdds/dds: cyclonedds/' \
  -e 's/{planner: fastdds, supervisor: fastdds}/{planner: cyclonedds, supervisor: cyclonedds}/' \
  "$scenarios/two-hosts-cyclone-controller.yaml" >"$scenario"
printf 'security: true\nsecurity_folder: %s\n' "$work/security" >>"$scenario"
TARGET_SECURITY_FROM=$work/security TARGET_SECURITY_TO=$work/target-security two_hosts "$scenario" "$work/secured"
[ "$status" -eq 0 ] || { sed 's/^/  | /' "$work/secured.launcher.log" >&2; fail "the secured run across hosts failed"; }
grep -q "ctl-target on cyclonedds .*secured as controller" "$work/secured.controller.log" ||
  { sed 's/^/  | /' "$work/secured.controller.log" >&2; fail "the target's controller did not run secured"; }
same_numbers "lockstep, secured across hosts, all on Cyclone DDS" "$work/one-cyclone" "$work/secured"
echo "two_hosts_run: ok"
