#!/usr/bin/env bash
# A lockstep run on Fast DDS sends no stream of GAPs. Fast DDS 2.9's volatile writers kept one
# early sample in their history now and then; every heartbeat then carried a GAP from it to the
# newest sample, which each reader walks one sequence number at a time. On the command writer
# that crawled lockstep runs until the plant braked (dds/src/fastdds_backend.cpp,
# keep_history_contiguous). The runs here are short, so no crawl: what is checked is the stream
# itself (before the fix, in one of three such runs: a status writer's GAP from sequence 3 to the
# newest, 145 of them, about 10 a second). The capture is on the loopback of a namespace made and
# removed here.
set -euo pipefail
launch=$1
scenario=$2
capture=$(dirname "$0")/rtps_gaps.py
most_gaps=10   # a reader matched late gets a GAP or two for what it missed; a stream is ~10 a second
ns=hilgaps$$
work=$(mktemp -d)
capture_pid=""

cleanup() {
  [ -n "$capture_pid" ] && kill "$capture_pid" 2>/dev/null || true
  ip netns del "$ns" 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT

if ! ip netns add "$ns" 2>/dev/null; then
  echo "heartbeat_gaps: cannot create a network namespace (needs root and iproute2)" >&2
  exit 1
fi
ip netns exec "$ns" ip link set lo up
# 0.5 % of the datagrams dropped, as a loaded machine's full sockets or a real network do (the
# runs where the stuck samples were first seen had it).
ip netns exec "$ns" nft -f - <<'NFT'
table inet lossy {
  chain input {
    type filter hook input priority 0; policy accept;
    meta l4proto udp numgen random mod 1000 < 5 drop
  }
}
NFT

# The sample gets stuck, if at all, at a run's start: three runs.
for run in 1 2 3; do
  ip netns exec "$ns" python3 "$capture" > "$work/gaps$run.txt" &
  capture_pid=$!
  for _ in $(seq 1 50); do grep -q ready "$work/gaps$run.txt" 2>/dev/null && break; sleep 0.1; done
  grep -q ready "$work/gaps$run.txt" || { echo "heartbeat_gaps: the capture did not start" >&2; exit 1; }
  if ! ip netns exec "$ns" "$launch" run "$scenario" --set duration_s=4 --out "$work/run$run" > "$work/run$run.log" 2>&1; then
    echo "heartbeat_gaps: run $run failed; its last lines:" >&2
    tail -20 "$work/run$run.log" >&2
    exit 1
  fi
  kill -TERM "$capture_pid"
  wait "$capture_pid" || true
  capture_pid=""
done

python3 - "$most_gaps" "$work"/gaps?.txt <<'PY'
import json, sys
most = int(sys.argv[1])
bad = False
for run, path in enumerate(sys.argv[2:], 1):
    lines = open(path).read().split("\n")
    result = json.loads(next(l for l in lines if l.startswith("{")))
    print(f"run {run}: RTPS datagrams captured: {result['rtps_datagrams']}")
    if result["rtps_datagrams"] < 10000:
        sys.exit("heartbeat_gaps: the capture saw too little of the run to judge it")
    for key, entry in sorted(result["gaps"].items()):
        print(f"  GAPs of {key}: {entry['gaps']}, widest {entry['widest']} sequence numbers, last {entry['last']}")
        if entry["gaps"] > most:
            bad = True
if bad:
    sys.exit(f"heartbeat_gaps: a writer sent more than {most} GAPs to one reader: its history keeps a hole")
print("heartbeat_gaps: ok")
PY
