#!/usr/bin/python3
"""The fault-injection flight suite (issue 15): every entry is a scenario file in
tests/faults/ whose header holds the fault, what is injected, the pass criterion
in words and the checks that assert it (`# check: NAME key=value ...`).

    faults.py [--lockstep] [--live] [--only NAME[,NAME]] [--out DIR] [--table FILE]
              [--jobs N] [--sim PATH] [--bin DIR] [--live-runs N]

Lockstep entries fly every seed of their header (`# seeds:`) on the RELEASE
rigidlift-sim (the dev preset's sanitizers fly at 1.6x real time), at most
--jobs at once (default 2); the live entries (live_faults.py) fly --live-runs
times each (default 3), one at a time. Writes DIR/faults.json and, with
--table, the Markdown table of docs/faults.md. Exit 0 when every entry
passed, 1 when one failed, 2 on bad input; a live entry that cannot run
(no CAP_NET_RAW) is skipped with a message and counts as neither.

An entry whose header has `# known_failure: REASON (issue N)` is an expected
failure, strictly: it is still flown and checked, the table says
"FAIL (known: REASON)" and it does not fail the run; but if it passes, the
run fails ("pass, UNEXPECTED"), so the list of known failures stays true.
"""
import argparse
import concurrent.futures
import csv
import glob
import json
import math
import os
import re
import shutil
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
DEFAULT_BIN = os.path.join(ROOT, "build", "release", "bin")
EXIT_COMPLETED, EXIT_CRASHED, EXIT_BAD, EXIT_FAILED = 0, 1, 2, 3  # rigidlift-sim's
# What the measurements mean, written by hand when the entries were measured:
# appended to the generated page as it is.
FINDINGS = os.path.join(HERE, "findings.md")
LAND_TOLERANCE = 0.05  # m: the firmware's landed test (README "Failsafes": within 5 cm)


class BadInput(Exception):
    pass


def percentile(values, q):
    """Linear interpolation between closest ranks (numpy's default, as scripts/campaign)."""
    if not values:
        return None
    v = sorted(values)
    pos = (len(v) - 1) * q / 100.0
    lo = math.floor(pos)
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (v[hi] - v[lo]) * (pos - lo)


def parse_header(path):
    """The leading `# key: value` comment lines; `#   text` continues the last key.
    check, sweep and baseline may repeat; the others are single."""
    h = {"file": os.path.relpath(path, ROOT), "check": [], "sweep": [], "baseline": []}
    last = None
    with open(path) as f:
        for n, line in enumerate(f, 1):
            if not line.startswith("#"):
                break
            body = line[1:].rstrip("\n")
            m = re.match(r" ([a-z_]+): (.*)$", body)
            if m:
                key, value = m.group(1), m.group(2).strip()
                if key in ("check", "sweep", "baseline"):
                    h[key].append(value)
                elif key in h:
                    raise BadInput(f"{path}:{n}: {key}: given twice")
                else:
                    h[key] = value
                last = key
            elif body.startswith("   ") and last is not None:
                if last in ("check", "sweep", "baseline"):
                    raise BadInput(f"{path}:{n}: {last}: one line each")
                h[last] += " " + body.strip()
            else:
                raise BadInput(f"{path}:{n}: expected '# key: value' or '#   continued'")
    for key in ("entry", "fault", "injected", "pass"):
        if key not in h:
            raise BadInput(f"{path}: header: missing '# {key}:'")
    if "live" not in h:
        for key in ("board", "seeds"):
            if key not in h:
                raise BadInput(f"{path}: header: missing '# {key}:'")
        if not h["check"]:
            raise BadInput(f"{path}: header: no '# check:' line")
        a, _, b = h["seeds"].partition("-")
        if not a.isdigit() or not b.isdigit() or int(b) < int(a):
            raise BadInput(f"{path}: seeds: expected A-B, got {h['seeds']!r}")
        h["seed_list"] = list(range(int(a), int(b) + 1))
        if len(h["seed_list"]) < 20:
            raise BadInput(f"{path}: seeds: at least 20 (one seed proves nothing)")
        h["checks"] = [parse_check(path, c) for c in h["check"]]
        names = [board_name(b.strip()) for b in h["board"].split(",")]
        for name, args in h["checks"]:
            if "board" in args and args["board"] not in names:
                raise BadInput(f"{path}: check {name}: board={args['board']} is none of the "
                               f"entry's boards ({', '.join(names)}; a board file's name "
                               "without .toml)")
    return h


