#!/usr/bin/env bash
# deploy/transport/render.sh refuses bad input with exit status 2 and a message that names the
# option and what was expected, writes nothing then, and renders every layout it accepts into
# well-formed XML with no placeholder left, this host's address among the peers (once), and (for
# Fast DDS) a default participant profile, which is what the bench's backend reads from a user
# file.
#
#   render_errors.sh RENDER
set -uo pipefail
RENDER=$1
work=$(mktemp -d "${TMPDIR:-/tmp}/hil-render-test.XXXXXX")
trap 'rm -rf "$work"' EXIT
failures=0
out=$work/out.xml

refused() {  # EXPECTED_SUBSTRING ARGS...
  local expected=$1
  shift
  rm -f "$out"
  local msg rc
  msg=$("$RENDER" "$@" 2>&1 >/dev/null)
  rc=$?
  if [ $rc -ne 2 ]; then
    echo "FAIL: render.sh $* exited $rc, expected 2 (message: $msg)"; failures=$((failures + 1)); return
  fi
  if [[ $msg != *"$expected"* ]]; then
    echo "FAIL: render.sh $*: message does not say '$expected': $msg"; failures=$((failures + 1)); return
  fi
  if [ -e "$out" ]; then
    echo "FAIL: render.sh $* wrote $out although it refused"; failures=$((failures + 1)); return
  fi
  echo "ok refused: ${msg%%$'\n'*}"
}

mc=(--interface eth1 --address 10.1.0.1)
uc=(--interface eth1 --address 10.1.0.1 --peers 10.1.0.2,10.1.0.3)

refused "--vendor is required" --layout unicast --out "$out"
refused "--vendor 'opendds': expected fastdds or cyclonedds" --vendor opendds --layout unicast "${uc[@]}" --out "$out"
refused "--layout 'broadcast': expected loopback, shm" --vendor fastdds --layout broadcast --out "$out"
refused "--layout is required" --vendor fastdds --out "$out"
refused "unknown option '--peer'" --vendor fastdds --layout unicast --peer 10.1.0.2 --out "$out"
refused "option --out needs a value" --vendor fastdds --layout shm --out
refused "option --address needs a value, got the option '--peers'" --vendor fastdds --layout unicast --interface eth1 --address --peers 10.1.0.2 --out "$out"
refused "--layout unicast needs --peers" --vendor cyclonedds --layout unicast --interface eth1 --address 10.1.0.1 --out "$out"
refused "--layout multicast needs --interface" --vendor cyclonedds --layout multicast --address 10.1.0.1 --out "$out"
refused "--layout multicast needs --address" --vendor fastdds --layout multicast --interface eth1 --out "$out"
refused "--peers is not used by --layout multicast" --vendor fastdds --layout multicast "${mc[@]}" --peers 10.1.0.2 --out "$out"
refused "--address '10.1.0.256': each part of an IPv4 address must be 0-255" --vendor fastdds --layout multicast --interface eth1 --address 10.1.0.256 --out "$out"
refused "--address 'eth1': expected an IPv4 address like 10.1.2.3" --vendor fastdds --layout multicast --interface eth1 --address eth1 --out "$out"
refused "--address '127.0.0.1': a loopback address cannot reach another host" --vendor cyclonedds --layout multicast --interface lo --address 127.0.0.1 --out "$out"
refused "--peers '239.255.0.1': a multicast or broadcast address is not a host address" --vendor fastdds --layout unicast --interface eth1 --address 10.1.0.1 --peers 239.255.0.1 --out "$out"
refused "--peers '10.1.0.2,,10.1.0.3': empty entry" --vendor fastdds --layout unicast --interface eth1 --address 10.1.0.1 --peers 10.1.0.2,,10.1.0.3 --out "$out"
refused "--peers '10.1.0.1': names only this host" --vendor fastdds --layout unicast --interface eth1 --address 10.1.0.1 --peers 10.1.0.1 --out "$out"
refused "--interface 'eth 1': expected a network interface name" --vendor cyclonedds --layout unicast --interface "eth 1" --address 10.1.0.1 --peers 10.1.0.2 --out "$out"
refused "--interface 'averyveryverylongname': expected a network interface name of 1-15" --vendor cyclonedds --layout unicast --interface averyveryverylongname --address 10.1.0.1 --peers 10.1.0.2 --out "$out"
refused "--server '10.1.0.9': expected IP:PORT" --vendor fastdds --layout discovery-server-client "${mc[@]}" --server 10.1.0.9 --out "$out"
refused "--server '10.1.0.9:80': expected a UDP port 1024-65535" --vendor fastdds --layout discovery-server-client "${mc[@]}" --server 10.1.0.9:80 --out "$out"
refused "--address 10.1.0.1 differs from the --server address 10.1.0.9" --vendor fastdds --layout discovery-server --address 10.1.0.1 --server 10.1.0.9:11811 --out "$out"
refused "--server-id '300': expected a whole number 0-255" --vendor fastdds --layout discovery-server --server 10.1.0.9:11811 --server-id 300 --out "$out"
refused "--max-participants '0': expected a whole number 1-100" --vendor cyclonedds --layout unicast "${uc[@]}" --max-participants 0 --out "$out"
refused "--layout shm with --vendor cyclonedds: Debian's Cyclone DDS 0.10.2 is built with iceoryx" --vendor cyclonedds --layout shm --out "$out"
refused "--layout discovery-server-client with --vendor cyclonedds: the discovery server is a Fast DDS protocol" --vendor cyclonedds --layout discovery-server-client "${mc[@]}" --server 10.1.0.9:11811 --out "$out"
refused "--out is required" --vendor fastdds --layout shm
refused "--out '$work/missing/x.xml': directory '$work/missing' does not exist" --vendor fastdds --layout shm --out "$work/missing/x.xml"
refused "--out '$work': is a directory" --vendor fastdds --layout shm --out "$work"

