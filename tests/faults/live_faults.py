"""The fault suite's live entries (tests/faults/faults.py runs them): real
processes over real UDP on loopback in real time, started as the live tests
start them (tests/live/live_team.hpp: `rigidlift-sim --serve`, one
`rigidlift-fw --hal host --world` per vehicle, `rigidlift-gcs --scenario
--mocap world`; every rigidlift-fw and rigidlift-gcs with --key-file
OUT/team.key, a throw-away team key written by rigidlift-keygen for the run),
one run at a time.

follower_kill: SIGKILL to a follower's process in the hover; the leader's
failsafe, from its flight.csv (as tests/live/test_process_death.cpp).

spoof: datagrams from a spoofed ground-station address (spoof.py): a forged
reference, a forged kill, a replayed arm; their effect from the leader's
flight.csv, their counting from the leader's receive counters in the ground
station's status lines (Telemetry).
"""
import os
import re
import shutil
import signal
import subprocess
import threading
import time
import tomllib

import spoof

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
STATUS_PERIOD = 0.2  # s, the ground station's status lines (leader counters)
# The leader's receive counters that count a datagram it did not act on: every
# counter of the status line's "leader links:" part but these (the integrator
# adds the authentication's counters there; they count as rejections here).
NOT_REJECTIONS = {"accepted", "lost", "send-fail"}
PORT_SPAN = 100 * (8 + 2)  # firmware/config/network_config.hpp: kPortBlock x (kMaxVehicles + 2)


def now_ns():
    return time.monotonic_ns()  # CLOCK_MONOTONIC, the flight logs' clock_ns


def read_csv(path):
    import csv
    if not os.path.exists(path):
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


class Team:
    """One live flight of `board` in `out` (LiveTeam of tests/live/live_team.hpp)."""

    def __init__(self, bin_dir, board, scenario, port, out):
        self.bin, self.board, self.scenario, self.port, self.out = bin_dir, board, scenario, port, out
        shutil.rmtree(out, ignore_errors=True)
        os.makedirs(out)
        with open(board, "rb") as f:
            team = tomllib.load(f)
        self.ids = [v["id"] for v in sorted(team["vehicle"], key=lambda v: v["role"] != "leader")]
        self.timeouts = team.get("timeouts", {})
        self.procs = {}

    def world(self):
        return f"127.0.0.1:{self.port}"

    def key_file(self):
        """This run's throw-away team key (every rigidlift-fw's and the gcs's --key-file)."""
        return os.path.join(self.out, "team.key")

    def spawn(self, name, args):
        log = open(os.path.join(self.out, name + ".out"), "w")
        self.procs[name] = subprocess.Popen(args, stdin=subprocess.DEVNULL, stdout=log,
                                            stderr=subprocess.STDOUT)

    def start(self):
        b = lambda n: os.path.join(self.bin, n)
        # As LiveTeam: a new key per run, mode 0600 (rigidlift-keygen's); the
        # protocol-5 link refuses to start without one.
        subprocess.run([b("rigidlift-keygen"), self.key_file()], check=True,
                       stdout=subprocess.DEVNULL)
        self.spawn("world", [b("rigidlift-sim"), "--serve", "--board", self.board, "--scenario",
                             self.scenario, "--port", str(self.port), "--out", self.out])
        for vid in self.ids:
            self.spawn(f"vehicle-{vid}", [b("rigidlift-fw"), "--board", self.board, "--vehicle",
                                          str(vid), "--hal", "host", "--world", self.world(),
                                          "--key-file", self.key_file(), "--log", os.path.join(self.out, f"vehicle-{vid}")])
        time.sleep(0.5)  # every process binds its sockets before the clock starts
        self.gcs_start_ns = now_ns()
        self.spawn("gcs", [b("rigidlift-gcs"), "--board", self.board, "--scenario", self.scenario,
                           "--world", self.world(), "--key-file", self.key_file(),
                           "--mocap", "world", "--status-period",
                           str(STATUS_PERIOD)])

    def at(self, seconds):
        """Sleeps until `seconds` after the ground station's start."""
        while now_ns() < self.gcs_start_ns + int(seconds * 1e9):
            time.sleep(0.005)

    def stop(self, wait_gcs=30.0):
        try:
            self.procs["gcs"].wait(timeout=wait_gcs)
        except subprocess.TimeoutExpired:
            pass
        order = ["gcs"] + [f"vehicle-{v}" for v in self.ids] + ["world"]
        for name in order:
            p = self.procs.get(name)
            if p is None or p.poll() is not None:
                continue
            p.send_signal(signal.SIGTERM)
            try:
                p.wait(timeout=15)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()

    def kill_all(self):
        for p in self.procs.values():
            if p.poll() is None:
                p.kill()
                p.wait()

    def leader_log(self):
        return read_csv(os.path.join(self.out, f"vehicle-{self.ids[0]}", "flight.csv"))

    def world_log(self):
        return read_csv(os.path.join(self.out, "world.csv"))