def board_name(path):
    """A board file's name without .toml: how checks (board=) and run directories name it."""
    return os.path.basename(path)[:-5]


def parse_check(path, text):
    words = text.split()
    args = {}
    for w in words[1:]:
        k, eq, v = w.partition("=")
        if not eq:
            raise BadInput(f"{path}: check {text!r}: expected key=value, got {w!r}")
        args[k] = v
    if words[0] not in CHECKS:
        raise BadInput(f"{path}: check {words[0]!r}: unknown (known: {', '.join(sorted(CHECKS))})")
    if words[0] in LIMIT_CHECKS:
        try:
            limit = float(args["value"])
        except (KeyError, ValueError):
            limit = float("nan")
        if not (math.isfinite(limit) and limit > 0):
            raise BadInput(f"{path}: check {text!r}: value= must be a finite number > 0 "
                           f"(got {args.get('value')!r})")
    return (words[0], args)


# ---------------------------------------------------------------- one run


def read_log(path):
    """log.csv as columns: t, z, mode, failures (what the checks read)."""
    rows = {"t": [], "z": [], "mode": [], "failures": []}
    if not os.path.exists(path):
        return rows
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            rows["t"].append(float(r["t"]))
            rows["z"].append(float(r["z"]))
            rows["mode"].append(r["mode"])
            rows["failures"].append(int(r["failures"]))
    return rows


def fly(sim, board, scenario, seed, sets, out):
    os.makedirs(out, exist_ok=True)
    cmd = [sim, "--board", os.path.join(ROOT, board), "--scenario", os.path.join(ROOT, scenario),
           "--seed", str(seed), "--out", out, "--can-log", "off"]
    for k, v in sets:
        cmd += ["--set", f"{k}={v}"]
    t0 = time.monotonic()
    r = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.monotonic() - t0
    if r.returncode == EXIT_BAD:
        raise BadInput(f"{' '.join(cmd)}: {r.stderr.strip()}")
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    run = {"seed": seed, "sets": dict(sets), "exit": r.returncode, "summary": summary,
           "wall_s": wall, "log": read_log(os.path.join(out, "log.csv")),
           "command": replay_command(sim, board, scenario, seed, sets), "dir": out}
    return run


def replay_command(sim, board, scenario, seed, sets):
    """The run's command line from the source tree, any output directory."""
    rel = lambda p: os.path.relpath(os.path.abspath(p), ROOT)
    words = [rel(sim), "--board", board, "--scenario", scenario, "--seed", str(seed)]
    for k, v in sets:
        words += ["--set", f"{k}={v}"]
    return " ".join(words + ["--out", "DIR"])


def first_mode_at(log, mode, after):
    for t, m in zip(log["t"], log["mode"]):
        if t >= after and m == mode:
            return t
    return None


# ---------------------------------------------------------------- checks
# Each takes (run, args) and returns (ok, note); figures go into run["figures"].


def check_no_crash(run, args):
    s = run["summary"]
    return (not s["crashed"],
            f"crashed: {s.get('crash_reason', '')} at {s['sim_time_s']:.2f} s" if s["crashed"] else "")


def check_completed(run, args):
    s = run["summary"]
    return (run["exit"] == EXIT_COMPLETED and s["completed"],
            "" if s["completed"] else f"not completed (exit {run['exit']}, "
            f"{s.get('failed_reason') or s.get('crash_reason', '')})")


def check_exit_status(run, args):
    want = int(args["value"])
    return (run["exit"] == want, f"exit {run['exit']}, expected {want}")


