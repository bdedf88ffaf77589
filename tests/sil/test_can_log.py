#!/usr/bin/python3
"""A lockstep paper-y flight through the drivers, read back from its CAN bus log.

rigidlift-sim writes each vehicle's bus to OUT/can-ID.log in `candump -l`
format. This test reads vehicle 1's with python-can's CanutilsLogReader
(Debian's python3-can), the reader can-utils users have, and checks that:

  * the firmware's uavcan.equipment.esc.RawCommand (data type 1030) goes out
    once every 1 kHz tick: 1000 a second, one per log.csv time step;
  * its payload, decoded here from the DroneCAN specification (not from the
    firmware's codec): four int14 values, little-endian, each byte's bits
    filled MSB first, the last partial byte holding the low bits (protocols.md
    A3), tail-array optimised, then the tail byte (single frame: SOT, EOT,
    toggle 0, a transfer id counting mod 32);
  * the commands follow the thrusts in log.csv: with the board's thrust model
    T(c) = (max_thrust / 4)((1 - k) c + k c^2) and the X geometry (rotor at
    azimuth a, arm l: roll moment l sin(a) T, pitch moment -l cos(a) T, the
    drag reaction -spin q T: a counter-clockwise propeller drags the body
    clockwise), the four commands of the tick give back f_1, tx_1, ty_1,
    tz_1 of log.csv's row at the same t within the 14-bit quantisation.

Usage: test_can_log.py --sim PATH/rigidlift-sim (from the source tree).
"""
import argparse
import math
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts"))
from csv_log import read_dicts  # noqa: E402

import can

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))

RAW_COMMAND = 1030
FIRMWARE_NODE = 100  # esc.node_id's default (the board file leaves it)
# The pair's [airframe]: max_thrust 26 N, k = 0.3, arm 0.14 m, q = 0.016 m,
# rotor azimuths and spins at PX4's quad-X defaults (board/qdrone-pair.toml
# sets none of them).
MAX_THRUST, K, ARM, Q = 26.0, 0.3, 0.14, 0.016
AZIMUTH = [math.radians(d) for d in (-45.0, 135.0, 45.0, -135.0)]
SPIN = [1, 1, -1, -1]


def decode_int14_array(payload):
    """The tail-array-optimised int14[<=20] of RawCommand, from the spec."""
    bits = "".join(format(b, "08b") for b in payload)  # stream bit 0 = MSB of byte 0
    values = []
    for n in range(len(payload) * 8 // 14):
        field = bits[14 * n:14 * n + 14]
        # Little-endian: the first 8 stream bits are the low byte, the next 6
        # are bits 13..8 (the partial byte's low bits, written MSB first).
        v = int(field[:8], 2) | (int(field[8:], 2) << 8)
        values.append(v - (1 << 14) if v & (1 << 13) else v)
    return values


def thrust(c):
    return MAX_THRUST / 4.0 * ((1.0 - K) * c + K * c * c)


def fail(why):
    print("FAIL:", why)
    sys.exit(1)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sim", required=True)
    a = ap.parse_args()
    out = tempfile.mkdtemp(prefix="rigidlift-canlog-")
    r = subprocess.run([a.sim, "--board", os.path.join(ROOT, "board/qdrone-pair.toml"),
                        "--scenario", os.path.join(ROOT, "board/scenarios/paper-y.toml"),
                        "--seed", "1", "--out", out], capture_output=True, text=True)
    if r.returncode != 0:
        fail(f"rigidlift-sim exited {r.returncode}: {r.stderr}")
    for name in ("can-1.log", "can-2.log"):
        if not os.path.exists(os.path.join(out, name)):
            fail(f"no {name} (a single run logs its buses by default)")

    commands = {}  # t in microseconds -> [c0..c3]
    tails = []
    with open(os.path.join(out, "can-1.log")) as f:
        for msg in can.io.CanutilsLogReader(f):
            if not msg.is_extended_id:
                fail(f"a standard frame on a DroneCAN bus: {msg}")
            dtid = (msg.arbitration_id >> 8) & 0xFFFF
            source = msg.arbitration_id & 0x7F
            if dtid != RAW_COMMAND or source != FIRMWARE_NODE:
                continue
            data = bytes(msg.data)
            if len(data) != 8:
                fail(f"RawCommand of four int14 is 7 payload bytes and a tail: {data.hex()}")
            tails.append(data[7])
            t_us = round(msg.timestamp * 1e6)
            if t_us in commands:
                fail(f"two RawCommands at t = {msg.timestamp}")
            commands[t_us] = [v / 8191.0 for v in decode_int14_array(data[:7])]
    # One a tick: 1000 a second over the flight's middle.
    in_window = [t for t in commands if 5_000_000 <= t < 20_000_000]
    if len(in_window) != 15000:
        fail(f"{len(in_window)} RawCommands in 15 s, expected 15000 (1 kHz)")
    for k in range(1, len(tails)):
        tid_prev, tid = tails[k - 1] & 0x1F, tails[k] & 0x1F
        if tails[k] & 0xE0 != 0xC0 or tid != (tid_prev + 1) % 32:
            fail(f"tail byte {k}: {tails[k]:#04x} after {tails[k - 1]:#04x}")

    # One rotor's command rounds to 1/8191: dT/dc <= (26/4)(0.7 + 0.6) = 8.45 N,
    # so each rotor's thrust is within 8.45 / 16382 = 5.2e-4 N of the mixer's.
    per_rotor = MAX_THRUST / 4.0 * ((1.0 - K) + 2.0 * K) * 0.5 / 8191.0
    tol = {"f": 4 * per_rotor, "tx": 4 * ARM * per_rotor, "ty": 4 * ARM * per_rotor,
           "tz": 4 * Q * per_rotor}
    compared = flying = 0
    worst = dict.fromkeys(tol, 0.0)
    for row in read_dicts(os.path.join(out, "log.csv"), "test_can_log"):
        t_us = round(float(row["t"]) * 1e6)
        c = commands.get(t_us)
        if c is None:
            continue
        T = [thrust(ck) for ck in c]
        got = {"f": sum(T),
               "tx": sum(ARM * math.sin(a_) * Tk for a_, Tk in zip(AZIMUTH, T)),
               "ty": sum(-ARM * math.cos(a_) * Tk for a_, Tk in zip(AZIMUTH, T)),
               "tz": sum(-s * Q * Tk for s, Tk in zip(SPIN, T))}
        want = {"f": float(row["f_1"]), "tx": float(row["tx_1"]),
                "ty": float(row["ty_1"]), "tz": float(row["tz_1"])}
        for key in tol:
            worst[key] = max(worst[key], abs(got[key] - want[key]))
        compared += 1
        flying += row["mode"] == "flying"
    if compared < 2000 or flying < 1500:
        fail(f"only {compared} log rows matched a RawCommand ({flying} flying)")
    for key, limit in tol.items():
        if worst[key] > limit:
            fail(f"{key}: the commands give {worst[key]:.3g} off log.csv (limit {limit:.3g})")
    print(f"OK: {len(commands)} RawCommands at 1 kHz; {compared} log rows "
          f"({flying} flying) match within the 14-bit quantisation: "
          + ", ".join(f"{k} {worst[k]:.2g} <= {tol[k]:.2g}" for k in tol))


if __name__ == "__main__":
    main()
