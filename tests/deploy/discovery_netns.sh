#!/usr/bin/env bash
# Rendered multi-host configurations really work across hosts: two network namespaces joined by
# a veth pair stand in for two hosts; each side renders its own file with deploy/transport/
# render.sh for its own address and interface, and a bench process (hil-plant) in one namespace
# discovers a torque-command writer (hil_dds_probe) in the other and sees it live, for every
# vendor pairing the layout supports. What each namespace sent to multicast groups is counted:
# the multicast layout must use multicast, every other layout must send none.
#
#   discovery_netns.sh LAYOUT SUBNET DOMAIN RENDER PROBE PLANT
#   LAYOUT: multicast | unicast | mixed | discovery-server
set -euo pipefail
layout=$1 subnet=$2 domain=$3 RENDER=$4 HIL_PROBE=$5 HIL_PLANT=$6
source "$(dirname "$0")/netns_lib.sh"
netns_setup "$subnet"

render() {  # VENDOR SIDE(a|b) OUT
  local vendor=$1 side=$2 out=$3 ifc addr peer
  if [ "$side" = a ]; then ifc=$if_a addr=$addr_a peer=$addr_b; else ifc=$if_b addr=$addr_b peer=$addr_a; fi
  case $layout in
    multicast) "$RENDER" --vendor "$vendor" --layout multicast --interface "$ifc" --address "$addr" --out "$out" ;;
    unicast|mixed) "$RENDER" --vendor "$vendor" --layout "$layout" --interface "$ifc" --address "$addr" --peers "$peer" --out "$out" ;;
    discovery-server) "$RENDER" --vendor fastdds --layout discovery-server-client --interface "$ifc" --address "$addr" \
                        --server "$addr_b:11811" --out "$out" ;;
  esac >/dev/null
}

if [ "$layout" = discovery-server ]; then
  # The server runs in namespace b (fast-discovery-server is what `fastdds discovery` starts).
  "$RENDER" --vendor fastdds --layout discovery-server --server "$addr_b:11811" --out "$work/server.xml" >/dev/null
  start_in "$ns_b" "$work/server.log" fast-discovery-server -x "$work/server.xml"
  for i in $(seq 50); do grep -q "Server is running" "$work/server.log" && break; sleep 0.1; done
  grep -q "Server Addresses:   UDPv4:\[$addr_b\]:11811" "$work/server.log" || {
    sed 's/^/  | /' "$work/server.log" >&2; fail "the discovery server did not start on $addr_b:11811"; }
  pairings=("fastdds fastdds")
else
  pairings=("fastdds fastdds" "cyclonedds cyclonedds" "fastdds cyclonedds" "cyclonedds fastdds")
fi

for pairing in "${pairings[@]}"; do
  read -r writer reader <<<"$pairing"
  render "$writer" a "$work/a-$writer.xml"
  render "$reader" b "$work/b-$reader.xml"
  pair_run "$layout $writer->$reader" "$writer" "$work/a-$writer.xml" "$reader" "$work/b-$reader.xml" "$domain"
done

sent_a=$(multicast_sent "$ns_a") sent_b=$(multicast_sent "$ns_b")
echo "$layout: packets sent to multicast groups: $sent_a from $ns_a, $sent_b from $ns_b"
if [ "$layout" = multicast ]; then
  [ "$sent_a" -gt 0 ] && [ "$sent_b" -gt 0 ] || fail "multicast layout: discovery did not use multicast"
else
  [ "$sent_a" -eq 0 ] && [ "$sent_b" -eq 0 ] || fail "$layout layout: packets went to multicast groups"
fi
echo "discovery_netns $layout: ok"
