#!/usr/bin/python3
"""One Markdown table of a campaign: per board x scenario (x swept value), the
crash count with its 95 % Wilson interval, failed runs, and p50/p95/max of the
max |e| per axis (cm) over the completed runs.

    scripts/campaign_table.py DIR/campaign.json [--command "scripts/campaign ..."]
"""
import argparse
import json
import os


def stem(path):
    return os.path.splitext(os.path.basename(path))[0]


def cm(q):
    if q["max"] is None:
        return "-"
    return "/".join(f"{100 * q[p]:.1f}" for p in ("p50", "p95", "max"))


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("campaign_json")
    p.add_argument("--command", help="the command that gave it, printed under the table")
    a = p.parse_args()
    with open(a.campaign_json) as f:
        c = json.load(f)
    swept = list(c.get("sweep", {}))
    head = ["board", "scenario"] + swept + ["runs", "crashed (95 % CI)", "failed",
                                           "max x cm p50/p95/max", "max y", "max z"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for g in c["groups"]:
        lo, hi = g["crash_rate_ci95"]
        m = g["metrics"]
        cells = [stem(g["board"]), stem(g["scenario"])] + [str(g[k]) for k in swept] + [
            str(g["runs"]), f"{g['crashed']} ({100 * lo:.1f}-{100 * hi:.1f} %)", str(g["failed"]),
            cm(m["max_error_x_m"]), cm(m["max_error_y_m"]), cm(m["max_error_z_m"])]
        print("| " + " | ".join(cells) + " |")
    if a.command:
        print(f"\n`{a.command}`")


if __name__ == "__main__":
    main()
