#!/usr/bin/python3
"""scripts/campaign's own logic, on a fake rigidlift-sim (fake_sim): the Wilson
interval against textbook values, percentiles, seed ranges, a byte-identical
campaign.csv for the same arguments, crashes and failures counted apart and
kept with a replay line, and the exit statuses."""
import csv
import importlib.machinery
import importlib.util
import io
import json
import os
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
CAMPAIGN = os.path.join(ROOT, "scripts", "campaign")
FAKE = os.path.join(HERE, "fake_sim")
BOARD = os.path.join(ROOT, "board", "qdrone-pair.toml")
SCENARIOS = ",".join(os.path.join(ROOT, "board", "scenarios", s) for s in ("paper-y.toml",
                                                                             "hover.toml"))


def load_campaign():
    loader = importlib.machinery.SourceFileLoader("campaign", CAMPAIGN)
    spec = importlib.util.spec_from_loader("campaign", loader)
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    return module


campaign = load_campaign()


def read(path):
    with open(path) as f:
        return f.read()


def run(*args, out):
    return subprocess.run([CAMPAIGN, "--sim", FAKE, "--board", BOARD, "--scenario", SCENARIOS,
                           "--out", out] + list(args), capture_output=True, text=True)


class Statistics(unittest.TestCase):
    def test_wilson_textbook_values(self):
        lo, hi = campaign.wilson(0, 500)
        self.assertEqual(lo, 0.0)
        self.assertAlmostEqual(hi, 0.0076, places=4)  # the "rule of three" gives 0.006
        lo, hi = campaign.wilson(5, 100)
        self.assertAlmostEqual(lo, 0.0215, places=4)
        self.assertAlmostEqual(hi, 0.1118, places=4)
        lo, hi = campaign.wilson(100, 100)
        self.assertAlmostEqual(lo, 0.9630, places=4)
        self.assertEqual(hi, 1.0)
        self.assertEqual(campaign.wilson(0, 0), (0.0, 1.0))

    def test_percentiles_interpolate_between_ranks(self):
        v = [4.0, 1.0, 3.0, 2.0, 5.0]
        self.assertEqual(campaign.percentile(v, 50), 3.0)
        self.assertAlmostEqual(campaign.percentile(v, 95), 4.8)
        self.assertEqual(campaign.percentile(v, 100), 5.0)
        self.assertIsNone(campaign.percentile([], 50))
        try:
            import numpy
            self.assertAlmostEqual(campaign.percentile(v, 95), numpy.percentile(v, 95))
        except ImportError:
            pass

    def test_seed_ranges(self):
        self.assertEqual(campaign.parse_seeds("3-5"), [3, 4, 5])
        self.assertEqual(campaign.parse_seeds("7,1-2,2"), [1, 2, 7])
        for bad in ("5-3", "a-b", "1-", "-2", ""):
            with self.assertRaises(ValueError):
                campaign.parse_seeds(bad)