def check_failsafe_after(run, args):
    t0 = float(args["t"])
    at = first_mode_at(run["log"], "failsafe", t0)
    if at is None:
        return (False, f"no failsafe after {t0} s")
    delay = at - t0
    run["figures"]["failsafe_delay_s"] = delay
    ok = float(args["min"]) - 1e-9 <= delay <= float(args["max"]) + 1e-9
    return (ok, f"failsafe {delay:.3f} s after the fault, expected {args['min']}-{args['max']} s")


def on_ground_disarmed(run):
    log = run["log"]
    if not log["t"]:
        return False
    ground = log["z"][0]
    return log["mode"][-1] == "disarmed" and abs(log["z"][-1] - ground) <= LAND_TOLERANCE


def check_ends_disarmed_on_ground(run, args):
    ok = on_ground_disarmed(run) and not run["summary"]["crashed"]
    run["figures"]["landed"] = ok
    log = run["log"]
    return (ok, f"last row: mode {log['mode'][-1] if log['mode'] else '?'}, "
            f"z {log['z'][-1] if log['z'] else float('nan'):.3f} m")


CONTACT = 0.001  # m: within this of the ground height, the team touches it


def touchdown_rebound(log):
    """Highest point above the ground after the first touch-down of a landing
    or failsafe descent, up to the disarm that ends it (m), or None when it
    never touched down. A later flight of the same run is not a rebound."""
    if not log["t"]:
        return None
    ground = log["z"][0]
    touched = False
    high = 0.0
    for z, mode in zip(log["z"], log["mode"]):
        if not touched and mode in ("landing", "failsafe") and z - ground < CONTACT:
            touched = True
        if touched:
            if mode == "disarmed":
                break
            high = max(high, z - ground)
    return high if touched else None


def check_rebound_below(run, args):
    # A touch-down that lifts the team again (issue 15 session 13: the tuned
    # pair hopped 10 cm when the descent reference stopped at the ground).
    r = touchdown_rebound(run["log"])
    if r is None:
        return (False, "never touched down in a landing or failsafe descent")
    run["figures"]["rebound_m"] = r
    limit = float(args["value"])
    return (r <= limit, f"rose {100 * r:.2f} cm after touch-down, at most {100 * limit:.1f} cm")


def check_never_armed(run, args):
    modes = set(run["log"]["mode"])
    return (modes == {"disarmed"}, f"modes seen: {sorted(modes)}")


def check_failure_bit(run, args):
    bit, start = int(args["bit"]), float(args["from"])
    rows = [f for t, f in zip(run["log"]["t"], run["log"]["failures"]) if t >= start]
    missing = [f for f in rows if not (f & bit)]
    return (bool(rows) and not missing,
            f"{len(missing)} of {len(rows)} rows from {start} s without failure bit {bit}")


def check_never_airborne(run, args):
    a = run["summary"]["airborne_time_s"]
    return (a == 0.0, f"airborne {a:.3f} s")


def check_landing_measured(run, args):
    # Not a criterion: the landing's outcome, for the table.
    run["figures"]["landed"] = on_ground_disarmed(run) and not run["summary"]["crashed"]
    return (True, "")


def check_measured_after(run, args):
    t0 = float(args["t"])
    log = run["log"]
    run["figures"]["left_flying"] = first_mode_at(log, "failsafe", t0) is not None
    return (True, "")


def check_no_crash_before(run, args):
    s = run["summary"]
    t = float(args["t"])
    ok = not (s["crashed"] and s["sim_time_s"] < t)
    return (ok, f"crashed: {s.get('crash_reason', '')} at {s['sim_time_s']:.2f} s, before {t} s")


def check_no_crash_up_to(run, args):
    # Evaluated per run: runs whose swept value is at most `value` must not crash.
    # With board=NAME (a board file's name without .toml) only that board's runs.
    if "board" in args and board_name(run["board"]) != args["board"]:
        return (True, "")
    v = float(run["sets"].get(args["key"], "nan"))
    if v <= float(args["value"]) + 1e-12:
        return check_no_crash(run, args)
    return (True, "")


