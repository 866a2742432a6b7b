#!/bin/bash
# Lockstep numbers must not depend on load (issue 13, item 3): the same short scenario on every
# vendor pairing of plant and controller, ROUNDS times, beside two busy loops that keep both cores
# of these machines full and stalls of the run's processes. Every run must record the same figures and the same signals.csv (its
# wall-clock columns aside, which summary.json names) as the first, to the last bit.
#   lockstep_under_load.sh HIL_LAUNCH SCENARIO [ROUNDS]
# Label `stress`: not in ./hil test; run it with `ctest --test-dir build -L stress`.
set -euo pipefail
launch=$1 scenario=$2 rounds=${3:-3}
work=$(mktemp -d "${TMPDIR:-/tmp}/hil-stress-XXXXXX")
busy=()
cleanup() {
  for p in "${busy[@]}"; do kill "$p" 2>/dev/null || true; done
  rm -rf "$work"
}
trap cleanup EXIT
for _ in 1 2; do
  bash -c 'while :; do :; done' &
  busy+=($!)
done
# And stalls: every 0.7 s one process of a run here (plant, controller, planner or supervisor, by
# turns) is SIGSTOPped for 0.3 s, longer than the 200 ms liveliness lease that used to decide
# ownership in lockstep (a 1 s stop then changed the RMSE in the 8th digit), shorter than the
# 2 s step timeout. "[h]il" keeps pgrep from matching this shell.
bash -c 'i=0; roles=(plant controller planner supervisor); while :; do
  sleep 0.7; role=${roles[$((i++ % 4))]}
  for p in $(pgrep -f "[h]il-$role .*--run-id [0-9]+-"); do kill -STOP "$p" 2>/dev/null; sleep 0.3; kill -CONT "$p" 2>/dev/null; done
done' &
busy+=($!)

# The figures a lockstep run must repeat, and a digest of signals.csv without its wall-clock columns.
fingerprint() {  # RUN_DIR
  python3 - "$1" <<'PY'
import csv, hashlib, json, sys
run = sys.argv[1]
s = json.load(open(run + "/summary.json"))
keys = ["samples", "expected_samples", "lost_samples", "samples_without_desired", "rmse_cartesian_m", "rmse_joint",
        "mse_cartesian_m", "mse_joint", "max_cartesian_error_m", "saturation_count", "safe_stops",
        "measured_from_encoders", "diagnostics"]
wall = set(s["wall_clock_csv_columns"])
digest = hashlib.sha256()
with open(run + "/signals.csv") as f:
    rows = csv.reader(f)
    header = next(rows)
    keep = [i for i, name in enumerate(header) if name not in wall]
    for row in [header] + list(rows):
        digest.update((",".join(row[i] for i in keep) + "\n").encode())
print(json.dumps({k: s.get(k) for k in keys}, sort_keys=True) + " csv " + digest.hexdigest())
PY
}

first="" first_run=""
for round in $(seq "$rounds"); do
  for plant in fastdds cyclonedds; do
    for controller in fastdds cyclonedds; do
      run=$work/$round-$plant-$controller
      if ! "$launch" run "$scenario" --out "$run" --log-level warn --set "plant.dds=$plant" \
          --set "controllers.0.dds=$controller" --set "vendors.planner=$plant" \
          --set "vendors.supervisor=$controller" >"$run.log" 2>&1; then
        sed 's/^/  | /' "$run.log" >&2
        echo "FAIL: round $round, plant on $plant, controller on $controller: the run failed" >&2
        exit 1
      fi
      print=$(fingerprint "$run")
      echo "round $round, plant $plant, controller $controller: $(cut -c1-160 <<<"$print")"
      if [ -z "$first" ]; then
        first=$print first_run=$run
      elif [ "$print" != "$first" ]; then
        echo "FAIL: round $round, plant on $plant, controller on $controller differs from $(basename "$first_run"):" >&2
        diff <(tr ',' '\n' <<<"$first") <(tr ',' '\n' <<<"$print") >&2 || true
        kept=${TMPDIR:-/tmp}/hil-stress-differed
        rm -rf "$kept" && mkdir -p "$kept" && cp -r "$first_run" "$run" "$kept/"
        echo "  both runs kept in $kept" >&2
        exit 1
      fi
    done
  done
done
echo "all $((rounds * 4)) runs gave the same numbers beside two busy loops"
