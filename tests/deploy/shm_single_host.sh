#!/usr/bin/env bash
# Single host over shared memory (deploy/transport, layout shm): inside one network namespace,
# Fast DDS processes with the rendered shm file exchange torque commands with NOT ONE UDP packet
# on the user-data ports (so the samples went through the SHM transport), while a Cyclone DDS
# process with the loopback file still reaches them over UDP on 127.0.0.1 in both directions
# (the mixed-vendor caveat: Cyclone cannot use Fast DDS shared memory). The rendered loopback
# files (what a user points FASTRTPS_DEFAULT_PROFILES_FILE / CYCLONEDDS_URI at for one host) work
# too. Nothing leaves the namespace through its veth, and a positive control (a Fast DDS
# participant given the multicast file for that veth) shows the count would see it.
#
#   shm_single_host.sh SUBNET DOMAIN RENDER PROBE PLANT
set -euo pipefail
subnet=$1 domain=$2 RENDER=$3 HIL_PROBE=$4 HIL_PLANT=$5
source "$(dirname "$0")/netns_lib.sh"
netns_setup "$subnet"
writer_ns=$ns_a reader_ns=$ns_a

"$RENDER" --vendor fastdds --layout shm --out "$work/fast-shm.xml" >/dev/null
"$RENDER" --vendor cyclonedds --layout loopback --out "$work/cyclone-loopback.xml" >/dev/null
"$RENDER" --vendor fastdds --layout loopback --out "$work/fast-loopback.xml" >/dev/null

# RTPS user-data unicast ports of participant indices 0-3 (7400 + 250 d + 11 + 2 i).
base=$((7400 + 250 * domain + 11))
ports="$base, $((base + 2)), $((base + 4)), $((base + 6))"
ip netns exec "$ns_a" nft -f - <<EOF2
table inet hilshm {
  chain out {
    type filter hook output priority 0;
    oif "lo" udp dport { $ports } counter comment "user-data"
  }
}
EOF2
user_udp() {
  local n
  n=$(ip netns exec "$ns_a" nft list table inet hilshm | sed -n 's/.*counter packets \([0-9]*\) .*user-data.*/\1/p')
  ip netns exec "$ns_a" nft reset counters table inet hilshm >/dev/null
  echo "$n"
}
tx_before=$(veth_tx "$ns_a" "$if_a")

pair_run "shm fastdds->fastdds" fastdds "$work/fast-shm.xml" fastdds "$work/fast-shm.xml" "$domain"
n=$(user_udp)
echo "  UDP packets to user-data ports on lo: $n"
[ "$n" -eq 0 ] || fail "Fast DDS -> Fast DDS with the shm file sent $n user-data packets over UDP (expected shared memory)"

pair_run "shm fastdds->cyclonedds" fastdds "$work/fast-shm.xml" cyclonedds "$work/cyclone-loopback.xml" "$domain"
n=$(user_udp)
echo "  UDP packets to user-data ports on lo: $n"
[ "$n" -gt 0 ] || fail "Fast DDS -> Cyclone DDS sent no user data over UDP loopback"

pair_run "shm cyclonedds->fastdds" cyclonedds "$work/cyclone-loopback.xml" fastdds "$work/fast-shm.xml" "$domain"
n=$(user_udp)
echo "  UDP packets to user-data ports on lo: $n"
[ "$n" -gt 0 ] || fail "Cyclone DDS -> Fast DDS sent no user data over UDP loopback"

pair_run "loopback fastdds->cyclonedds" fastdds "$work/fast-loopback.xml" cyclonedds "$work/cyclone-loopback.xml" "$domain"
pair_run "loopback cyclonedds->fastdds" cyclonedds "$work/cyclone-loopback.xml" fastdds "$work/fast-loopback.xml" "$domain"

tx_after=$(veth_tx "$ns_a" "$if_a")
echo "packets out of the namespace's veth: $((tx_after - tx_before))"
[ "$tx_after" -eq "$tx_before" ] || fail "the single-host files sent packets off the host"

"$RENDER" --vendor fastdds --layout multicast --interface "$if_a" --address "$addr_a" --out "$work/fast-veth.xml" >/dev/null
ip netns exec "$ns_a" env HIL_DOMAIN_ID="$domain" FASTRTPS_DEFAULT_PROFILES_FILE="$work/fast-veth.xml" \
  timeout 2 "$HIL_PROBE" --dds fastdds write-all --linger-ms 0 >/dev/null 2>&1 || true
tx_control=$(veth_tx "$ns_a" "$if_a")
echo "packets out of the veth with Fast DDS given the multicast file for it (control): $((tx_control - tx_after))"
[ "$tx_control" -gt "$tx_after" ] || fail "the control sent nothing: the veth count cannot see a leak"
echo "shm_single_host: ok"
