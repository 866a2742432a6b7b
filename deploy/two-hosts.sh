#!/usr/bin/env bash
# Two network namespaces that stand in for two hosts on one machine: the bench host (plant,
# planner, supervisor) and a real-time target (the controller), joined by a veth pair: real UDP,
# no shared memory, nothing leaves the machine. Each side gets its own vendor files, rendered with
# deploy/transport/render.sh (layout mixed: Fast DDS and Cyclone DDS together, no multicast).
#
#   sudo deploy/two-hosts.sh up [--name PREFIX] [--subnet N] [--loss PERCENT]
#   sudo deploy/two-hosts.sh exec bench|target COMMAND...   (with that host's DDS files)
#   sudo deploy/two-hosts.sh loss PERCENT [--name PREFIX]   (drop that share of the target's UDP)
#   sudo deploy/two-hosts.sh dropped [--name PREFIX]        (packets dropped so far)
#   sudo deploy/two-hosts.sh down [--name PREFIX]
#
# Hosts: PREFIX-bench at 10.77.N.1, PREFIX-target at 10.77.N.2 (PREFIX hil, N 0 by default);
# `exec` takes the prefix from HIL_TWO_HOSTS_NAME. Packet loss: nftables random drops inside the
# target namespace, both ways, counted; netem is not available on these machines.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
state_root=${HIL_TWO_HOSTS_STATE:-/run/hil-two-hosts}

usage() {
  sed -n '2,16p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'
  exit 2
}
die() {
  echo "two-hosts.sh: $*" >&2
  exit 2
}

prefix=hil subnet=0 loss=""
cmd=${1:-}
[ -n "$cmd" ] || usage
shift
parse_common() {
  while [ $# -gt 0 ]; do
    case $1 in
      --name) prefix=${2:?--name needs a value}; shift 2 ;;
      --subnet) subnet=${2:?--subnet needs a value}; shift 2 ;;
      --loss) loss=${2:?--loss needs a value}; shift 2 ;;
      *) die "unknown option '$1' (expected --name, --subnet or --loss)" ;;
    esac
  done
  [[ $prefix =~ ^[a-z][a-z0-9]{0,7}$ ]] || die "--name '$prefix': expected 1-8 lower-case letters or digits"
  [[ $subnet =~ ^[0-9]+$ ]] && [ "$subnet" -le 255 ] || die "--subnet '$subnet': expected 0-255"
  if [ -n "$loss" ]; then [[ $loss =~ ^[0-9]+$ ]] && [ "$loss" -le 100 ] || die "--loss '$loss': expected 0-100 (%)"; fi
}

names() {
  bench=$prefix-bench target=$prefix-target
  if_bench=${prefix}vb if_target=${prefix}vt
  state=$state_root/$prefix
}

set_loss() {  # PERCENT
  ip netns exec "$target" nft delete table inet hilloss 2>/dev/null || true
  [ "$1" -gt 0 ] || return 0
  ip netns exec "$target" nft -f - <<EOF
table inet hilloss {
  chain out {
    type filter hook output priority 0;
    meta l4proto udp numgen random mod 100 < $1 counter drop
  }
  chain in {
    type filter hook input priority 0;
    meta l4proto udp numgen random mod 100 < $1 counter drop
  }
}
EOF
}

case $cmd in
  up)
    parse_common "$@"
    names
    [ "$(id -u)" -eq 0 ] || die "up needs root (ip netns, nft)"
    ip netns list | grep -qw "$bench" && die "$bench exists already: run '$0 down --name $prefix' first"
    a=10.77.$subnet.1 b=10.77.$subnet.2
    ip netns add "$bench"
    ip netns add "$target"
    ip link add "$if_bench" type veth peer name "$if_target"
    ip link set "$if_bench" netns "$bench"
    ip link set "$if_target" netns "$target"
    for ns in "$bench" "$target"; do
      ip netns exec "$ns" ip link set lo up
      ip netns exec "$ns" sysctl -q -w net.ipv6.conf.all.disable_ipv6=1
    done
    ip netns exec "$bench" ip addr add "$a/24" dev "$if_bench"
    ip netns exec "$target" ip addr add "$b/24" dev "$if_target"
    ip netns exec "$bench" ip link set "$if_bench" up
    ip netns exec "$target" ip link set "$if_target" up
    mkdir -p "$state"
    for vendor in fastdds cyclonedds; do
      "$here/transport/render.sh" --vendor "$vendor" --layout mixed --interface "$if_bench" --address "$a" \
        --peers "$b" --out "$state/bench-$vendor.xml" >/dev/null
      "$here/transport/render.sh" --vendor "$vendor" --layout mixed --interface "$if_target" --address "$b" \
        --peers "$a" --out "$state/target-$vendor.xml" >/dev/null
    done
    [ -n "$loss" ] && set_loss "$loss"
    echo "hosts up: $bench ($a, files $state/bench-*.xml), $target ($b, files $state/target-*.xml)${loss:+, $loss % loss on $target}"
    ;;
  exec)
    side=${1:-}
    shift || true
    case $side in bench|target) ;; *) die "exec: expected 'bench' or 'target', got '${side}'" ;; esac
    [ $# -gt 0 ] || die "exec $side: expected a command"
    prefix=${HIL_TWO_HOSTS_NAME:-hil}
    names
    [ -f "$state/$side-fastdds.xml" ] || die "no hosts named $prefix: run '$0 up' first (HIL_TWO_HOSTS_NAME picks another)"
    ns=$bench
    [ "$side" = target ] && ns=$target
    exec ip netns exec "$ns" env FASTRTPS_DEFAULT_PROFILES_FILE="$state/$side-fastdds.xml" \
      CYCLONEDDS_URI="file://$state/$side-cyclonedds.xml" "$@"
    ;;
  loss)
    pct=${1:-}
    shift || true
    parse_common "$@"
    names
    [[ $pct =~ ^[0-9]+$ ]] && [ "$pct" -le 100 ] || die "loss: expected a percentage 0-100, got '$pct'"
    set_loss "$pct"
    ;;
  dropped)
    parse_common "$@"
    names
    ip netns exec "$target" nft list table inet hilloss 2>/dev/null |
      sed -n 's/.*counter packets \([0-9]*\) .*/\1/p' | awk '{s += $1} END {print s + 0}'
    ;;
  down)
    parse_common "$@"
    names
    for ns in "$bench" "$target"; do
      for pid in $(ip netns pids "$ns" 2>/dev/null); do kill "$pid" 2>/dev/null || true; done
    done
    sleep 0.2
    for ns in "$bench" "$target"; do
      for pid in $(ip netns pids "$ns" 2>/dev/null); do kill -9 "$pid" 2>/dev/null || true; done
      ip netns del "$ns" 2>/dev/null || true
    done
    rm -rf "$state"
    echo "hosts down: $bench, $target"
    ;;
  -h|--help) usage ;;
  *) die "unknown command '$cmd' (expected up, exec, loss, dropped or down)" ;;
esac
