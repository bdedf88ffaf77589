#!/usr/bin/python3
"""scripts/campaign --sshloginfile over GNU parallel and a real OpenSSH server
(tests/flash/loopback_sshd.py: Debian's sshd on a free loopback port, throw-away
keys): a campaign of the release rigidlift-sim split between ":" (this
machine) and the ssh login gives the same campaign.csv and campaign.json, byte
for byte, as the same campaign run locally only, and both hosts ran jobs.

The "remote" is this machine, so it sees the same paths, as the campaign asks
of its hosts; GNU parallel runs the remote jobs in the remote's home directory,
which is why scripts/campaign gives every path absolute.

    test_campaign_ssh.py [--sim PATH/rigidlift-sim] [unittest options]
"""
import csv
import os
import shlex
import shutil
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
CAMPAIGN = os.path.join(ROOT, "scripts", "campaign")
SIM = os.path.join(ROOT, "build", "release", "bin", "rigidlift-sim")
sys.path.insert(0, HERE)
from loopback_sshd import LoopbackSshd  # noqa: E402


def read(path):
    with open(path, "rb") as f:
        return f.read()


class CampaignOverSsh(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="rigidlift-campaign-ssh-")
        cls.addClassCleanup(shutil.rmtree, cls.tmp, ignore_errors=True)
        cls.sshd = LoopbackSshd(cls.tmp)
        cls.addClassCleanup(cls.sshd.stop)

    def campaign(self, out, *extra):
        # Two scenarios x 4 seeds of the real sim: about 0.2 s a flight.
        cmd = [CAMPAIGN, "--sim", SIM, "--board", os.path.join(ROOT, "board", "qdrone-pair.toml"),
               "--scenario", ",".join(os.path.join(ROOT, "board", "scenarios", s)
                                      for s in ("paper-y.toml", "hover.toml")),
               "--seeds", "1-4", "--out", out] + list(extra)
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        return r

    def test_a_campaign_split_over_ssh_gives_the_local_campaign_csv(self):
        local = os.path.join(self.tmp, "local")
        self.campaign(local, "--jobs", "2")
        logins = os.path.join(self.tmp, "sshloginfile")
        remote = shlex.join(self.sshd.ssh_command()) + " " + self.sshd.dest
        with open(logins, "w") as f:
            # One slot here, two on the ssh host: both get jobs from the start.
            f.write(f"1/:\n2/{remote}\n")
        split = os.path.join(self.tmp, "split")
        self.campaign(split, "--sshloginfile", logins)

        with open(os.path.join(split, "joblog")) as f:
            hosts = [row["Host"] for row in csv.DictReader(f, delimiter="\t")]
        self.assertEqual(len(hosts), 8)
        self.assertIn(":", hosts)
        self.assertIn(remote, hosts)
        for name in ("campaign.csv", "campaign.json"):
            self.assertEqual(read(os.path.join(split, name)), read(os.path.join(local, name)), name)
        with open(os.path.join(local, "campaign.csv")) as f:
            rows = list(csv.DictReader(f))
        self.assertEqual(len(rows), 8)
        self.assertTrue(all(r["completed"] == "1" for r in rows))
        # The remote jobs wrote their runs where the local ones did.
        for scenario in ("paper-y", "hover"):
            for seed in range(1, 5):
                self.assertTrue(os.path.exists(os.path.join(
                    split, "runs", "qdrone-pair", scenario, f"seed-{seed}", "summary.json")))


if __name__ == "__main__":
    if "--sim" in sys.argv:
        i = sys.argv.index("--sim")
        SIM = os.path.abspath(sys.argv[i + 1])
        del sys.argv[i:i + 2]
    unittest.main()
