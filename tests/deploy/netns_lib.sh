# Sourced by the deployment tests: two network namespaces joined by a veth pair stand in for two
# hosts (real UDP, nothing shared but the kernel), created here and removed on every exit path.
# Nothing reaches the machine's own interfaces: the veth ends live only in the namespaces.
#
#   netns_setup SUBNET          namespaces $ns_a (10.201.SUBNET.1 on $if_a) and $ns_b (.2 on $if_b)
#   start_in NS LOGFILE CMD...  starts CMD in NS, remembers its pid (killed on exit)
#   pair_run LAYOUT WRITER READER DOMAIN   one vendor pairing across the veth (see below)

tag=hd$$
ns_a=${tag}a
ns_b=${tag}b
if_a=${tag}x
if_b=${tag}y
work=$(mktemp -d "${TMPDIR:-/tmp}/hil-deploy-test.XXXXXX")
started=()

netns_cleanup() {
  local pid ns
  for pid in "${started[@]+"${started[@]}"}"; do kill "$pid" 2>/dev/null || true; done
  # Anything still running inside our own namespaces (e.g. a child a wrapper left behind).
  for ns in "$ns_a" "$ns_b"; do
    for pid in $(ip netns pids "$ns" 2>/dev/null); do kill "$pid" 2>/dev/null || true; done
  done
  sleep 0.2
  for ns in "$ns_a" "$ns_b"; do
    for pid in $(ip netns pids "$ns" 2>/dev/null); do kill -9 "$pid" 2>/dev/null || true; done
    ip netns del "$ns" 2>/dev/null || true
  done
  rm -rf "$work"
}
trap netns_cleanup EXIT
trap 'exit 130' INT TERM

fail() {
  echo "FAIL: $*" >&2
  exit 1
}

netns_setup() {
  local subnet=$1
  addr_a=10.201.$subnet.1
  addr_b=10.201.$subnet.2
  if ! ip netns add "$ns_a" 2>/dev/null; then
    echo "cannot create network namespaces (needs root and iproute2)" >&2
    exit 1
  fi
  ip netns add "$ns_b"
  ip link add "$if_a" type veth peer name "$if_b"
  ip link set "$if_a" netns "$ns_a"
  ip link set "$if_b" netns "$ns_b"
  local ns
  for ns in "$ns_a" "$ns_b"; do
    ip netns exec "$ns" ip link set lo up
    ip netns exec "$ns" sysctl -q -w net.ipv6.conf.all.disable_ipv6=1
  done
  ip netns exec "$ns_a" ip addr add "$addr_a/24" dev "$if_a"
  ip netns exec "$ns_b" ip addr add "$addr_b/24" dev "$if_b"
  ip netns exec "$ns_a" ip link set "$if_a" up multicast on
  ip netns exec "$ns_b" ip link set "$if_b" up multicast on
  # Counters of what each namespace sends: multicast (224.0.0.0/4) on any interface, and
  # everything out of the veth.
  for ns in "$ns_a" "$ns_b"; do
    ip netns exec "$ns" nft -f - <<'EOF'
table inet hildeploy {
  chain out {
    type filter hook output priority 0;
    ip daddr 224.0.0.0/4 counter comment "multicast"
  }
}
EOF
  done
}

veth_tx() {  # NS IF -> packets sent out of the veth end IF
  ip netns exec "$1" cat "/sys/class/net/$2/statistics/tx_packets"
}

multicast_sent() {  # NS -> packets sent to multicast groups since setup
  ip netns exec "$1" nft list table inet hildeploy | sed -n 's/.*counter packets \([0-9]*\) .*multicast.*/\1/p'
}

start_in() {  # NS LOGFILE CMD...
  local ns=$1 log=$2
  shift 2
  ip netns exec "$ns" "$@" >"$log" 2>&1 &
  started+=($!)
  last_pid=$!
}