def finite_number(v):
    return isinstance(v, (int, float)) and math.isfinite(v)


def check_final_error_below(run, args):
    # The flight's last |e| per axis (summary final_error_m: the world's true
    # CoM against the ground station's setpoint): back on the reference, not
    # merely still in the air. A crashed run's last error is taken at the
    # crash, so it never passes; a diverged one (NaN, written as null) neither.
    limit = float(args["value"])
    s = run["summary"]
    if s["crashed"]:
        return (False, f"crashed at {s['sim_time_s']:.2f} s: no final error to judge")
    e = s["final_error_m"]
    if len(e) != 3 or not all(finite_number(v) for v in e):
        return (False, f"final |e| not finite: {e}")
    e = [abs(v) for v in e]
    worst = max(range(3), key=lambda k: e[k])
    return (all(v <= limit for v in e),
            f"final |e| {'xyz'[worst]} {100 * e[worst]:.1f} cm, at most {100 * limit:.1f} cm")


def check_max_tilt_below(run, args):
    limit = float(args["value"])
    tilt = run["summary"]["max_tilt_rad"]
    if not finite_number(tilt):
        return (False, f"max tilt not finite: {tilt}")
    return (tilt <= limit, f"max tilt {tilt:.3f} rad, at most {limit:.3f} rad")


CHECKS = {
    "no_crash": check_no_crash,
    "completed": check_completed,
    "exit_status": check_exit_status,
    "failsafe_after": check_failsafe_after,
    "ends_disarmed_on_ground": check_ends_disarmed_on_ground,
    "never_armed": check_never_armed,
    "failure_bit": check_failure_bit,
    "never_airborne": check_never_airborne,
    "landing_measured": check_landing_measured,
    "measured_after": check_measured_after,
    "no_crash_up_to": check_no_crash_up_to,
    "no_crash_before": check_no_crash_before,
    "rebound_below": check_rebound_below,
    "final_error_below": check_final_error_below,
    "max_tilt_below": check_max_tilt_below,
}
# Checks whose value= is a limit: a finite number > 0, checked when the header is read.
LIMIT_CHECKS = {"final_error_below", "max_tilt_below"}
# Checks that only record: an entry needs at least one other.
RECORDING = {"landing_measured", "measured_after"}


# ---------------------------------------------------------------- entries


def sweep_values(h):
    """[(label, [(key, value), ...]), ...]: the sweep's points, or the one point."""
    if not h["sweep"]:
        return [("", [])]
    if len(h["sweep"]) > 1:
        raise BadInput(f"{h['file']}: one sweep per entry")
    key, _, values = h["sweep"][0].partition("=")
    return [(f"{key}={v}", [(key, v)]) for v in values.split(",")]


def baseline_sets(h):
    if not h["baseline"]:
        return None
    return [tuple(kv.split("=", 1)) for kv in h["baseline"][0].split(",")]


def cm(values):
    if not values:
        return "-"
    return "/".join(f"{100 * percentile(values, q):.1f}" for q in (50, 95, 100))


def summarise(runs):
    done = [r for r in runs if not r["summary"]["crashed"]]
    out = {"runs": len(runs), "crashed": len(runs) - len(done),
           "failed": sum(1 for r in runs if r["summary"].get("failed")),
           "crash_reasons": sorted({r["summary"].get("crash_reason", "") for r in runs
                                    if r["summary"]["crashed"]}),
           "crash_times_s": sorted(r["summary"]["sim_time_s"] for r in runs
                                   if r["summary"]["crashed"])}
    for k, axis in enumerate("xyz"):
        out[f"max_error_{axis}_cm"] = cm([r["summary"]["max_error_m"][k] for r in done])
        out[f"final_error_{axis}_cm"] = cm([r["summary"]["final_error_m"][k] for r in done])
    delays = [r["figures"]["failsafe_delay_s"] for r in runs if "failsafe_delay_s" in r["figures"]]
    if delays:
        out["failsafe_delay_s"] = (f"{percentile(delays, 50):.3f}/{max(delays):.3f} "
                                   f"(min {min(delays):.3f})")
    rebounds = [r["figures"]["rebound_m"] for r in runs if "rebound_m" in r["figures"]]
    if rebounds:
        out["rebound_cm"] = cm(rebounds)
    landed = [r["figures"]["landed"] for r in runs if "landed" in r["figures"]]
    if landed:
        out["landed"] = f"{sum(landed)} of {len(landed)}"
    left = [r["figures"]["left_flying"] for r in runs if "left_flying" in r["figures"]]
    if left:
        out["failsafe_runs"] = f"{sum(left)} of {len(left)}"
    out["max_tilt_rad"] = max(r["summary"]["max_tilt_rad"] for r in runs)
    out["wall_s"] = sum(r["wall_s"] for r in runs)
    return out


