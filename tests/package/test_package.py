#!/usr/bin/python3
"""The board's Debian packages, for real (issue 14, docs/service.md).

    test_package.py --deb-dir build/aero

reads the two packages scripts/package built there (rigidlift_V_ARCH.deb and
rigidlift-tests_V_ARCH.deb) and checks them as dpkg, lintian and systemd see
them: lintian gives no error; the package holds the contract's files and no
per-vehicle one; its only conffile is the example (an upgrade over an edited one
without a prompt: tests/flash); installed into a temporary root with dpkg --root it
creates the service user and enables the unit there (and nowhere else); the
unit passes `systemd-analyze verify`; the pre-start check refuses each broken
provisioning with a line that names the file and why, and applies the team
file's CAN bitrate and restart-ms; the installed unit tests pass from the
temporary root, reading their data from its /usr/share/rigidlift/tests.

Stand-ins, because this machine cannot run the real thing: `ip` (this kernel
has no CAN support, so no CAN interface can exist) is a script that records its
arguments and answers `ip link show` for the interfaces it is told exist.
"""
import argparse
import glob
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

DEB_DIR = None
SOURCE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def run(cmd, **kw):
    kw.setdefault("stdout", subprocess.PIPE)
    kw.setdefault("stderr", subprocess.PIPE)
    kw.setdefault("text", True)
    kw.setdefault("stdin", subprocess.DEVNULL)
    return subprocess.run(cmd, **kw)


def debs():
    main = glob.glob(os.path.join(DEB_DIR, "rigidlift_*.deb"))
    tests = glob.glob(os.path.join(DEB_DIR, "rigidlift-tests_*.deb"))
    if len(main) != 1 or len(tests) != 1:
        raise RuntimeError(f"{DEB_DIR}: expected one rigidlift_*.deb and one rigidlift-tests_*.deb "
                           f"(run scripts/package --target aero), found {main + tests}")
    return main[0], tests[0]


def contents(deb):
    out = run(["dpkg-deb", "--fsys-tarfile", deb], stdout=subprocess.PIPE, text=False)
    listing = run(["tar", "-t"], input=out.stdout, text=False, stdin=None)
    return {p.decode().lstrip(".") for p in listing.stdout.split()}


def control_field(deb, field):
    return run(["dpkg-deb", "-f", deb, field]).stdout.strip()


class Root:
    """An empty dpkg root in a temporary directory, with both packages installed."""

    def __init__(self):
        self.dir = tempfile.mkdtemp(prefix="rigidlift-root-")
        for d in ("var/lib/dpkg/info", "var/lib/dpkg/updates"):
            os.makedirs(os.path.join(self.dir, d))
        open(os.path.join(self.dir, "var/lib/dpkg/status"), "w").close()

    def path(self, p):
        return os.path.join(self.dir, p.lstrip("/"))

    def dpkg(self, *args):
        # --force-depends: the root holds no libc; --force-script-chrootless:
        # the maintainer scripts run here with DPKG_ROOT set, as in a bootstrap.
        return run(["dpkg", f"--root={self.dir}", "--force-depends", "--force-script-chrootless",
                    *args])

    def close(self):
        shutil.rmtree(self.dir, ignore_errors=True)


