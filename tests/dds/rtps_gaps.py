#!/usr/bin/env python3
"""Counts the RTPS GAP submessages sent on a namespace's loopback while it runs.

Prints "ready" once it captures, then, on SIGTERM or SIGINT, one JSON object: the RTPS
datagrams seen and, per writer and destination port, how many GAPs it received and the widest
range of sequence numbers one of them declared irrelevant. Run it inside the namespace (root:
a raw AF_PACKET socket on lo).
"""
import json
import signal
import socket
import struct
import sys

ETH_P_ALL = 3
GAP = 0x08
stop = False


def on_signal(_signum, _frame):
    global stop
    stop = True


def sequence_number(body, offset, order):
    high, low = struct.unpack(order + "iI", body[offset:offset + 8])
    return (high << 32) | low


def main():
    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)
    sock = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.ntohs(ETH_P_ALL))
    sock.bind(("lo", 0))
    sock.settimeout(0.2)
    print("ready", flush=True)
    datagrams = 0
    gaps = {}
    while not stop:
        try:
            frame, address = sock.recvfrom(70000)
        except (socket.timeout, InterruptedError):
            continue
        if address[2] == socket.PACKET_OUTGOING:  # each loopback packet shows up twice
            continue
        ip = frame[14:]
        if len(ip) < 28 or ip[9] != socket.IPPROTO_UDP:
            continue
        header = (ip[0] & 0x0F) * 4
        source_port, destination_port = struct.unpack("!HH", ip[header:header + 4])
        rtps = ip[header + 8:]
        if rtps[:4] != b"RTPS":
            continue
        datagrams += 1
        offset = 20  # protocol, version, vendor, GUID prefix
        while offset + 4 <= len(rtps):
            kind, flags = rtps[offset], rtps[offset + 1]
            order = "<" if flags & 1 else ">"
            length = struct.unpack(order + "H", rtps[offset + 2:offset + 4])[0]
            body = rtps[offset + 4:offset + 4 + length]
            if kind == GAP and len(body) >= 24:
                # readerId, writerId, gapStart, gapList.bitmapBase: gapStart .. base-1 are irrelevant
                start = sequence_number(body, 8, order)
                base = sequence_number(body, 16, order)
                key = f"writer {body[4:8].hex()} from port {source_port} to port {destination_port}"
                entry = gaps.setdefault(key, {"gaps": 0, "widest": 0, "last": None})
                entry["gaps"] += 1
                entry["widest"] = max(entry["widest"], base - start)
                entry["last"] = [start, base]
            if length == 0:
                break
            offset += 4 + length
    print(json.dumps({"rtps_datagrams": datagrams, "gaps": gaps}), flush=True)


if __name__ == "__main__":
    sys.exit(main())
