#!/usr/bin/python3
"""The cross build's lockstep flight against an x86-64 build's (issue 14).

Flies BOARD's SCENARIO with SEED twice, with the x86-64 rigidlift-sim
(--reference-sim) and with the cross build's (--sim, under --emulator), and
compares the two log.csv: the same header, the same rows, the same mode column,
and every numeric column within TOLERANCE of the reference's.

Why a tolerance and not byte-identity: both builds use -ffp-contract=off, so
the project's own arithmetic rounds the same on both, but not all of it is the
project's:
  - libm's sin, cos, exp, atan2... are glibc's per-architecture code (x86-64
    picks FMA variants at run time on FMA-capable CPUs, aarch64's is compiled
    with contraction), within an ulp or so of each other but not always the
    same ulp;
  - Eigen's NEON kernels use fused multiply-add intrinsics (vfmaq_f64), which
    -ffp-contract does not touch.
The team's closed loop damps such a last-ulp difference. Measured (aarch64
under qemu against the aero build, qdrone-pair): paper-y seeds 1-3 and paper-x
differ in 2-3 rows of 2500-3000, by one unit of log.csv's 7th significant digit
(%.7g: the integrator ix, 1e-8 on 0.025) and in the torque columns where the
true value is zero and both builds print cancellation residue (1e-17 N m
against 6e-18 N m); hover-long (124 s) in 635 rows of 12400, where values
crossing zero (ix near 1e-6) differ by up to 4e-11: an error on the scale of
the terms that sum into them, not of the value itself. Hence the tolerance of
a column is absolute: 1e-12 plus 1e-6 of the largest magnitude the reference
reaches in that column (one unit of the 7th digit at the column's scale: 1e-7 m
on a 0.1 m excursion, 1e-6 N on a 1 N force). The floor is far below anything
physical yet above the residue of sums of terms of order 1 (a few times
2.2e-16). A real divergence (another gain, a tick shifted, a mode changed at
another time) is orders of magnitude larger.

  sim_log_compare.py --reference-sim X86_SIM --sim CROSS_SIM [--emulator "qemu-aarch64 -L DIR"]
                     --board B --scenario S --seed N --out DIR
  sim_log_compare.py --compare REFERENCE_LOG LOG
Exit 0 when the logs agree, 1 when not, 77 when the reference sim is missing.
"""

import argparse
import filecmp
import os
import shlex
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
from csv_log import CsvError, read_rows  # noqa: E402

ABS_TOL = 1e-12
SCALE_TOL = 1e-6  # of the column's largest magnitude in the reference


def fly(command, out):
    os.makedirs(out, exist_ok=True)
    start = time.monotonic()
    run = subprocess.run(command + ["--out", out], stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE, text=True)
    elapsed = time.monotonic() - start
    if run.returncode != 0:
        sys.exit("sim_log_compare: %s exited %d: %s" % (" ".join(command), run.returncode,
                                                        run.stderr[-2000:]))
    return os.path.join(out, "log.csv"), elapsed


def read(path):
    try:
        return read_rows(path, "sim_log_compare")
    except CsvError as e:
        sys.exit("sim_log_compare: %s" % e)


def compare(reference_path, path, abs_tol, scale_tol):
    if filecmp.cmp(reference_path, path, shallow=False):
        print("sim_log_compare: %s and %s are byte-identical" % (reference_path, path))
        return True
    head_a, rows_a = read(reference_path)
    head_b, rows_b = read(path)
    ok = True
    if head_a != head_b:
        print("sim_log_compare: the headers differ:\n  %s\n  %s" % (head_a, head_b))
        return False
    if len(rows_a) != len(rows_b):
        print("sim_log_compare: %d rows against %d" % (len(rows_a), len(rows_b)))
        ok = False
    scale = [0.0] * len(head_a)  # the reference's largest magnitude per column
    for a in rows_a:
        for c, x in enumerate(a):
            try:
                scale[c] = max(scale[c], abs(float(x)))
            except ValueError:
                pass
    worst = {}  # column -> (abs difference, row, reference, value)
    differing_rows = 0
    for r, (a, b) in enumerate(zip(rows_a, rows_b)):
        if a != b:
            differing_rows += 1
        for c, (x, y) in enumerate(zip(a, b)):
            if x == y:
                continue
            try:
                fx, fy = float(x), float(y)
            except ValueError:
                print("sim_log_compare: row %d column %s: %r against %r" % (r + 2, head_a[c], x, y))
                ok = False
                continue
            d = abs(fx - fy)
            if d > abs_tol + scale_tol * scale[c]:
                ok = False
            if head_a[c] not in worst or d > worst[head_a[c]][0]:
                worst[head_a[c]] = (d, r + 2, x, y)
    print("sim_log_compare: %d of %d rows differ; max abs difference per differing column "
          "(tolerance %g + %g of the column's largest magnitude):"
          % (differing_rows, len(rows_a), abs_tol, scale_tol))
    for name in head_a:
        if name in worst:
            d, line, x, y = worst[name]
            c = head_a.index(name)
            print("  %-10s %.3g (line %d: %s against %s; allowed %.3g)"
                  % (name, d, line, x, y, abs_tol + scale_tol * scale[c]))
    print("sim_log_compare: %s" % ("within the tolerance" if ok else "OUTSIDE the tolerance"))
    return ok


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--reference-sim")
    p.add_argument("--sim")
    p.add_argument("--emulator", default="")
    p.add_argument("--board")
    p.add_argument("--scenario")
    p.add_argument("--seed", default="1")
    p.add_argument("--out")
    p.add_argument("--compare", nargs=2, metavar=("REFERENCE_LOG", "LOG"))
    p.add_argument("--abs-tol", type=float, default=ABS_TOL)
    p.add_argument("--scale-tol", type=float, default=SCALE_TOL)
    a = p.parse_args()
    if a.compare:
        return 0 if compare(a.compare[0], a.compare[1], a.abs_tol, a.scale_tol) else 1
    if not os.access(a.reference_sim, os.X_OK):
        print("sim_log_compare: no reference %s (build the aero preset's rigidlift-sim): skipped"
              % a.reference_sim)
        return 77
    flight = ["--board", a.board, "--scenario", a.scenario, "--seed", a.seed]
    ref_log, ref_s = fly([a.reference_sim] + flight, os.path.join(a.out, "x86_64"))
    log, s = fly(shlex.split(a.emulator) + [a.sim] + flight, os.path.join(a.out, "cross"))
    print("sim_log_compare: %s %s seed %s: reference %.1f s, cross build %.1f s"
          % (a.board, a.scenario, a.seed, ref_s, s))
    return 0 if compare(ref_log, log, a.abs_tol, a.scale_tol) else 1


if __name__ == "__main__":
    sys.exit(main())