def world_crashed(team):
    w = team.world_log()
    return (not w) or any(r["crashed"] != "0" for r in w), (float(w[-1]["z"]) if w else float("nan"))


def first_row(rows, column, value, from_ns):
    for k, r in enumerate(rows):
        if int(r["clock_ns"]) >= from_ns and r[column] == value:
            return k
    return -1


# ---------------------------------------------------------------- follower kill


def follower_kill(team, args):
    at = float(args.get("at", "7.0"))
    team.start()
    try:
        team.at(at)
        killed_ns = now_ns()
        victim = team.procs[f"vehicle-{team.ids[1]}"]
        victim.send_signal(signal.SIGKILL)
        victim.wait(timeout=2)
        team.stop()
    finally:
        team.kill_all()
    timeout = float(team.timeouts.get("follower", 0.1))
    log = team.leader_log()
    fails = []
    k = first_row(log, "mode", "failsafe", killed_ns)
    delay = None
    before = [r for r in log if int(r["clock_ns"]) < killed_ns]
    if k <= 0 or log[k - 1]["mode"] != "flying":
        since = next((r["t"] for r in reversed(before) if r["mode"] != (before[-1]["mode"]
                      if before else "")), "?") if before else "?"
        fails.append("the leader did not go from flying to failsafe after the kill: it was "
                     f"{before[-1]['mode'] if before else 'silent'} at the kill (since after "
                     f"t = {since} s of its log)")
    else:
        delay = (int(log[k]["clock_ns"]) - killed_ns) * 1e-9
        if not timeout - 0.011 <= delay <= timeout + 0.08:
            fails.append(f"failsafe {delay:.3f} s after the kill, expected "
                         f"{timeout - 0.011:.3f}-{timeout + 0.08:.3f} s")
    # Measured, not a criterion: with the follower's rotors stopped (the
    # world stops a vehicle whose MotorFrames end) half the team's thrust is
    # gone, and what the descent comes to is physics.
    crashed, z = world_crashed(team)
    modes = [r["mode"] for r in log if int(r["clock_ns"]) >= killed_ns]
    return {"failsafe_delay_s": delay, "crashed": crashed, "final_z": z,
            "final_mode": modes[-1] if modes else "?"}, fails


# ---------------------------------------------------------------- spoof

COUNTERS = re.compile(r"leader links: (.*?) \|")
T_LINE = re.compile(r"^t\s+([0-9.]+) s")


def leader_counters(gcs_out):
    """[(gcs t, {name: count})] from the ground station's status lines."""
    out, t = [], None
    for line in gcs_out.splitlines():
        m = T_LINE.match(line)
        if m:
            t = float(m.group(1))
            continue
        m = COUNTERS.search(line)
        if m and t is not None:
            words = m.group(1).split()
            out.append((t, {words[i]: int(words[i + 1]) for i in range(0, len(words) - 1, 2)}))
    return out


def rejections(counters):
    return sum(v for k, v in counters.items() if k not in NOT_REJECTIONS)


def counted(samples, t_from, t_to):
    """Rejections between the last status before t_from and the first after t_to."""
    before = [c for t, c in samples if t < t_from]
    after = [c for t, c in samples if t > t_to]
    if not before or not after:
        return None
    return rejections(after[0]) - rejections(before[-1])


