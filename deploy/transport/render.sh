#!/usr/bin/env bash
# Renders one vendor configuration file for one host of a deployment from the templates next to
# this script (*.xml.in), so that Fast DDS files (whose 2.9 XML has no ${ENV} expansion) and
# Cyclone DDS files are written the same way. The output is plain XML with no placeholder left.
#
#   render.sh --vendor fastdds|cyclonedds
#             --layout loopback|shm|multicast|unicast|mixed|discovery-server|discovery-server-client
#             [--interface IF] [--address LOCAL_IP] [--peers IP1,IP2,...]
#             [--server IP:PORT] [--server-id N] [--max-participants N] --out FILE
#
# Exit status: 0 written, 2 bad usage (the message names the option and what was expected).
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
deploy_dir=$(dirname "$here")

usage() {
  cat <<'EOF'
Usage: render.sh --vendor V --layout L [options] --out FILE

Writes the DDS vendor configuration of ONE host of a deployment.

  --vendor V            fastdds or cyclonedds
  --layout L            loopback                 one host, UDP on 127.0.0.1 (the built-in default)
                        shm                      one host, Fast DDS shared memory (+ UDP 127.0.0.1
                                                 for Cyclone peers); Fast DDS only, see README
                        multicast                several hosts, multicast discovery on --interface
                        unicast                  several hosts, no multicast: static/initial peers
                        mixed                    several hosts, no multicast, Fast DDS and Cyclone
                                                 DDS together (port mapping pinned in both)
                        discovery-server         the Fast DDS discovery server (fastdds discovery -x)
                        discovery-server-client  a Fast DDS client of that server
  --interface IF        this host's network interface on the bench network (e.g. eth1)
  --address IP          this host's IPv4 address on that interface
  --peers IP,IP,...     the other hosts' IPv4 addresses (unicast, mixed); this host is added
  --server IP:PORT      the discovery server's address and UDP port (discovery-server layouts)
  --server-id N         discovery server id 0-255 (default 0, the prefix fastdds discovery -i 0 uses)
  --max-participants N  DDS participants (processes) per host that unicast discovery covers,
                        1-100 (default 32, as the loopback defaults)
  --out FILE            where to write the XML
  -h, --help            this text

Required per layout:
  loopback, shm:            --out
  multicast:                --interface --address --out
  unicast, mixed:           --interface --address --peers --out
  discovery-server:         --server --out             (--address, if given, must be the server's)
  discovery-server-client:  --interface --address --server --out
Exit status: 0 written, 2 bad usage.
EOF
}

die() {  # a usage error: say which option and what was expected
  echo "render.sh: $*" >&2
  echo "render.sh: run with --help for the options" >&2
  exit 2
}

vendor="" layout="" interface="" address="" peers="" server="" server_id="0" max_participants="32" out=""
given=()
while [ $# -gt 0 ]; do
  opt=$1
  case "$opt" in
    -h|--help) usage; exit 0 ;;
    --vendor|--layout|--interface|--address|--peers|--server|--server-id|--max-participants|--out)
      [ $# -ge 2 ] || die "option $opt needs a value"
      value=$2
      case "$value" in --*) die "option $opt needs a value, got the option '$value'" ;; esac
      case "$opt" in
        --vendor) vendor=$value ;;
        --layout) layout=$value ;;
        --interface) interface=$value ;;
        --address) address=$value ;;
        --peers) peers=$value ;;
        --server) server=$value ;;
        --server-id) server_id=$value ;;
        --max-participants) max_participants=$value ;;
        --out) out=$value ;;
      esac
      given+=("$opt")
      shift 2 ;;
    *) die "unknown option '$opt' (expected one of --vendor --layout --interface --address --peers --server --server-id --max-participants --out --help)" ;;
  esac
done

is_given() { local o; for o in "${given[@]+"${given[@]}"}"; do [ "$o" = "$1" ] && return 0; done; return 1; }

# --- values ------------------------------------------------------------------------------------
case "$vendor" in
  fastdds|cyclonedds) ;;
  "") die "--vendor is required: fastdds or cyclonedds" ;;
  *) die "--vendor '$vendor': expected fastdds or cyclonedds" ;;
esac
case "$layout" in
  loopback|shm|multicast|unicast|mixed|discovery-server|discovery-server-client) ;;
  "") die "--layout is required: loopback, shm, multicast, unicast, mixed, discovery-server or discovery-server-client" ;;
  *) die "--layout '$layout': expected loopback, shm, multicast, unicast, mixed, discovery-server or discovery-server-client" ;;
esac