def run_lockstep_entry(h, pool, sim, out_dir):
    boards = [b.strip() for b in h["board"].split(",")]
    points = sweep_values(h)
    base = baseline_sets(h)
    jobs = {}
    for board in boards:
        for label, sets in points + ([("baseline", base)] if base else []):
            for seed in h["seed_list"]:
                d = os.path.join(out_dir, h["entry"], board_name(board),
                                 label.replace("sim.", "") or "run", f"seed-{seed}")
                jobs[pool.submit(fly, sim, board, h["file"], seed, sets, d)] = (board, label)
    groups = {}
    for fut in concurrent.futures.as_completed(jobs):
        board, label = jobs[fut]
        run = fut.result()
        run["board"] = board
        run["figures"] = {}
        run["failures"] = []
        if label != "baseline":
            for name, args in h["checks"]:
                if name in RECORDING:
                    CHECKS[name](run, args)
                    continue
                ok, note = CHECKS[name](run, args)
                if not ok:
                    run["failures"].append(f"{name}: {note}")
        # Completed runs keep only their summary (as scripts/campaign does).
        if not run["failures"] and not run["summary"]["crashed"]:
            path = os.path.join(run["dir"], "log.csv")
            if os.path.exists(path):
                os.remove(path)
        groups.setdefault((board, label), []).append(run)
    result = {"entry": h["entry"], "file": h["file"], "kind": "lockstep", "fault": h["fault"],
              "injected": h["injected"], "criterion": h["pass"], "groups": [], "passed": True,
              "failures": [],
              "lands": any(n in ("failsafe_after", "ends_disarmed_on_ground", "never_armed")
                           for n, _ in h["checks"])}
    for board in boards:
        for label, _ in points + ([("baseline", base)] if base else []):
            runs = sorted(groups[(board, label)], key=lambda r: r["seed"])
            g = {"board": board, "point": label, "summary": summarise(runs)}
            bad = [f"seed {r['seed']}: {'; '.join(r['failures'])} (replay: {r['command']})"
                   for r in runs if r["failures"]]
            g["failures"] = bad
            result["failures"] += bad
            result["groups"].append(g)
    result["passed"] = not result["failures"]
    return result


def outcome_text(result):
    """What happened, one cell of the table."""
    parts = []
    lands = result.get("lands", False)
    for g in result["groups"]:
        s = g["summary"]
        head = f"{g['point']}: " if g["point"] else ""
        if len(result["groups"]) > 1 and len({x["board"] for x in result["groups"]}) > 1:
            head = f"{os.path.basename(g['board'])} {head}"
        text = f"{head}{s['runs']} runs, {s['crashed']} crashed"
        if s["crashed"]:
            text += f" ({', '.join(s['crash_reasons'])}; at {s['crash_times_s'][0]:.1f}-" \
                    f"{s['crash_times_s'][-1]:.1f} s)"
        if s["failed"]:
            text += f", {s['failed']} failed (no flight)"
        if "failsafe_delay_s" in s:
            text += f"; failsafe after p50/max {s['failsafe_delay_s']} s"
        if "failsafe_runs" in s:
            text += f"; failsafe in {s['failsafe_runs']}"
        if "landed" in s:
            text += f"; landed and disarmed in {s['landed']}"
        if "rebound_cm" in s:
            text += f"; rise after touch-down p50/p95/max {s['rebound_cm']} cm"
        # A landing entry's error is the descent against the hover's
        # reference: no figure of tracking.
        if s["runs"] > s["crashed"] and s["failed"] < s["runs"] and not lands:
            text += (f"; max \\|e\\| x/y/z p50/p95/max cm {s['max_error_x_cm']}, "
                     f"{s['max_error_y_cm']}, {s['max_error_z_cm']}; final \\|e\\| "
                     f"{s['final_error_x_cm']}, {s['final_error_y_cm']}, {s['final_error_z_cm']}")
        if s["failed"] < s["runs"]:
            text += f"; max tilt {s['max_tilt_rad']:.2f} rad"
        parts.append(text)
    return "<br>".join(parts)