vendor_env() {  # VENDOR FILE -> the variable that points the bench at FILE
  case $1 in
    fastdds) echo "FASTRTPS_DEFAULT_PROFILES_FILE=$2" ;;
    cyclonedds) echo "CYCLONEDDS_URI=file://$2" ;;
  esac
}

# A configuration error must not pass unnoticed: Fast DDS logs XML errors and then carries on
# with its built-in defaults (all interfaces, multicast, shared memory).
assert_clean_log() {  # LOG WHAT
  if grep -E 'Error\]|Warning\]|\[error\]|\[critical\]|unknown element|invalid' "$1" >/dev/null; then
    sed 's/^/  | /' "$1" >&2
    fail "$2 logged an error"
  fi
}

# pair_run LABEL WRITER_VENDOR WRITER_FILE READER_VENDOR READER_FILE DOMAIN
# The reader is a real bench process, hil-plant (its torque-command reader), in $reader_ns
# (default $ns_b); the writer is hil_dds_probe writing torque commands in $writer_ns (default
# $ns_a). Passes when the probe reports its writer
# matched, the plant logs the writer matched AND live (MANUAL_BY_TOPIC liveliness is asserted by
# the probe's writes, so samples reached the plant), and neither logged an error. Prints the time
# from the probe's start to its MATCHED line.
pair_run() {
  local label=$1 wv=$2 wf=$3 rv=$4 rf=$5 domain=$6
  local wns=${writer_ns:-$ns_a} rns=${reader_ns:-$ns_b}
  local file_label=${label//[^A-Za-z0-9_-]/_}
  local plant_log=$work/plant-$file_label.log probe_log=$work/probe-$file_label.log
  : >"$plant_log"
  start_in "$rns" "$plant_log" env HIL_DOMAIN_ID="$domain" $(vendor_env "$rv" "$rf") "$HIL_PLANT" --dds "$rv"
  local plant_pid=$last_pid i
  for i in $(seq 100); do
    grep -q "plant on $rv" "$plant_log" && break
    kill -0 "$plant_pid" 2>/dev/null || break
    sleep 0.1
  done
  grep -q "plant on $rv (domain $domain, user-configured transport)" "$plant_log" || {
    sed 's/^/  | /' "$plant_log" >&2
    fail "$label: the plant did not start on $rv with the rendered file $rf"
  }
  local t0 t1 line matched_ms=""
  t0=$(date +%s%N)
  while IFS= read -r line; do
    echo "$line" >>"$probe_log"
    if [ "$line" = MATCHED ] && [ -z "$matched_ms" ]; then
      t1=$(date +%s%N)
      matched_ms=$(((t1 - t0) / 1000000))
    fi
  done < <(ip netns exec "$wns" env HIL_DOMAIN_ID="$domain" $(vendor_env "$wv" "$wf") \
             timeout 25 "$HIL_PROBE" --dds "$wv" write-command --period-ms 1 --slack-ms 0 --lease-ms 50 \
             --duration-ms 300 2>&1)
  sleep 0.3
  kill "$plant_pid" 2>/dev/null || true
  wait "$plant_pid" 2>/dev/null || true
  [ -n "$matched_ms" ] || { sed 's/^/  | /' "$probe_log" >&2; fail "$label: the $wv writer in $wns never matched the $rv plant in $rns"; }
  grep -q "torque commands: 1 writer(s) matched" "$plant_log" || { sed 's/^/  | /' "$plant_log" >&2; fail "$label: the plant never saw the writer matched"; }
  grep -q "torque commands: 1 live writer(s)" "$plant_log" || { sed 's/^/  | /' "$plant_log" >&2; fail "$label: the plant never saw the writer live (no sample arrived)"; }
  assert_clean_log "$probe_log" "$label: the probe"
  assert_clean_log "$plant_log" "$label: the plant"
  echo "$label: matched after $matched_ms ms (probe start to MATCHED), plant saw the writer live"
}