class Tool(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.dir = self.tmp.name

    def tearDown(self):
        self.tmp.cleanup()

    def test_same_arguments_same_csv_and_crashes_counted_and_kept(self):
        args = ["--seeds", "1-4,8,13", "--set", "sim.mass_error=0.04",
                "--sweep", "sim.follower_latency=0,0.05"]
        a = run(*args, out=os.path.join(self.dir, "a"))
        b = run(*args, "--jobs", "1", out=os.path.join(self.dir, "b"))
        self.assertEqual(a.returncode, 1, a.stderr)
        self.assertEqual(b.returncode, 1, b.stderr)
        csv_a = read(os.path.join(self.dir, "a", "campaign.csv"))
        self.assertEqual(csv_a, read(os.path.join(self.dir, "b", "campaign.csv")))

        rows = list(csv.DictReader(io.StringIO(csv_a)))
        self.assertEqual(len(rows), 2 * 2 * 6)  # scenarios x swept values x seeds
        self.assertEqual([r["seed"] for r in rows[:6]], ["1", "2", "3", "4", "8", "13"])
        self.assertEqual(rows[0]["sim.mass_error"], "0.04")
        self.assertEqual([r["sim.follower_latency"] for r in rows[5:7]], ["0", "0.05"])
        self.assertTrue(rows[0]["scenario"].endswith("paper-y.toml"))
        self.assertTrue(rows[-1]["scenario"].endswith("hover.toml"))

        # Latency 0: seeds 3 and 13 crash, seed 8 fails; latency 0.05: all crash.
        s = json.loads(read(os.path.join(self.dir, "a", "campaign.json")))
        self.assertEqual(s["all"]["runs"], 24)
        self.assertEqual(s["all"]["crashed"], 2 * (2 + 6))
        self.assertEqual(s["all"]["failed"], 2)
        self.assertEqual(s["all"]["completed"], 2 * 3)
        g = [x for x in s["groups"] if x["sim.follower_latency"] == "0"]
        self.assertEqual([x["crashed"] for x in g], [2, 2])
        self.assertEqual(g[0]["crash_rate_ci95"], list(campaign.wilson(2, 6)))
        # max |e_z| = 0.0005 seed over the completed seeds 1, 2 and 4.
        self.assertAlmostEqual(g[0]["metrics"]["max_error_z_m"]["max"], 0.002)
        self.assertAlmostEqual(g[0]["metrics"]["max_error_z_m"]["p50"], 0.001)
        crashed = [r for r in rows if r["crashed"] == "1"]
        self.assertEqual(crashed[0]["crash_reason"], "flipped")
        self.assertEqual(crashed[0]["crash_time_s"], "2.5")
        failed = [r for r in rows if r["failed"] == "1"]
        self.assertEqual([r["seed"] for r in failed], ["8", "8"])
        self.assertEqual(failed[0]["completed"], "0")
        self.assertEqual(failed[0]["crashed"], "0")
        self.assertIn("never took off", failed[0]["failed_reason"])

        # Crashed and failed runs keep their log; completed ones only the summary.
        runs = os.path.join(self.dir, "a", "runs", "qdrone-pair", "paper-y")
        self.assertTrue(os.path.exists(os.path.join(runs, "follower_latency=0", "seed-3",
                                                    "log.csv")))
        self.assertTrue(os.path.exists(os.path.join(runs, "follower_latency=0", "seed-8",
                                                    "log.csv")))
        done = os.path.join(runs, "follower_latency=0", "seed-1")
        self.assertEqual(os.listdir(done), ["summary.json"])
        # One replay line a crashed or failed run, then the summary line.
        replay = [line for line in a.stdout.splitlines() if "replay:" in line]
        self.assertEqual(len(replay), 2 * 8 + 2)
        self.assertIn("--seed 3 --out", replay[0])
        self.assertIn("--set sim.mass_error=0.04 --set sim.follower_latency=0", replay[0])
        last = a.stdout.splitlines()[-1]
        self.assertTrue(last.startswith("campaign: 24 runs, 16 crashed, 2 failed; max |e| "), last)
        for png in ("max_error.png", "sweep.png"):
            self.assertTrue(os.path.getsize(os.path.join(self.dir, "a", png)) > 0)

    def test_exit_zero_without_crash_or_failure(self):
        r = run("--seeds", "4-6", out=os.path.join(self.dir, "ok"))
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("campaign: 6 runs, 0 crashed, 0 failed;", r.stdout)

    def test_bad_arguments_exit_two(self):
        for args in (["--seeds", "5-1"], ["--seeds", "1-2", "--set", "mass_error=1"],
                     ["--seeds", "1-2", "--set", "sim.bogus=1"],
                     ["--seeds", "1-2", "--sweep", "sim.x=1", "--set", "sim.x=2"],
                     ["--seeds", "1-2", "--jobs", "many"], ["--seeds", "1-2", "--sim", "/nope"]):
            r = run(*args, out=os.path.join(self.dir, "bad"))
            self.assertEqual(r.returncode, 2, (args, r.stdout, r.stderr))
            self.assertTrue(r.stderr, args)
        self.assertFalse(os.path.exists(os.path.join(self.dir, "bad", "campaign.csv")))


if __name__ == "__main__":
    unittest.main(verbosity=2)
