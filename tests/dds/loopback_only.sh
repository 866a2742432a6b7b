#!/usr/bin/env bash
# Loopback by default (SYSTEM.md): runs the cross-vendor interop test inside a network
# namespace that also has a routed, multicast-capable veth link, and checks that not one packet
# left through that link. A positive control (Cyclone told to use the veth) proves the check
# would see a leak. The namespaces are created here and removed on exit.
set -euo pipefail
interop=$1
probe=$2
tag=hil$$
ns_a=${tag}a
ns_b=${tag}b

cleanup() {
  ip netns del "$ns_a" 2>/dev/null || true
  ip netns del "$ns_b" 2>/dev/null || true
}
trap cleanup EXIT

if ! ip netns add "$ns_a" 2>/dev/null; then
  echo "loopback_only: cannot create network namespaces (needs root and iproute2)" >&2
  exit 1
fi
ip netns add "$ns_b"
in_a() { ip netns exec "$ns_a" "$@"; }
ip link add "${tag}x" type veth peer name "${tag}y"
ip link set "${tag}x" netns "$ns_a"
ip link set "${tag}y" netns "$ns_b"
for ns in "$ns_a" "$ns_b"; do
  ip netns exec "$ns" ip link set lo up
  ip netns exec "$ns" sysctl -q -w net.ipv6.conf.all.disable_ipv6=1
done
in_a ip addr add 10.231.0.1/24 dev "${tag}x"
in_a ip link set "${tag}x" up multicast on
in_a ip route add default via 10.231.0.2
in_a ip route add 224.0.0.0/4 dev "${tag}x"
ip netns exec "$ns_b" ip addr add 10.231.0.2/24 dev "${tag}y"
ip netns exec "$ns_b" ip link set "${tag}y" up

tx() { in_a cat "/sys/class/net/${tag}x/statistics/tx_packets"; }

before=$(tx)
in_a "$interop" --gtest_brief=1
after=$(tx)
echo "packets out of the namespace during the interop run: $((after - before))"
if [ "$after" -ne "$before" ]; then
  echo "loopback_only: DDS traffic left loopback ($((after - before)) packets)" >&2
  exit 1
fi

# Positive control: the same check sees traffic when a participant is pointed at the veth.
control_cfg="<CycloneDDS><Domain Id=\"any\"><General><Interfaces><NetworkInterface address=\"10.231.0.1\" multicast=\"true\"/></Interfaces></General></Domain></CycloneDDS>"
before=$(tx)
in_a env CYCLONEDDS_URI="$control_cfg" timeout 3 "$probe" --dds cyclonedds write-all --linger-ms 0 >/dev/null 2>&1 || true
after=$(tx)
echo "packets out with Cyclone pointed at the veth (control): $((after - before))"
if [ "$after" -eq "$before" ]; then
  echo "loopback_only: the control sent nothing, so the check cannot see a leak" >&2
  exit 1
fi
echo "loopback_only: ok"
