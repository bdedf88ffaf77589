"""Datagrams from a spoofed ground-station address on loopback, for the fault
suite's live-spoof entry (and its own test, test_spoof.py).

Sniffer captures the ground station's genuine datagrams to the leader on lo
with an AF_PACKET socket (the link protocol's header, firmware/PROTOCOL.md:
magic "RLNK", sender 0 = the ground station, type 1 GroundToLeader, type 2
GroundCommand), from which it learns the two ports and keeps the latest
GroundToLeader and the first arm command. It then sends, with an IPPROTO_RAW
socket (IP_HDRINCL), IPv4/UDP datagrams whose source address and port are
the ground station's, so the leader's link, which accepts only its peer's
address (hal/linux/udp_link), cannot tell them from the ground station's:
forged references, a forged kill, and the genuine arm replayed byte for byte.

The forgeries keep the captured header's team hash and fix the CRC-32C
(every byte before the last four); they cannot fix the MAC, which is what
protocol version 5 adds: a forgery keeps the captured auth fields and MAC
(version 5's shape, a forged MAC), and the forged kill is also sent in
version 4's layout (no auth fields and MAC, flags and auth_tag_length 0,
the current version byte), what an attacker who knows only the old protocol
sends. Both sockets need CAP_NET_RAW.
"""
import socket
import struct
import threading
import time

MAGIC = b"RLNK"
HEADER = 32  # bytes; payload offsets count from here (PROTOCOL.md)
TYPE_GROUND_TO_LEADER, TYPE_GROUND_COMMAND = 1, 2
COMMAND_ARM, COMMAND_KILL = 1, 5
REF_Z = HEADER + 40 + 16  # GroundToLeader ref_position z, f64
COMMAND_SEQUENCE, COMMAND = HEADER + 0, HEADER + 4  # GroundCommand
SEQUENCE, TIMESTAMP = 12, 24  # header u32, i64
FLAGS, AUTH_TAG_LENGTH, PAYLOAD_LENGTH = 6, 7, 10  # header u8, u8, u16
ETH_P_IP = 0x0800
PACKET_OUTGOING = 4
LOOPBACK = "127.0.0.1"


def _crc_table():
    table = []
    for n in range(256):
        c = n
        for _ in range(8):
            c = (c >> 1) ^ 0x82F63B78 if c & 1 else c >> 1  # Castagnoli, reflected
        table.append(c)
    return table


_TABLE = _crc_table()


def crc32c(data):
    c = 0xFFFFFFFF
    for b in data:
        c = _TABLE[(c ^ b) & 0xFF] ^ (c >> 8)
    return c ^ 0xFFFFFFFF


def crc_ok(datagram):
    return len(datagram) > 4 and crc32c(datagram[:-4]) == struct.unpack_from("<I", datagram, len(datagram) - 4)[0]


def with_crc(datagram):
    d = bytearray(datagram)
    struct.pack_into("<I", d, len(d) - 4, crc32c(bytes(d[:-4])))
    return bytes(d)


def raw_sockets_refused():
    """None when both raw sockets open here, else why not."""
    for family, kind, proto in ((socket.AF_INET, socket.SOCK_RAW, socket.IPPROTO_RAW),
                                (socket.AF_PACKET, socket.SOCK_DGRAM, socket.htons(ETH_P_IP))):
        try:
            socket.socket(family, kind, proto).close()
        except OSError as e:
            return f"socket({family.name}, {kind.name}): {e.strerror}"
    return None


def _checksum16(data):
    if len(data) % 2:
        data += b"\0"
    s = sum(struct.unpack(f"!{len(data) // 2}H", data))
    while s >> 16:
        s = (s & 0xFFFF) + (s >> 16)
    return ~s & 0xFFFF


def ipv4_udp(src, sport, dst, dport, payload):
    """An IPv4 header, a UDP header (with its checksum) and the payload."""
    s, d = socket.inet_aton(src), socket.inet_aton(dst)
    length = 8 + len(payload)
    pseudo = s + d + struct.pack("!BBH", 0, socket.IPPROTO_UDP, length)
    udp = struct.pack("!HHHH", sport, dport, length, 0) + payload
    csum = _checksum16(pseudo + udp) or 0xFFFF
    udp = udp[:6] + struct.pack("!H", csum) + udp[8:]
    ip = struct.pack("!BBHHHBBH4s4s", 0x45, 0, 20 + length, 0, 0x4000, 64, socket.IPPROTO_UDP,
                     0, s, d)
    ip = ip[:10] + struct.pack("!H", _checksum16(ip)) + ip[12:]
    return ip + udp