# ---------------------------------------------------------------- table


def verdict_of(r):
    """(table cell, fails the run): known failures are strict expected failures."""
    if r.get("skipped"):
        return "skipped: " + r["skipped"], False
    known = r.get("known_failure")
    if known:
        if r["passed"]:
            return (f"**pass, UNEXPECTED** (marked known failure: {known}; remove the "
                    "marker)"), True
        return f"**FAIL** (known: {known})", False
    return ("**pass**", False) if r["passed"] else ("**FAIL**", True)


def table(results):
    lines = ["| entry | fault | what was injected | what happened | criterion | result |",
             "|---|---|---|---|---|---|"]
    for r in results:
        verdict = verdict_of(r)[0].replace("|", "\\|")
        what = r.get("outcome") or outcome_text(r)
        cell = lambda s: s.replace("|", "\\|").replace("\\\\|", "\\|")
        lines.append(f"| `{r['entry']}` ([file]({os.path.relpath(os.path.join(ROOT, r['file']), os.path.join(ROOT, 'docs'))})) "
                     f"| {cell(r['fault'])} | {cell(r['injected'])} | {what} | "
                     f"{cell(r['criterion'])} | {verdict} |")
    return "\n".join(lines) + "\n"


def failures_text(results):
    out = []
    for r in results:
        for f in r.get("failures", [])[:5]:
            out.append(f"- `{r['entry']}`: {f}")
        if len(r.get("failures", [])) > 5:
            out.append(f"- `{r['entry']}`: ... {len(r['failures']) - 5} more")
    return "\n".join(out) + ("\n" if out else "")


DOC_HEAD = """# Fault-injection flight suite (issue 15)

Generated by `scripts/faults --table docs/faults.md` ({when}; {host}); do not
edit by hand. Every entry is a scenario in [tests/faults/](../tests/faults/)
whose header gives the fault, what is injected, the pass criterion and the
checks that assert it. Lockstep entries fly every seed of their header on the
release `rigidlift-sim` (at most 2 at once); live entries fly real processes
over loopback UDP, each run alone. Errors are the world's true CoM against the
ground station's reference, max |e| per axis from the first setpoint on, in
cm, p50/p95/max over the runs that did not crash. ctest: `fault_tests`
(lockstep) and `fault_live_tests` (live, RUN_SERIAL).

"""


def write_doc(path, results, notes):
    when = time.strftime("%Y-%m-%d", time.gmtime())
    host = f"{os.cpu_count()} CPUs"
    text = DOC_HEAD.format(when=when, host=host) + table(results)
    fails = failures_text(results)
    if fails:
        text += ("\n## Failed runs (first five of each entry)\n\nEach with the command "
                 "that replays it exactly.\n\n" + fails)
    if os.path.exists(FINDINGS):
        with open(FINDINGS) as f:
            text += "\n" + f.read()
    text += notes
    with open(path, "w") as f:
        f.write(text)


# ---------------------------------------------------------------- main


def entries(only):
    files = sorted(glob.glob(os.path.join(HERE, "*.toml")))
    hs = [parse_header(f) for f in files]
    if only:
        names = set(only.split(","))
        unknown = names - {h["entry"] for h in hs}
        if unknown:
            raise BadInput(f"--only: no entry {', '.join(sorted(unknown))}")
        hs = [h for h in hs if h["entry"] in names]
    return hs


