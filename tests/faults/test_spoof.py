#!/usr/bin/python3
"""The spoofed ground station's injector itself (spoof.py): its CRC-32C, and a
raw datagram that a socket connected to the ground station's address takes
for the ground station's. Skipped (exit 0 with a message) without CAP_NET_RAW."""
import os
import socket
import struct
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import spoof


def genuine(kind, seq, payload):
    """A datagram as PROTOCOL.md lays it out (version 5: flags bit 0, 24 bytes of
    auth fields and a 16-byte MAC, here arbitrary, before the CRC), sender 0."""
    head = struct.pack("<4sBBBBHHIQq", b"RLNK", 5, kind, 1, 40, 0, len(payload), seq,
                       0x1122334455667788, 123_000_000)
    return spoof.with_crc(head + payload + bytes(range(1, 41)) + b"\0\0\0\0")


def main():
    # CRC-32C's check value (RFC 3720 / iSCSI): "123456789" -> 0xE3069283.
    assert spoof.crc32c(b"123456789") == 0xE3069283, hex(spoof.crc32c(b"123456789"))
    why = spoof.raw_sockets_refused()
    if why:
        print(f"test_spoof: skipped: raw sockets are not allowed here ({why})")
        return 0
    leader = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    leader.bind(("127.0.0.1", 0))
    gcs = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    gcs.bind(("127.0.0.1", 0))
    # The leader's link takes datagrams from its peer only (hal/linux/udp_link):
    # connect() makes the kernel drop everything else.
    leader.connect(gcs.getsockname())
    leader.settimeout(2.0)
    # Only this test's two sockets: live tests running beside it on the same
    # loopback send genuine ground datagrams too (ctest -j).
    sniffer = spoof.Sniffer(only_ports={gcs.getsockname()[1], leader.getsockname()[1]})
    try:
        arm = genuine(spoof.TYPE_GROUND_COMMAND, 7, struct.pack("<IB", 41, spoof.COMMAND_ARM))
        ground = genuine(spoof.TYPE_GROUND_TO_LEADER, 9, bytes(153))
        for d in (arm, ground):
            gcs.sendto(d, leader.getsockname())
            assert leader.recv(512) == d
        deadline = time.monotonic() + 2
        while (sniffer.arm is None or sniffer.latest is None) and time.monotonic() < deadline:
            time.sleep(0.01)
        assert sniffer.arm == arm and sniffer.latest == ground, "the sniffer missed them"
        assert sniffer.ports == (gcs.getsockname()[1], leader.getsockname()[1]), sniffer.ports
        # A forged kill: the arm with command 5, a new command number, header
        # sequence 100 ahead, the CRC fixed; from the ground station's port.
        kill = sniffer.forged_kill(0)
        assert spoof.crc_ok(kill)
        assert kill[spoof.COMMAND] == spoof.COMMAND_KILL
        assert struct.unpack_from("<I", kill, spoof.COMMAND_SEQUENCE)[0] == 141
        assert struct.unpack_from("<I", kill, spoof.SEQUENCE)[0] == 107
        assert kill[16:24] == arm[16:24]  # the team hash kept
        old = sniffer.forged_kill_v4(0)
        assert kill[-44:-4] == arm[-44:-4]  # the captured auth fields and MAC kept
        assert spoof.crc_ok(old) and old[:6] == kill[:6] and old[8:spoof.HEADER + 5] == \
            kill[8:spoof.HEADER + 5]
        assert old[spoof.FLAGS] == 0 and old[spoof.AUTH_TAG_LENGTH] == 0
        assert len(old) == spoof.HEADER + 5 + 4 and old[spoof.HEADER + 4] == spoof.COMMAND_KILL
        sniffer.send(kill)
        got, source = leader.recvfrom(512)
        assert got == kill and source == gcs.getsockname(), (source, gcs.getsockname())
        # A reference forgery follows the next genuine GroundToLeader.
        import threading
        t = threading.Timer(0.1, lambda: gcs.sendto(ground, leader.getsockname()))
        t.start()
        spoof.Sniffer.forge_reference(sniffer, 1, 0.5)
        t.join()
        assert leader.recv(512) == ground
        forged = leader.recv(512)
        assert spoof.crc_ok(forged)
        assert struct.unpack_from("<d", forged, spoof.REF_Z)[0] == 0.5
        assert struct.unpack_from("<I", forged, spoof.SEQUENCE)[0] == 10
        # The replay is the genuine arm, byte for byte.
        sniffer.replay_arm(1)
        got, source = leader.recvfrom(512)
        assert got == arm and source == gcs.getsockname()
    finally:
        sniffer.close()
    print("test_spoof: the injector's datagrams arrive from the ground station's address")
    return 0


if __name__ == "__main__":
    sys.exit(main())