class Sniffer:
    """The ground station's datagrams to the leader, as they cross lo."""

    def __init__(self, port_range=None, only_ports=None):
        # [lo, hi): the ports of this team's links (rigidlift-fw --world moves
        # every port into blocks above the world's port). Other teams on the
        # same loopback (another live test on this machine) are not captured:
        # their ground station's ports would send the forgeries to their leader.
        # only_ports: exactly these ports at both ends (a test's own sockets).
        self.port_range = port_range
        self.only_ports = set(only_ports) if only_ports else None
        self.sock = socket.socket(socket.AF_PACKET, socket.SOCK_DGRAM, socket.htons(ETH_P_IP))
        self.sock.bind(("lo", ETH_P_IP))
        self.sock.settimeout(0.1)
        self.cond = threading.Condition()
        self.ports = None  # (ground station's, leader's)
        self.src = None
        self.latest = None  # the newest genuine GroundToLeader
        self.latest_count = 0
        self.arm = None  # the first genuine arm GroundCommand
        self.bad_crc = 0
        self.own = set()
        self.raw = socket.socket(socket.AF_INET, socket.SOCK_RAW, socket.IPPROTO_RAW)
        self.running = True
        self.thread = threading.Thread(target=self._loop, daemon=True)
        self.thread.start()

    def _loop(self):
        while self.running:
            try:
                pkt, addr = self.sock.recvfrom(65535)
            except socket.timeout:
                continue
            except OSError:
                return
            if addr[2] == PACKET_OUTGOING:  # lo shows each packet twice
                continue
            ihl = (pkt[0] & 0x0F) * 4
            if pkt[9] != socket.IPPROTO_UDP or len(pkt) < ihl + 8 + HEADER + 4:
                continue
            sport, dport = struct.unpack_from("!HH", pkt, ihl)
            if self.port_range and not all(self.port_range[0] <= p < self.port_range[1]
                                           for p in (sport, dport)):
                continue
            if self.only_ports and not (sport in self.only_ports and dport in self.only_ports):
                continue
            d = pkt[ihl + 8:]
            if d[:4] != MAGIC or struct.unpack_from("<H", d, 8)[0] != 0 or d in self.own:
                continue
            kind = d[5]
            if kind not in (TYPE_GROUND_TO_LEADER, TYPE_GROUND_COMMAND):
                continue
            if not crc_ok(d):
                self.bad_crc += 1
                continue
            with self.cond:
                self.ports = (sport, dport)
                self.src = socket.inet_ntoa(pkt[12:16])
                if kind == TYPE_GROUND_TO_LEADER:
                    self.latest = d
                    self.latest_count += 1
                elif self.arm is None and d[COMMAND] == COMMAND_ARM:
                    self.arm = d
                self.cond.notify_all()

    def send(self, datagram):
        """As the ground station: its address and port, to the leader's."""
        if self.ports is None:
            raise RuntimeError("no genuine ground-station datagram captured yet")
        self.own.add(datagram)
        self.raw.sendto(ipv4_udp(self.src, self.ports[0], LOOPBACK, self.ports[1], datagram),
                        (LOOPBACK, 0))

    def next_genuine(self, timeout=1.0):
        with self.cond:
            seen = self.latest_count
            if not self.cond.wait_for(lambda: self.latest_count > seen, timeout):
                raise RuntimeError("the ground station's stream stopped")
            return self.latest

    def forge_reference(self, count, dz):
        """After each of the next `count` genuine GroundToLeader: a copy one
        sequence number ahead, 10 ms later, its reference `dz` higher."""
        for _ in range(count):
            d = bytearray(self.next_genuine())
            seq = struct.unpack_from("<I", d, SEQUENCE)[0]
            struct.pack_into("<I", d, SEQUENCE, (seq + 1) & 0xFFFFFFFF)
            struct.pack_into("<q", d, TIMESTAMP, struct.unpack_from("<q", d, TIMESTAMP)[0] + 10_000_000)
            struct.pack_into("<d", d, REF_Z, struct.unpack_from("<d", d, REF_Z)[0] + dz)
            self.send(with_crc(d))
        return count

    def forged_kill(self, k):
        """The captured arm made a kill: a new command number, a later header sequence."""
        if self.arm is None:
            raise RuntimeError("no genuine arm captured")
        d = bytearray(self.arm)
        struct.pack_into("<I", d, SEQUENCE, (struct.unpack_from("<I", d, SEQUENCE)[0] + 100 + k) & 0xFFFFFFFF)
        if self.latest is not None:
            struct.pack_into("<q", d, TIMESTAMP, struct.unpack_from("<q", self.latest, TIMESTAMP)[0])
        struct.pack_into("<I", d, COMMAND_SEQUENCE,
                         (struct.unpack_from("<I", d, COMMAND_SEQUENCE)[0] + 100) & 0xFFFFFFFF)
        d[COMMAND] = COMMAND_KILL
        return with_crc(d)

    def forged_kill_v4(self, k):
        """forged_kill(k) in version 4's layout: the payload then the CRC, no
        auth fields or MAC, flags and auth_tag_length 0."""
        d = self.forged_kill(k)
        payload = struct.unpack_from("<H", d, PAYLOAD_LENGTH)[0]
        old = bytearray(d[:HEADER + payload] + b"\0\0\0\0")
        old[FLAGS] = 0
        old[AUTH_TAG_LENGTH] = 0
        return with_crc(old)

    def forge_kill(self, count):
        """`count` forged kills, each in version 5's shape (a forged MAC) and
        in version 4's layout: 2 * count datagrams."""
        for k in range(count):  # repeated as the ground station repeats a command
            self.send(self.forged_kill(k))
            self.send(self.forged_kill_v4(k))
            time.sleep(0.02)
        return 2 * count

    def replay_arm(self, count):
        if self.arm is None:
            raise RuntimeError("no genuine arm captured")
        for _ in range(count):
            self.own.discard(self.arm)  # the genuine one, sent again as it was
            self.raw.sendto(ipv4_udp(self.src, self.ports[0], LOOPBACK, self.ports[1], self.arm),
                            (LOOPBACK, 0))
            time.sleep(0.02)
        return count

    def close(self):
        self.running = False
        self.thread.join(timeout=1)
        self.sock.close()
        self.raw.close()
