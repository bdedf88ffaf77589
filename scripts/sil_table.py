"""Prints the figures of rigidlift-sim runs beside the paper's (Section 4), read from
each run's log.csv (the true state against the reference) and summary.json."""
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from csv_log import read_dicts  # noqa: E402

PAPER = {"paper-x": "5 cm (x, y, z, 'finally'); 13.2 cm y drift at take-off",
         "paper-y": "5 cm tracking"}


def figures(run):
    rows = read_dicts(run + "/log.csv", "sil_table")
    summary = json.load(open(run + "/summary.json"))
    after5 = [r for r in rows if float(r["t"]) >= 5.0]
    err = lambda r, k: abs(float(r[k]) - float(r[k + "d"]))
    peak = {k: max((err(r, k) for r in after5), default=float("nan")) for k in "xyz"}
    takeoff_y = max((abs(float(r["y"])) for r in rows if float(r["t"]) < 7.4), default=float("nan"))
    last = rows[-1]
    final = {k: err(last, k) for k in "xyz"}
    return summary, peak, final, takeoff_y


print(f"| run | board | crashed | max error from 5 s x / y / z [cm] | final x / y / z [cm] | take-off y drift [cm] | paper |")
print("|---|---|---|---|---|---|---|")
for run in sys.argv[1:]:
    s, peak, final, drift = figures(run)
    cm = lambda d: " / ".join(f"{100 * d[k]:.1f}" for k in "xyz")
    paper = PAPER.get(s["scenario"], "")
    print(f"| {run} | {s['board']} | {'yes: ' + s.get('crash_reason', '') if s['crashed'] else 'no'} | "
          f"{cm(peak)} | {cm(final)} | {100 * drift:.1f} | {paper} |")
print()
for run in sys.argv[1:]:
    print(f"plots: {run}/position.png {run}/attitude.png {run}/thrust.png")