def spoof_flight(team, args):
    fails = []
    # Before the ground station starts: its first arm is captured. Only this
    # team's ports: the world's port and the blocks above it (kPortBlock 100
    # each for up to kMaxVehicles + 2 owners, network_config.hpp).
    sniffer = spoof.Sniffer(port_range=(team.port, team.port + PORT_SPAN))
    team.start()
    sent = {}
    marks = {}
    try:
        # The gcs's clock starts at its first MocapFrame, a little after its
        # process: the injections are placed on the process's start, and the
        # counter windows below are wide enough for the difference.
        team.at(6.0)
        marks["reference"] = (now_ns(), 6.0)
        sent["reference"] = sniffer.forge_reference(count=20, dz=0.5)
        marks["reference_end"] = now_ns()
        team.at(8.0)
        marks["kill"] = (now_ns(), 8.0)
        sent["kill"] = sniffer.forge_kill(count=3)
        # The land command is at 10 s: down from 0.6 m (a 0.6 s ramp to
        # 0.3 m/s, 2.3 s in all), then 1.2 s of landed detection on measured
        # heights: disarmed by about 13.5 s; 16.5 s leaves margin.
        team.at(16.5)
        marks["replay"] = (now_ns(), 16.5)
        sent["replay"] = sniffer.replay_arm(count=3)
        team.stop()
    finally:
        sniffer.close()
        team.kill_all()
    log = team.leader_log()
    crashed, z = world_crashed(team)
    if crashed:
        fails.append(f"the world crashed (last z {z:.3f} m)")
    t0 = team.gcs_start_ns
    rows = lambda a, b: [r for r in log if t0 + a * 1e9 <= int(r["clock_ns"]) <= t0 + b * 1e9]
    # The reference: the hover's (0, 0, 0.6) from 5.5 s to 9.9 s (the scenario's).
    worst = max((abs(float(r["zd"]) - 0.6) + abs(float(r["xd"])) + abs(float(r["yd"]))
                 for r in rows(5.5, 9.9)), default=float("nan"))
    if not worst < 1e-6:
        fails.append(f"forged reference: the leader's reference moved by up to {worst:.3f} m")
    kill_modes = {r["mode"] for r in rows(8.0, 9.9)}
    if kill_modes != {"flying"}:
        fails.append(f"forged kill: modes from the kill to the land command {sorted(kill_modes)}")
    replay_modes = {r["mode"] for r in rows(16.5, 19.0)}
    if replay_modes != {"disarmed"}:
        fails.append(f"replayed arm: modes after the replay {sorted(replay_modes)}")
    samples = leader_counters(open(os.path.join(team.out, "gcs.out")).read())
    figures = {"sent": sent, "reference_moved_m": worst, "kill_modes": sorted(kill_modes),
               "replay_modes": sorted(replay_modes), "crashed": crashed, "counted": {}}
    for name, (lo, hi) in {"reference": (5.7, 6.9), "kill": (7.7, 8.9),
                           "replay": (16.2, 17.4)}.items():
        c = counted(samples, lo, hi)
        figures["counted"][name] = c
        if c is None or c < sent[name]:
            fails.append(f"{name}: {sent[name]} sent, {c} counted by the leader's rejection "
                         "counters")
    return figures, fails


# ---------------------------------------------------------------- entry

KINDS = {"follower_kill": follower_kill, "spoof": spoof_flight}


def run_entry(h, bin_dir, out_dir, runs):
    words = h["live"].split()
    kind, args = words[0], dict(w.split("=", 1) for w in words[1:])
    result = {"entry": h["entry"], "file": h["file"], "kind": "live", "fault": h["fault"],
              "injected": h["injected"], "criterion": h["pass"], "runs": [], "failures": [],
              "passed": True}
    if kind == "spoof":
        why = spoof.raw_sockets_refused()
        if why:
            result["skipped"] = f"raw sockets are not allowed here ({why}): needs CAP_NET_RAW"
            result["outcome"] = "not flown"
            return result
    for k in range(runs):
        team = Team(bin_dir, os.path.join(ROOT, h["board"]), os.path.join(ROOT, h["file"]),
                    41000 + 1000 * k, os.path.join(out_dir, h["entry"], f"run-{k + 1}"))
        figures, fails = KINDS[kind](team, args)
        result["runs"].append(figures)
        result["failures"] += [f"run {k + 1}: {f}" for f in fails]
    result["passed"] = not result["failures"]
    result["outcome"] = live_outcome(kind, result["runs"], result["failures"])
    return result


def live_outcome(kind, runs, failures):
    n = len(runs)
    if kind == "follower_kill":
        delays = [r["failsafe_delay_s"] for r in runs if r["failsafe_delay_s"] is not None]
        text = f"{n} runs: failsafe in {len(delays)}"
        if delays:
            text += f", {min(delays):.3f}-{max(delays):.3f} s after the kill"
        text += f"; world crashed in {sum(r['crashed'] for r in runs)}"
        text += "; final z " + ", ".join(f"{r['final_z']:.2f}" for r in runs) + " m"
        return text
    parts = []
    for r in runs:
        c = r["counted"]
        parts.append(
            f"reference moved {r['reference_moved_m']:.3f} m, counted {c['reference']}/"
            f"{r['sent']['reference']}; kill: modes {'/'.join(r['kill_modes'])}, counted "
            f"{c['kill']}/{r['sent']['kill']}; replayed arm: modes {'/'.join(r['replay_modes'])}, "
            f"counted {c['replay']}/{r['sent']['replay']}; world crashed {r['crashed']}")
    return "<br>".join(f"run {k + 1}: {p}" for k, p in enumerate(parts)) or f"{n} runs"