# A unicast IPv4 address of a host: four numbers 0-255, not loopback, multicast, broadcast or 0.0.0.0.
check_host_ip() {  # option value
  local opt=$1 ip=$2 a b c d
  if ! [[ $ip =~ ^([0-9]{1,3})\.([0-9]{1,3})\.([0-9]{1,3})\.([0-9]{1,3})$ ]]; then
    die "$opt '$ip': expected an IPv4 address like 10.1.2.3"
  fi
  a=$((10#${BASH_REMATCH[1]})) b=$((10#${BASH_REMATCH[2]})) c=$((10#${BASH_REMATCH[3]})) d=$((10#${BASH_REMATCH[4]}))
  for n in $a $b $c $d; do
    [ "$n" -le 255 ] || die "$opt '$ip': each part of an IPv4 address must be 0-255"
  done
  [ "$a" -ne 127 ] || die "$opt '$ip': a loopback address cannot reach another host (for one host use --layout loopback or shm)"
  [ "$a" -ne 0 ] || die "$opt '$ip': 0.x.x.x is not a host address"
  { [ "$a" -lt 224 ] && [ "$ip" != "255.255.255.255" ]; } || die "$opt '$ip': a multicast or broadcast address is not a host address"
  canonical_ip="$a.$b.$c.$d"
}

check_interface() {
  [[ $interface =~ ^[A-Za-z0-9_.:-]{1,15}$ ]] ||
    die "--interface '$interface': expected a network interface name of 1-15 letters, digits or _ . : - (as 'ip link' shows, e.g. eth1)"
}

needs=() allowed=(--vendor --layout --out)
case "$layout" in
  loopback) allowed+=() ;;
  shm) allowed+=(--max-participants) ;;
  multicast) needs=(--interface --address); allowed+=(--interface --address --max-participants) ;;
  unicast|mixed) needs=(--interface --address --peers); allowed+=(--interface --address --peers --max-participants) ;;
  discovery-server) needs=(--server); allowed+=(--server --server-id --address) ;;
  discovery-server-client) needs=(--interface --address --server); allowed+=(--interface --address --server --server-id) ;;
esac
for o in "${needs[@]+"${needs[@]}"}"; do
  is_given "$o" || die "--layout $layout needs $o"
done
for o in "${given[@]}"; do
  ok=0
  for a in "${allowed[@]}"; do [ "$o" = "$a" ] && ok=1; done
  [ $ok -eq 1 ] || die "$o is not used by --layout $layout (it takes: ${allowed[*]})"
done

if [ "$vendor" = cyclonedds ]; then
  case "$layout" in
    shm)
      die "--layout shm with --vendor cyclonedds: Debian's Cyclone DDS 0.10.2 is built with iceoryx, but its shared memory needs the RouDi daemon (iox-roudi, package 'iceoryx', not installed here) and a participant blocks at start-up ('RouDi not found - waiting') without it; Cyclone cannot read Fast DDS shared memory either. Use --layout loopback for Cyclone processes on one host" ;;
    discovery-server|discovery-server-client)
      die "--layout $layout with --vendor cyclonedds: the discovery server is a Fast DDS protocol; Cyclone DDS 0.10 cannot be its client. Use --layout unicast or mixed for Cyclone processes" ;;
  esac
fi

if is_given --interface; then check_interface; fi
if is_given --address; then check_host_ip --address "$address"; address=$canonical_ip; fi

[[ $max_participants =~ ^[0-9]+$ ]] && [ "$((10#$max_participants))" -ge 1 ] && [ "$((10#$max_participants))" -le 100 ] ||
  die "--max-participants '$max_participants': expected a whole number 1-100"