class PackageContents(unittest.TestCase):
    def test_lintian_reports_no_error(self):
        main, tests = debs()
        r = run(["lintian", "--tag-display-limit", "0", main, tests])
        lines = [l for l in (r.stdout + r.stderr).splitlines() if l[:2] in ("E:", "W:")]
        errors = [l for l in lines if l.startswith("E:")]
        for l in lines:
            print("  lintian:", l)
        self.assertEqual(errors, [], "lintian errors")
        # The warnings docs/service.md lists as accepted, and no other kind.
        accepted = {"no-manual-page"}
        kinds = {l.split()[2] for l in lines if l.startswith("W:")}
        self.assertEqual(kinds - accepted, set(), "lintian warnings docs/service.md does not explain")

    def test_the_firmware_package_holds_the_contract_files_and_no_vehicle_file(self):
        main, _ = debs()
        files = contents(main)
        for p in ("/usr/bin/rigidlift-fw", "/usr/bin/rigidlift-inspect", "/usr/bin/rigidlift-gcs",
                  "/usr/bin/rigidlift-keygen", "/usr/share/rigidlift/board/qdrone-pair.toml",
                  "/usr/share/rigidlift/board/scenarios/paper-y.toml",
                  "/lib/systemd/system/rigidlift.service", "/usr/lib/rigidlift/rigidlift-prestart",
                  "/usr/lib/sysusers.d/rigidlift.conf", "/etc/rigidlift/rigidlift.conf.example",
                  "/usr/share/doc/rigidlift/copyright"):
            self.assertIn(p, files)
        # Every shipped team file, no more, no fewer.
        shipped = {"/usr/share/rigidlift/board/" + os.path.relpath(f, os.path.join(SOURCE, "board"))
                   for f in glob.glob(os.path.join(SOURCE, "board", "**", "*.toml"), recursive=True)}
        self.assertEqual({f for f in files if f.startswith("/usr/share/rigidlift/board/")
                          and f.endswith(".toml")}, shipped)
        in_etc = {f for f in files if f.startswith("/etc/") and not f.endswith("/")}
        self.assertEqual(in_etc, {"/etc/rigidlift/rigidlift.conf.example"},
                         "per-vehicle files are scripts/flash's, never the package's")
        self.assertFalse([f for f in files if f.endswith(".key")], "the package holds no secret")

    def test_the_only_conffile_is_the_example(self):
        main, tests = debs()
        with tempfile.TemporaryDirectory() as d:
            run(["dpkg-deb", "-e", main, d])
            with open(os.path.join(d, "conffiles")) as f:
                self.assertEqual(f.read().split(), ["/etc/rigidlift/rigidlift.conf.example"])
            run(["dpkg-deb", "-e", tests, d + "/t"])
            self.assertFalse(os.path.exists(d + "/t/conffiles"))

    def test_architecture_and_version_name_the_files(self):
        main, tests = debs()
        for deb, name in ((main, "rigidlift"), (tests, "rigidlift-tests")):
            arch = control_field(deb, "Architecture")
            version = control_field(deb, "Version")
            self.assertIn(arch, ("amd64", "arm64"))
            self.assertEqual(os.path.basename(deb), f"{name}_{version}_{arch}.deb")
        self.assertIn(f"rigidlift (= {control_field(main, 'Version')})",
                      control_field(tests, "Depends"))
        # The team key's randomness and hashes (firmware/config/team_key).
        self.assertIn("libsodium23", control_field(main, "Depends"))
        # The aarch64 build is checked on its binary, not on the build machine's.
        expected = {"amd64": "x86-64", "arm64": "ARM aarch64"}[control_field(main, "Architecture")]
        with tempfile.TemporaryDirectory() as d:
            run(["dpkg-deb", "-x", main, d])
            self.assertIn(expected, run(["file", "-b", d + "/usr/bin/rigidlift-fw"]).stdout)


class InRoot(unittest.TestCase):
    """A class of tests on packages installed into one temporary root."""
    with_tests_package = True

    @classmethod
    def setUpClass(cls):
        cls.root = Root()
        main, tests = debs()
        r = cls.root.dpkg("-i", main, *([tests] if cls.with_tests_package else []))
        if r.returncode != 0:
            raise RuntimeError("dpkg -i failed:\n" + r.stdout + r.stderr)
        cls.native = control_field(main, "Architecture") == run(
            ["dpkg", "--print-architecture"]).stdout.strip()

    @classmethod
    def tearDownClass(cls):
        cls.root.close()