def main(argv):
    ap = argparse.ArgumentParser(prog="faults", description=__doc__.split("\n")[0])
    ap.add_argument("--lockstep", action="store_true", help="the lockstep entries")
    ap.add_argument("--live", action="store_true", help="the live entries")
    ap.add_argument("--only", help="entry names, comma-separated")
    ap.add_argument("--out", default=os.path.join(ROOT, "build", "faults"))
    ap.add_argument("--table", help="write the Markdown page here (docs/faults.md)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--bin", default=DEFAULT_BIN, help="rigidlift-sim, -fw, -gcs (release)")
    ap.add_argument("--live-runs", type=int, default=3)
    ap.add_argument("--from-json", help="write --table from a run's faults.json, flying nothing")
    a = ap.parse_args(argv)
    if a.from_json:
        if not a.table:
            print("faults: --from-json needs --table", file=sys.stderr)
            return 2
        with open(a.from_json) as f:
            write_doc(a.table, json.load(f), "")
        return 0
    if not a.lockstep and not a.live:
        a.lockstep = a.live = True
    try:
        hs = entries(a.only)
        sim = os.path.join(a.bin, "rigidlift-sim")
        if shutil.which(sim) is None:
            raise BadInput(f"{sim}: not built (cmake --preset release && cmake --build "
                           "--preset release --target rigidlift-sim rigidlift-fw rigidlift-gcs "
                           "rigidlift-keygen)")
        if a.jobs < 1 or a.jobs > 2:
            raise BadInput("--jobs: 1 or 2 (the suite's CI budget is two cores)")
    except BadInput as e:
        print(f"faults: {e}", file=sys.stderr)
        return 2
    os.makedirs(a.out, exist_ok=True)
    results = []
    t_start = time.monotonic()
    try:
        if a.lockstep:
            with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as pool:
                for h in hs:
                    if "live" in h:
                        continue
                    t0 = time.monotonic()
                    r = run_lockstep_entry(h, pool, sim, a.out)
                    r["outcome"] = outcome_text(r)
                    if "known_failure" in h:
                        r["known_failure"] = h["known_failure"]
                    results.append(r)
                    print(f"faults: {h['entry']}: {verdict_of(r)[0].replace('**', '')} "
                          f"({time.monotonic() - t0:.0f} s)\n  {r['outcome']}", flush=True)
                    for f in r["failures"][:5]:
                        print(f"  {f}", flush=True)
        if a.live:
            sys.path.insert(0, HERE)
            import live_faults
            for h in hs:
                if "live" not in h:
                    continue
                t0 = time.monotonic()
                r = live_faults.run_entry(h, a.bin, a.out, a.live_runs)
                if "known_failure" in h:
                    r["known_failure"] = h["known_failure"]
                results.append(r)
                verdict = verdict_of(r)[0].replace("**", "")
                print(f"faults: {h['entry']}: {verdict} ({time.monotonic() - t0:.0f} s)\n"
                      f"  {r['outcome']}", flush=True)
                for f in r["failures"]:
                    print(f"  {f}", flush=True)
    except BadInput as e:
        print(f"faults: {e}", file=sys.stderr)
        return 2
    slim = json.loads(json.dumps(results, default=str))
    with open(os.path.join(a.out, "faults.json"), "w") as f:
        json.dump(slim, f, indent=1)
    if a.table:
        write_doc(a.table, results, "")
    failed = [r["entry"] for r in results if verdict_of(r)[1]]
    known = [r["entry"] for r in results if r.get("known_failure") and not r.get("skipped")
             and not r["passed"]]
    print(f"faults: {len(results)} entries, {len(failed)} failed"
          f"{': ' + ', '.join(failed) if failed else ''}, {len(known)} known failures"
          f"{': ' + ', '.join(known) if known else ''} ({time.monotonic() - t_start:.0f} s)")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
