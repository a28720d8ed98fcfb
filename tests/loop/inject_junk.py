"""Injects frames armctl must drop onto the udp host bus, with python-can (a real peer).

  inject_junk.py GROUP PORT SECONDS  -> prints "injected foreign=<n> wrong_len=<n> ..."
Kinds: foreign IDs (0x7F0..); MIT replies of the wrong length (0..5, 7, 8 bytes) on a real reply
ID; CAN FD frames (12 bytes) on a real reply ID; extended-ID frames whose 29-bit ID equals a
reply ID; 6-byte replies on a real reply ID naming a drive that does not exist; datagrams that
are not msgpack.
"""
import socket
import struct
import sys
import time

import can

group, port, secs = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
reply_ids = [int(x, 0) for x in sys.argv[4].split(",")] if len(sys.argv) > 4 else [0x101, 0x102]
bus = can.Bus(interface="udp_multicast", channel=group, port=port, hop_limit=0)
raw = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
raw.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, struct.pack("B", 0))
raw.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_IF, socket.inet_aton("127.0.0.1"))
n = {"foreign": 0, "wrong_len": 0, "fd": 0, "extended": 0, "unknown_drive": 0, "garbage": 0}
LENS = [0, 1, 2, 3, 4, 5, 7, 8]
t_end = time.time() + secs
i = 0
while time.time() < t_end:
    rid = reply_ids[i % len(reply_ids)]
    bus.send(can.Message(arbitration_id=0x7F0 + (i % 8), data=bytes([i & 0xFF] * 8), is_extended_id=False))
    n["foreign"] += 1
    bus.send(can.Message(arbitration_id=rid, data=bytes([rid & 0xFF, 1, 2, 3, 4, 5, 6, 7][: LENS[i % len(LENS)]]), is_extended_id=False))
    n["wrong_len"] += 1
    bus.send(can.Message(arbitration_id=rid, data=bytes([rid & 0xFF] + [0x80] * 11), is_extended_id=False, is_fd=True))
    n["fd"] += 1
    bus.send(can.Message(arbitration_id=rid, data=bytes([rid & 0xFF, 0x80, 0, 0x80, 0x08, 0]), is_extended_id=True))
    n["extended"] += 1
    bus.send(can.Message(arbitration_id=rid, data=bytes([0x55, 0x80, 0, 0x80, 0x08, 0]), is_extended_id=False))
    n["unknown_drive"] += 1
    raw.sendto(b"\x93not a can frame" + bytes([i & 0xFF]), (group, port))
    n["garbage"] += 1
    i += 1
    time.sleep(0.01)
bus.shutdown()
print("injected " + " ".join(f"{k}={v}" for k, v in n.items()))