class InstalledIntoATemporaryRoot(InRoot):

    def test_postinst_made_the_service_user_and_enabled_the_unit_in_the_root_only(self):
        with open(self.root.path("/etc/passwd")) as f:
            users = [l.split(":") for l in f]
        me = [u for u in users if u[0] == "rigidlift"]
        self.assertEqual(len(me), 1)
        self.assertTrue(me[0][6].strip().endswith("nologin"))
        with open("/etc/passwd") as f:
            self.assertNotIn("rigidlift:", f.read(), "dpkg --root must not touch this machine")
        link = self.root.path("/etc/systemd/system/multi-user.target.wants/rigidlift.service")
        self.assertEqual(os.readlink(link), "/lib/systemd/system/rigidlift.service")

    def test_the_unit_verifies(self):
        # systemd-analyze resolves the unit's dependencies inside the root:
        # give it this machine's own units beside ours.
        # (copies, not links: verify follows a link out of the root and complains.)
        run(["cp", "-an", "/lib/systemd/system/.", self.root.path("/lib/systemd/system/")])
        r = run(["systemd-analyze", "verify", f"--root={self.root.dir}", "rigidlift.service"])
        self.assertEqual((r.returncode, r.stdout + r.stderr), (0, ""))
        # The check can fail: without the firmware's binary the same unit does not verify.
        fw = self.root.path("/usr/bin/rigidlift-fw")
        os.rename(fw, fw + ".away")
        try:
            r = run(["systemd-analyze", "verify", f"--root={self.root.dir}", "rigidlift.service"])
            self.assertIn("rigidlift-fw is not executable", r.stderr)
        finally:
            os.rename(fw + ".away", fw)

    def test_the_unit_runs_the_provisioned_vehicle_with_the_watchdog(self):
        with open(self.root.path("/lib/systemd/system/rigidlift.service")) as f:
            unit = f.read()
        for line in ("Type=notify", "Restart=on-failure", "LimitRTPRIO=99",
                     "LimitMEMLOCK=infinity", "ExecStartPre=+/usr/lib/rigidlift/rigidlift-prestart",
                     "User=rigidlift", "StandardOutput=journal"):
            self.assertIn("\n" + line + "\n", unit)
        self.assertRegex(unit, r"\nWatchdogSec=\d")
        self.assertRegex(unit, r"\nStartLimitBurst=\d")
        self.assertIn("--board /etc/rigidlift/team.toml --vehicle-file /etc/rigidlift/vehicle", unit)

    def test_etc_rigidlift_lets_the_service_save_its_parameters_but_not_replace_roots_files(self):
        # The console's `save` writes team.params.toml there as the service's
        # user; the vehicle id and the team file stay root's (the sticky bit).
        with open(self.root.path("/etc/group")) as f:
            gid = int([l.split(":") for l in f if l.startswith("rigidlift:")][0][2])
        st = os.stat(self.root.path("/etc/rigidlift"))
        self.assertEqual((st.st_uid, st.st_gid, st.st_mode & 0o7777), (0, gid, 0o1775))

    def test_an_upgrade_keeps_a_disabled_unit_disabled(self):
        link = self.root.path("/etc/systemd/system/multi-user.target.wants/rigidlift.service")
        target = os.readlink(link)
        # `systemctl disable` (no systemd as PID 1 here, and systemctl's
        # disable is a file operation anyway): the [Install] symlink goes.
        # (deb-systemd-helper's own state also remembers that the link was
        # made once, so its `enable` alone would not re-create it either; a
        # plain `systemctl enable` in postinst would, and fails this test.)
        os.remove(link)
        try:
            main, tests = debs()
            r = self.root.dpkg("-i", main, tests)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            self.assertFalse(os.path.lexists(link), "the upgrade enabled a disabled unit")
        finally:
            if not os.path.lexists(link):
                os.symlink(target, link)

    def test_the_installed_unit_tests_pass_from_the_root(self):
        if not self.native:
            self.skipTest("a cross-built package's tests run under qemu: scripts/test-target aarch64")
        r = run([self.root.path("/usr/libexec/rigidlift-tests/run-tests")])
        print(r.stdout[-2000:])
        self.assertEqual(r.returncode, 0, r.stdout[-4000:] + r.stderr[-2000:])
        self.assertIn("100% tests passed", r.stdout)