max_participants=$((10#$max_participants))
max_index=$((max_participants - 1))

peer_list=()
if is_given --peers; then
  [ -n "$peers" ] || die "--peers is empty: expected IPv4 addresses separated by commas, e.g. 10.1.0.2,10.1.0.3"
  [[ $peers != *,,* && $peers != ,* && $peers != *, ]] || die "--peers '$peers': empty entry; expected IPv4 addresses separated by commas"
  IFS=, read -r -a raw_peers <<<"$peers"
  for p in "${raw_peers[@]}"; do
    [ -n "$p" ] || die "--peers '$peers': empty entry; expected IPv4 addresses separated by commas"
    check_host_ip --peers "$p"
    peer_list+=("$canonical_ip")
  done
  # This host is a peer of itself (processes on the same host); each address once, in order.
  all=("$address" "${peer_list[@]}")
  peer_list=()
  for p in "${all[@]}"; do
    dup=0
    for q in "${peer_list[@]+"${peer_list[@]}"}"; do [ "$p" = "$q" ] && dup=1; done
    [ $dup -eq 1 ] || peer_list+=("$p")
  done
  [ "${#peer_list[@]}" -ge 2 ] || die "--peers '$peers': names only this host ($address); expected the other hosts' addresses"
fi

server_address="" server_port=""
if is_given --server; then
  [[ $server =~ ^([^:]+):([0-9]{1,5})$ ]] || die "--server '$server': expected IP:PORT, e.g. 10.1.0.1:11811"
  server_port=$((10#${BASH_REMATCH[2]}))
  check_host_ip --server "${BASH_REMATCH[1]}"
  server_address=$canonical_ip
  [ "$server_port" -ge 1024 ] && [ "$server_port" -le 65535 ] ||
    die "--server '$server': expected a UDP port 1024-65535"
fi
[[ $server_id =~ ^[0-9]{1,3}$ ]] && [ "$((10#$server_id))" -le 255 ] || die "--server-id '$server_id': expected a whole number 0-255"
server_prefix=$(printf '44.53.%02x.5f.45.50.52.4f.53.49.4d.41' "$((10#$server_id))")
if [ "$layout" = discovery-server ] && is_given --address && [ "$address" != "$server_address" ]; then
  die "--address $address differs from the --server address $server_address: the server listens on its own address"
fi

[ -n "$out" ] || die "--out is required: the file to write"
out_dir=$(dirname -- "$out")
[ -d "$out_dir" ] || die "--out '$out': directory '$out_dir' does not exist"
[ ! -d "$out" ] || die "--out '$out': is a directory, expected a file name"

# --- render ------------------------------------------------------------------------------------
case "$vendor/$layout" in
  fastdds/loopback) template=$deploy_dir/fastdds-loopback.xml ;;
  cyclonedds/loopback) template=$deploy_dir/cyclonedds-loopback.xml ;;
  fastdds/discovery-server) template=$here/fastdds-discovery-server.xml.in ;;
  fastdds/discovery-server-client) template=$here/fastdds-discovery-client.xml.in ;;
  *) template=$here/$vendor-$layout.xml.in ;;
esac
[ -r "$template" ] || { echo "render.sh: template $template is missing (broken installation)" >&2; exit 1; }

fast_peers="" cyclone_peers=""
for p in "${peer_list[@]+"${peer_list[@]}"}"; do
  fast_peers+="            <locator><udpv4><address>$p</address></udpv4></locator>"$'\n'
  cyclone_peers+="        <Peer address=\"$p\"/>"$'\n'
done
fast_peers=${fast_peers%$'\n'}
peer_words=$(IFS=,; echo "${peer_list[*]+"${peer_list[*]}"}")
cyclone_peers=${cyclone_peers%$'\n'}

tmp=$(mktemp "$out_dir/.render.XXXXXX")
trap 'rm -f "$tmp"' EXIT
while IFS= read -r line || [ -n "$line" ]; do
  case "$line" in
    @FASTDDS_PEER_LOCATORS@) printf '%s\n' "$fast_peers"; continue ;;
    @CYCLONEDDS_PEERS@) printf '%s\n' "$cyclone_peers"; continue ;;
  esac
  line=${line//@INTERFACE@/$interface}
  line=${line//@ADDRESS@/$address}
  line=${line//@PEER_LIST@/$peer_words}
  line=${line//@MAX_PARTICIPANTS@/$max_participants}
  line=${line//@MAX_INDEX@/$max_index}
  line=${line//@SERVER_ADDRESS@/$server_address}
  line=${line//@SERVER_PORT@/$server_port}
  line=${line//@SERVER_PREFIX@/$server_prefix}
  printf '%s\n' "$line"
done <"$template" >"$tmp"

# The shipped loopback file is embedded in the binaries by name; read from a user file, the
# backend takes the default participant profile instead, so mark it default.
if [ "$vendor/$layout" = fastdds/loopback ] && ! grep -q 'is_default_profile="true"' "$tmp"; then
  sed -i 's/<participant profile_name="\([^"]*\)">/<participant profile_name="\1" is_default_profile="true">/' "$tmp"
fi

if left=$(grep -o '@[A-Z_]*@' "$tmp" | sort -u | tr '\n' ' ') && [ -n "$left" ]; then
  echo "render.sh: internal error: placeholders left in the output: $left" >&2
  exit 1
fi
if ! err=$(python3 -c 'import sys, xml.etree.ElementTree as E; E.parse(sys.argv[1])' "$tmp" 2>&1); then
  echo "render.sh: internal error: the rendered file is not well-formed XML: $err" >&2
  exit 1
fi
if [ "$vendor" = fastdds ] && ! grep -q 'is_default_profile="true"' "$tmp"; then
  echo "render.sh: internal error: no default participant profile in the output" >&2
  exit 1
fi
chmod 0644 "$tmp"
mv -f "$tmp" "$out"
trap - EXIT
case "$vendor" in
  fastdds) echo "wrote $out (use: FASTRTPS_DEFAULT_PROFILES_FILE=$(realpath "$out"))" ;;
  cyclonedds) echo "wrote $out (use: CYCLONEDDS_URI=file://$(realpath "$out"))" ;;
esac