# Accepted input: every layout of each vendor renders into plain, well-formed XML.
rendered() {  # CHECK_DESCRIPTION FILE ARGS...
  local name=$1
  shift
  local file=$work/$name.xml
  if ! "$RENDER" "$@" --out "$file" >/dev/null 2>"$work/err"; then
    echo "FAIL: render.sh $* refused: $(cat "$work/err")"; failures=$((failures + 1)); return 1
  fi
  if grep -n '@[A-Z_]*@' "$file"; then
    echo "FAIL: $name: placeholder left"; failures=$((failures + 1)); return 1
  fi
  if ! python3 -c 'import sys, xml.etree.ElementTree as E; E.parse(sys.argv[1])' "$file"; then
    echo "FAIL: $name: not well-formed XML"; failures=$((failures + 1)); return 1
  fi
  echo "ok rendered $name"
}
expect_in() {  # FILE PATTERN COUNT WHAT
  local n
  n=$(grep -c -- "$2" "$work/$1.xml" || true)
  if [ "$n" -ne "$3" ]; then
    echo "FAIL: $1: $4 ($2 found $n times, expected $3)"; failures=$((failures + 1))
  fi
}

rendered f-loopback --vendor fastdds --layout loopback
expect_in f-loopback 'is_default_profile="true"' 1 "the loopback profile must be the default one when read from a user file"
rendered c-loopback --vendor cyclonedds --layout loopback
rendered f-shm --vendor fastdds --layout shm --max-participants 8
expect_in f-shm '<type>SHM</type>' 1 "shared-memory transport"
expect_in f-shm '<maxInitialPeersRange>8</maxInitialPeersRange>' 1 "participant range"
for v in fastdds cyclonedds; do
  rendered $v-multicast --vendor $v --layout multicast "${mc[@]}"
  rendered $v-unicast --vendor $v --layout unicast --interface eth1 --address 10.1.0.1 --peers 10.1.0.2,10.1.0.3,10.1.0.1 --max-participants 12
  rendered $v-mixed --vendor $v --layout mixed "${uc[@]}"
done
expect_in cyclonedds-multicast '<NetworkInterface name="eth1" multicast="true"/>' 1 "the named interface, multicast"
expect_in fastdds-multicast '<address>10.1.0.1</address>' 3 "whitelist, metatraffic and default unicast on this host's address"
# This host once, then each peer once, in the order given.
expect_in cyclonedds-unicast '<Peer address="10.1.0.1"/>' 1 "this host among the peers, once"
expect_in cyclonedds-unicast '<Peer address="10.1.0.[23]"/>' 2 "each peer"
expect_in cyclonedds-unicast '<MaxAutoParticipantIndex>11</MaxAutoParticipantIndex>' 1 "indices 0..N-1"
expect_in cyclonedds-unicast '<AllowMulticast>false</AllowMulticast>' 1 "no multicast"
expect_in fastdds-unicast '<locator><udpv4><address>10.1.0.[123]</address></udpv4></locator>' 5 "3 initial peers + metatraffic + default unicast"
expect_in fastdds-unicast '<maxInitialPeersRange>12</maxInitialPeersRange>' 1 "same range as Cyclone's"
expect_in fastdds-unicast 'MulticastLocatorList' 0 "no multicast locator"
expect_in fastdds-mixed '<participantIDGain>2</participantIDGain>' 1 "port mapping pinned"
expect_in cyclonedds-mixed '<ParticipantGain>2</ParticipantGain>' 1 "port mapping pinned"
rendered f-ds --vendor fastdds --layout discovery-server --server 10.1.0.9:11900 --server-id 2
expect_in f-ds '<prefix>44.53.02.5f.45.50.52.4f.53.49.4d.41</prefix>' 1 "well-known prefix of server id 2"
expect_in f-ds '<port>11900</port>' 1 "server port"
rendered f-dsc --vendor fastdds --layout discovery-server-client "${mc[@]}" --server 10.1.0.9:11900 --server-id 2
expect_in f-dsc 'RemoteServer prefix="44.53.02.5f.45.50.52.4f.53.49.4d.41"' 1 "names the server's prefix"
for f in "$work"/fastdds-*.xml "$work"/f-*.xml; do
  grep -q 'is_default_profile="true"' "$f" || { echo "FAIL: $f has no default participant profile"; failures=$((failures + 1)); }
done

if [ $failures -ne 0 ]; then
  echo "render_errors: $failures failure(s)"
  exit 1
fi
echo "render_errors: ok"