class PreStartCheck(InRoot):
    """firmware/service/rigidlift-prestart, installed, against provisioned files."""
    with_tests_package = False

    def setUp(self):
        if not self.native:
            self.skipTest("the pre-start check runs the package's own rigidlift-inspect")
        self.work = tempfile.mkdtemp(prefix="rigidlift-prestart-")
        self.etc = os.path.join(self.work, "etc")
        os.makedirs(self.etc)
        self.state = os.path.join(self.work, "state")
        os.makedirs(self.state)
        self.stub = os.path.join(self.work, "bin")
        os.makedirs(self.stub)
        self.ip_log = os.path.join(self.work, "ip.log")
        # Stand-in for ip(8): no CAN interface can exist on this kernel.
        with open(os.path.join(self.stub, "ip"), "w") as f:
            f.write(f"""#!/bin/sh
echo "$*" >> {self.ip_log}
if [ "$1 $2" = "link show" ]; then
    case " $* " in *" $IP_EXISTING "*) exit 0 ;; esac
    echo "Device \\"$4\\" does not exist." >&2; exit 1
fi
exit 0
""")
        os.chmod(os.path.join(self.stub, "ip"), 0o755)

    def tearDown(self):
        if hasattr(self, "work"):
            shutil.rmtree(self.work, ignore_errors=True)

    def team(self, extra="", key="made"):
        """The shipped team file with network.key_file = ETC/team.key; `key`:
        "made" (the package's rigidlift-keygen writes it, mode 0600), or None."""
        with open(os.path.join(SOURCE, "board", "qdrone-pair.toml")) as f:
            text = f.read()
        self.key = os.path.join(self.etc, "team.key")
        at = text.index("\n", text.index("[network]")) + 1
        text = text[:at] + f'key_file = "{self.key}"\n' + text[at:]
        with open(os.path.join(self.etc, "team.toml"), "w") as f:
            f.write(text + extra)
        if key == "made" and not os.path.exists(self.key):
            r = run([self.root.path("/usr/bin/rigidlift-keygen"), self.key])
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)

    def vehicle(self, text):
        with open(os.path.join(self.etc, "vehicle"), "w") as f:
            f.write(text)

    def prestart(self, existing="can0"):
        env = {"PATH": f"{self.stub}:{self.root.path('/usr/bin')}:/usr/bin:/bin",
               "RIGIDLIFT_CONFIG_DIR": self.etc, "RIGIDLIFT_STATE_DIR": self.state,
               "IP_EXISTING": existing}
        return run([self.root.path("/usr/lib/rigidlift/rigidlift-prestart")], env=env)

    def ip_calls(self):
        if not os.path.exists(self.ip_log):
            return []
        with open(self.ip_log) as f:
            return f.read().splitlines()

    def assertRefused(self, r, *words):
        self.assertEqual(r.returncode, 1, r.stdout + r.stderr)
        line = r.stderr.strip()
        self.assertEqual(len(line.splitlines()), 1, "one journal line: " + line)
        self.assertTrue(line.startswith("rigidlift: not starting: "), line)
        for w in words:
            self.assertIn(w, line)
        self.assertEqual([c for c in self.ip_calls() if "set" in c], [], "nothing configured")

    def test_a_missing_vehicle_id_is_refused(self):
        self.team()
        self.assertRefused(self.prestart(), os.path.join(self.etc, "vehicle"), "missing")

    def test_a_missing_team_file_is_refused(self):
        self.vehicle("1\n")
        self.assertRefused(self.prestart(), os.path.join(self.etc, "team.toml"), "missing")

    def test_a_vehicle_id_that_is_not_a_number_is_refused(self):
        self.team()
        self.vehicle("leader\n")
        self.assertRefused(self.prestart(), "vehicle", "one integer")

    def test_a_vehicle_id_not_in_the_team_is_refused(self):
        self.team()
        self.vehicle("9\n")
        self.assertRefused(self.prestart(), "no vehicle with id 9")

    def test_an_invalid_team_file_is_refused_naming_the_key(self):
        self.team("\n[esc]\nbitrate = 300000\n")
        self.vehicle("2\n")
        self.assertRefused(self.prestart(), "team.toml", "esc.bitrate", "must be one of")

    def test_a_landing_longer_than_the_stop_timeout_is_refused(self):
        with open(os.path.join(SOURCE, "board", "qdrone-pair.toml")) as f:
            text = f.read()
        self.assertNotIn("[timeouts]", text)
        self.team("\n[timeouts]\nshutdown_landing = 90.0\n")
        self.vehicle("1\n")
        self.assertRefused(self.prestart(), "shutdown_landing", "TimeoutStopSec")

    def test_a_missing_can_interface_is_refused(self):
        self.team("\n[esc]\ninterface = \"can1\"\n")
        self.vehicle("1\n")
        self.assertRefused(self.prestart(existing="can0"), "can1", "does not exist")

    def test_the_team_files_bitrate_and_restart_ms_reach_the_interface(self):
        # Not the defaults (1 Mbit/s, 100 ms): the values must come from [esc].
        self.team("\n[esc]\ninterface = \"can1\"\nbitrate = 500000\nrestart_ms = 250\n")
        self.vehicle("2\n")
        r = self.prestart(existing="can1")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(self.ip_calls(), [
            "link show dev can1",
            "link set dev can1 down",
            "link set dev can1 type can bitrate 500000 restart-ms 250",
            "link set dev can1 up",
        ])
        self.assertIn("vehicle 2 (follower)", r.stdout)

    def test_a_missing_team_key_is_refused(self):
        self.team(key=None)
        self.vehicle("1\n")
        self.assertRefused(self.prestart(), self.key, "no team key file", "rigidlift-keygen")

    def test_a_world_readable_team_key_is_refused(self):
        self.team()
        self.vehicle("1\n")
        os.chmod(self.key, 0o644)
        self.assertRefused(self.prestart(), self.key, "mode 0644 lets every user read the team key")
        os.chmod(self.key, 0o640)  # the service's group may read it
        r = self.prestart()
        self.assertEqual(r.returncode, 0, r.stderr)

    def test_the_start_line_names_the_key_and_its_fingerprint_not_the_key(self):
        self.team()
        self.vehicle("1\n")
        r = self.prestart()
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(self.key) as f:
            digits = f.read().split()[1]
        self.assertRegex(r.stdout, "team key " + self.key + r" \(fingerprint [0-9a-f]{16}\)")
        self.assertNotIn(digits[:16], r.stdout + r.stderr)

    def test_each_start_keeps_the_last_ten_runs_logs(self):
        self.team()
        self.vehicle("1\n")
        for run_number in range(1, 13):  # 12 runs, each leaving its log behind
            r = self.prestart()
            self.assertEqual(r.returncode, 0, r.stderr)
            os.makedirs(os.path.join(self.state, "log"))
            with open(os.path.join(self.state, "log", "flight.csv"), "w") as f:
                f.write(f"run {run_number}\n")
        self.prestart()
        kept = sorted(os.listdir(self.state))
        self.assertEqual(kept, sorted(f"log.{n}" for n in range(1, 11)))
        for n in range(1, 11):  # log.1 the newest: run 12
            with open(os.path.join(self.state, f"log.{n}", "flight.csv")) as f:
                self.assertEqual(f.read(), f"run {13 - n}\n")


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--deb-dir", required=True)
    args, rest = ap.parse_known_args()
    DEB_DIR = os.path.abspath(args.deb_dir)
    unittest.main(argv=[sys.argv[0]] + rest, verbosity=2)
