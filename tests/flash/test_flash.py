#!/usr/bin/python3
"""scripts/flash against a real OpenSSH server (Debian's sshd, started here on a
free loopback port with throw-away host and user keys; tests/flash/loopback_sshd.py),
installing into temporary roots (--remote-root: dpkg --root=DIR
--force-depends --force-script-chrootless) on this machine, the "vehicle".

Stood in, because the real thing cannot run here:
- systemctl: this machine has no systemd as PID 1, so a recording script,
  first on the sessions' PATH (sshd's SetEnv), logs each call with its time;
- variants of the packages: one test flashes the REAL packages scripts/package
  built (--deb-dir, e.g. build/aero: ctest passes the one scripts/test builds)
  and runs their real on-target tests on the "vehicle". The others need
  packages the real build cannot give (a failing on-target test, a newer
  version with a changed example conffile) or only exercise flash's own steps,
  so standin_debs.py builds small .debs in the same install layout with
  dpkg-deb: a flash of each takes seconds instead of a full test run.
"""
import argparse
import glob
import importlib.machinery
import importlib.util
import os
import shutil
import stat
import subprocess
import sys
import tempfile
import time
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
FLASH = os.path.join(ROOT, "scripts", "flash")
BOARD = os.path.join(ROOT, "board", "qdrone-pair.toml")  # vehicles 1 and 2
sys.path.insert(0, HERE)
from loopback_sshd import LoopbackSshd  # noqa: E402
from standin_debs import build_standin_debs  # noqa: E402


def load_flash():
    loader = importlib.machinery.SourceFileLoader("flash", FLASH)
    spec = importlib.util.spec_from_loader("flash", loader)
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    return module


flash = load_flash()

# The contract's install layout (/work/notes/issue14-contract.md).
FIRMWARE_FILES = ["usr/bin/rigidlift-fw", "usr/bin/rigidlift-inspect", "usr/bin/rigidlift-gcs",
                  "usr/bin/rigidlift-keygen",
                  "usr/share/rigidlift/board/qdrone-pair.toml",
                  "usr/share/rigidlift/board/scenarios/hover.toml",
                  "lib/systemd/system/rigidlift.service", "usr/lib/rigidlift/rigidlift-prestart",
                  "usr/lib/sysusers.d/rigidlift.conf", "etc/rigidlift/rigidlift.conf.example"]
TESTS_FILES = ["usr/libexec/rigidlift-tests/run-tests", "usr/share/rigidlift/tests"]
PASSED = "100% tests passed, 0 tests failed out of 2"
REAL_DEBS = None  # --deb-dir: the packages scripts/package built


def packages(tmp):
    """{name: directory holding rigidlift_*.deb and rigidlift-tests_*.deb}: the
    stand-ins (see the module's docstring for the switch to scripts/package)."""
    return dict(good=os.path.dirname(build_standin_debs(os.path.join(tmp, "good"))[0]),
                failing=os.path.dirname(build_standin_debs(os.path.join(tmp, "failing"),
                                                           failing_suite=True)[0]),
                newer=os.path.dirname(build_standin_debs(
                    os.path.join(tmp, "newer"), version="0.0.2",
                    example_conf="# rigidlift example configuration, version 2\n")[0]))


def write_key(path, hex_digits, mode=0o600):
    """A team key file in rigidlift-keygen's format (firmware/config/team_key.hpp)."""
    with open(path, "w") as f:
        f.write(f"rigidlift-team-key-v1 {hex_digits}\n")
    os.chmod(path, mode)
    return path


def read(path, mode="rb"):
    with open(path, mode) as f:
        return f.read()


class Flash(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="rigidlift-flash-test-")
        cls.bin = os.path.join(cls.tmp, "bin")
        cls.record = os.path.join(cls.tmp, "systemctl.record")
        os.makedirs(cls.bin)
        # The systemctl stand-in: no systemd as PID 1 on this machine.
        with open(os.path.join(cls.bin, "systemctl"), "w") as f:
            f.write(f'#!/bin/sh\necho "$(date +%s%N) $*" >> {cls.record}\n')
        os.chmod(os.path.join(cls.bin, "systemctl"), 0o755)
        cls.addClassCleanup(shutil.rmtree, cls.tmp, ignore_errors=True)
        cls.sshd = LoopbackSshd(cls.tmp, path_first=cls.bin)
        cls.addClassCleanup(cls.sshd.stop)
        cls.debs = packages(cls.tmp)
        cls.key = write_key(os.path.join(cls.tmp, "team.key"), "5a" * 32)

    def setUp(self):
        open(self.record, "w").close()
        self.root = tempfile.mkdtemp(prefix="root-", dir=self.tmp)

    def calls(self):
        """[(time_ns, 'restart rigidlift.service'), ...] systemctl was called with."""
        with open(self.record) as f:
            return [(int(t), rest.strip()) for t, _, rest in
                    (line.partition(" ") for line in f)]

    def logins(self):
        return read(self.sshd.log, "r").count("Accepted publickey")

    def flash(self, *args, debs="good", root=None, host=True, key=True):
        """`key`: --key the class's team key (False: none, a path: that file)."""
        cmd = [FLASH, "--target", "aero", "--port", str(self.sshd.port),
               "--package-dir", REAL_DEBS if debs == "real" else self.debs[debs],
               "--remote-root", root or self.root]
        if key:
            cmd += ["--key", self.key if key is True else key]
        for o in self.sshd.options():
            cmd += ["-o", o]
        if host:
            cmd += ["--host", self.sshd.dest]
        return subprocess.run(cmd + list(args), capture_output=True, text=True, timeout=120)

    def status_file(self, root, armed, airborne, age_s):
        path = os.path.join(root, "run/rigidlift/status")
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "w") as f:
            f.write(f"vehicle 1\nrole leader\nmode hover\narmed {armed}\nairborne {airborne}\n"
                    f"time_ns {time.time_ns() - int(age_s * 1e9)}\n")

    def installed(self, root):
        r = subprocess.run(["dpkg-query", f"--admindir={root}/var/lib/dpkg", "-W",
                            "-f", "${Package} ${Version} ${db:Status-Status}\n"],
                           capture_output=True, text=True, check=True)
        return sorted(r.stdout.splitlines())

    def assertUntouched(self, root):
        """No dpkg, no per-vehicle file, no service call."""
        self.assertFalse(os.path.exists(os.path.join(root, "var/lib/dpkg")))
        self.assertFalse(os.path.exists(os.path.join(root, "usr")))
        self.assertFalse(os.path.exists(os.path.join(root, "etc/rigidlift/vehicle")))
        self.assertFalse(os.path.exists(os.path.join(root, "etc/rigidlift/team.toml")))
        self.assertEqual(self.calls(), [])

    def test_flash_installs_writes_the_vehicle_files_restarts_and_runs_the_tests(self):
        etc = os.path.join(self.root, "etc/rigidlift")
        os.makedirs(etc)
        overlay = b"# the console's overlay\n[vehicle1]\nweight = [1.0, 2.0, 3.0, 4.0]\n"
        with open(os.path.join(etc, "team.params.toml"), "wb") as f:
            f.write(overlay)
        with open(os.path.join(etc, "team.key"), "wb") as f:
            f.write(b"k" * 32)
        os.chmod(os.path.join(etc, "team.key"), 0o600)
        before = set(glob.glob("/tmp/rigidlift-flash.*"))

        # Without --key: the vehicle's own key is kept as it is.
        r = self.flash("--vehicle", "2", "--board", BOARD, key=False)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        for path in FIRMWARE_FILES + TESTS_FILES:
            self.assertTrue(os.path.exists(os.path.join(self.root, path)), path)
        self.assertEqual(self.installed(self.root), ["rigidlift 0.0.1 installed",
                                                     "rigidlift-tests 0.0.1 installed"])
        self.assertEqual(read(os.path.join(etc, "vehicle")), b"2\n")
        self.assertEqual(read(os.path.join(etc, "team.toml")), read(BOARD))
        for name in ("vehicle", "team.toml"):
            self.assertEqual(os.stat(os.path.join(etc, name)).st_mode & 0o777, 0o644)
        self.assertEqual(read(os.path.join(etc, "team.params.toml")), overlay)
        self.assertEqual(read(os.path.join(etc, "team.key")), b"k" * 32)
        self.assertEqual(os.stat(os.path.join(etc, "team.key")).st_mode & 0o777, 0o600)
        self.assertEqual(sorted(os.listdir(etc)), ["rigidlift.conf.example", "team.key",
                                                   "team.params.toml", "team.toml", "vehicle"])
        # The restart comes after both files were written.
        calls = self.calls()
        self.assertEqual([c for _, c in calls], ["daemon-reload", "restart rigidlift.service"])
        written = max(os.stat(os.path.join(etc, n)).st_mtime_ns for n in ("vehicle", "team.toml"))
        self.assertGreater(calls[-1][0], written)
        self.assertIn(PASSED, r.stdout)
        self.assertIn("vehicle 2 flashed", r.stdout)
        self.assertEqual(set(glob.glob("/tmp/rigidlift-flash.*")), before)  # cleaned up

    def test_the_real_packages_flash_and_their_on_target_tests_pass(self):
        names = sorted(os.path.basename(p) for p in glob.glob(os.path.join(REAL_DEBS, "*.deb")))
        self.assertEqual(len(names), 2, f"{REAL_DEBS}: run scripts/package --target aero")
        version = names[0].split("_")[1]
        r = self.flash("--vehicle", "1", "--board", BOARD, debs="real")
        self.assertEqual(r.returncode, 0, r.stdout[-3000:] + r.stderr[-3000:])
        self.assertEqual(self.installed(self.root), [f"rigidlift {version} installed",
                                                     f"rigidlift-tests {version} installed"])
        for path in FIRMWARE_FILES + TESTS_FILES:
            self.assertTrue(os.path.exists(os.path.join(self.root, path)), path)
        # The real postinst ran in the vehicle's root: the service's user, the unit enabled.
        self.assertIn("\nrigidlift:", "\n" + read(os.path.join(self.root, "etc/passwd"), "r"))
        self.assertTrue(os.path.islink(os.path.join(
            self.root, "etc/systemd/system/multi-user.target.wants/rigidlift.service")))
        self.assertEqual(read(os.path.join(self.root, "etc/rigidlift/vehicle")), b"1\n")
        self.assertEqual([c for _, c in self.calls()], ["daemon-reload", "restart rigidlift.service"])
        # The real on-target suites, every one passed.
        self.assertRegex(r.stdout, r"100% tests passed, 0 tests failed out of [1-9]\d*")

    def test_reflash_keeps_a_changed_example_conffile_without_a_prompt(self):
        self.assertEqual(self.flash("--vehicle", "1").returncode, 0)
        example = os.path.join(self.root, "etc/rigidlift/rigidlift.conf.example")
        with open(example, "w") as f:
            f.write("# changed on the vehicle\n")
        # The new version's example differs too: dpkg would ask, but must not.
        r = self.flash("--vehicle", "1", debs="newer")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertEqual(self.installed(self.root), ["rigidlift 0.0.2 installed",
                                                     "rigidlift-tests 0.0.2 installed"])
        self.assertEqual(read(example, "r"), "# changed on the vehicle\n")  # confold
        self.assertEqual(read(example + ".dpkg-dist", "r"),
                         "# rigidlift example configuration, version 2\n")

    def test_a_failing_on_target_test_fails_the_flash(self):
        r = self.flash("--vehicle", "1", debs="failing")
        self.assertEqual(r.returncode, 4, r.stdout + r.stderr)
        self.assertIn("50% tests passed, 1 tests failed out of 2", r.stdout)
        self.assertIn("control_tests (Failed)", r.stdout)
        self.assertIn("on-target tests FAILED", r.stderr)

    def test_refuses_an_armed_or_airborne_vehicle_before_any_change(self):
        for armed, airborne, word in ((1, 0, "armed"), (0, 1, "airborne")):
            with self.subTest(word):
                root = tempfile.mkdtemp(prefix="flying-", dir=self.tmp)
                self.status_file(root, armed, airborne, age_s=0.5)
                before = set(glob.glob("/tmp/rigidlift-flash.*"))
                r = self.flash("--vehicle", "1", root=root)
                self.assertEqual(r.returncode, 3, r.stdout + r.stderr)
                self.assertIn(f"REFUSED: vehicle 1 is {word} (mode hover", r.stderr)
                self.assertUntouched(root)
                self.assertEqual(sorted(os.listdir(root)), ["run"])
                self.assertEqual(set(glob.glob("/tmp/rigidlift-flash.*")), before)  # no copy

    def test_a_status_file_without_its_time_is_refused(self):
        path = os.path.join(self.root, "run/rigidlift/status")
        os.makedirs(os.path.dirname(path))
        with open(path, "w") as f:
            f.write("vehicle 1\nmode hover\narmed 0\nairborne 0\n")
        r = self.flash("--vehicle", "1")
        self.assertEqual(r.returncode, 3, r.stdout + r.stderr)
        self.assertIn("has no time_ns", r.stderr)
        self.assertUntouched(self.root)

    def test_a_stale_status_file_or_a_disarmed_firmware_does_not_refuse(self):
        self.status_file(self.root, armed=1, airborne=1, age_s=60)  # older than 5 s
        r = self.flash("--vehicle", "1")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("the firmware is not running", r.stdout)
        self.status_file(self.root, armed=0, airborne=0, age_s=0.2)
        r = self.flash("--vehicle", "1")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("disarmed, on the ground", r.stdout)

    def test_dry_run_changes_nothing_and_prints_every_step(self):
        logins = self.logins()
        r = self.flash("--vehicle", "1", "--dry-run")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertEqual(os.listdir(self.root), [])
        self.assertEqual(self.calls(), [])
        self.assertEqual(self.logins(), logins)  # it did not even connect
        steps = [line for line in r.stdout.splitlines() if line.startswith("[")]
        expected = ["/run/rigidlift/status", "mktemp -d", "rigidlift_0.0.1_amd64.deb",
                    "rigidlift-tests_0.0.1_amd64.deb", "/run/rigidlift/status",
                    "DEBIAN_FRONTEND=noninteractive dpkg", "etc/rigidlift/vehicle",
                    "etc/rigidlift/team.toml", "etc/rigidlift/team.key", "systemctl daemon-reload",
                    "systemctl restart rigidlift.service", "usr/libexec/rigidlift-tests/run-tests"]
        self.assertEqual(len(steps), len(expected), r.stdout)
        for step, what in zip(steps, expected):
            self.assertIn(what, step)
            self.assertIn(f"ssh -p {self.sshd.port} -o BatchMode=yes", step)
        self.assertIn(f"--root={self.root} --force-depends --force-script-chrootless", steps[5])
        self.assertIn("--force-confdef --force-confold -i", steps[5])
        self.assertIn("echo 1 | ssh", steps[6])
        self.assertIn(f"< {BOARD}", steps[7])
        self.assertIn(f"< {self.key}", steps[8])
        self.assertNotIn("5a" * 8, r.stdout)  # the key's bytes are never shown
        # Without --package-dir, the first step builds the packages.
        r = subprocess.run([FLASH, "--target", "aero", "--host", "root@192.0.2.1", "--vehicle",
                            "2", "--dry-run"], capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("scripts/package --target aero", r.stdout.splitlines()[0])
        self.assertIn("'DEBIAN_FRONTEND=noninteractive dpkg --force-confdef --force-confold -i",
                      r.stdout)

    def test_all_flashes_every_vehicle_of_the_board_in_turn(self):
        roots = os.path.join(self.root, "vehicle-{id}")
        r = self.flash("--all", "--host-for", f"1={self.sshd.dest}", "--host-for",
                       f"2={self.sshd.dest}", root=roots, host=False)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        for vid in (1, 2):
            root = roots.replace("{id}", str(vid))
            self.assertEqual(read(os.path.join(root, "etc/rigidlift/vehicle")), f"{vid}\n".encode())
            self.assertEqual(read(os.path.join(root, "etc/rigidlift/team.toml")), read(BOARD))
            self.assertEqual(len(self.installed(root)), 2)
        self.assertEqual([c for _, c in self.calls()], ["daemon-reload",
                                                        "restart rigidlift.service"] * 2)
        self.assertLess(r.stdout.index("vehicle 1 flashed"), r.stdout.index("vehicle 2 flashed"))
        self.assertEqual(r.stdout.count(PASSED), 2)

    def test_all_stops_at_the_first_failure(self):
        roots = os.path.join(self.root, "vehicle-{id}")
        self.status_file(roots.replace("{id}", "1"), armed=1, airborne=1, age_s=0)
        r = self.flash("--all", "--host-for", f"1={self.sshd.dest}", "--host-for",
                       f"2={self.sshd.dest}", root=roots, host=False)
        self.assertEqual(r.returncode, 3, r.stdout + r.stderr)
        self.assertIn("REFUSED: vehicle 1 is armed and airborne", r.stderr)
        self.assertFalse(os.path.exists(roots.replace("{id}", "2")))
        self.assertEqual(self.calls(), [])

    def test_an_unknown_vehicle_is_refused(self):
        logins = self.logins()
        r = self.flash("--vehicle", "7")
        self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
        self.assertIn("has no vehicle 7 (it has 1, 2)", r.stderr)
        r = self.flash("--all", "--host-for", f"9={self.sshd.dest}", host=False)
        self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
        self.assertIn("has no vehicle 9", r.stderr)
        self.assertEqual(os.listdir(self.root), [])
        self.assertEqual(self.logins(), logins)

    def test_key_installs_the_team_key_0640_owned_by_root_and_the_service_group(self):
        r = self.flash("--vehicle", "1")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        key = os.path.join(self.root, "etc/rigidlift/team.key")
        self.assertEqual(read(key), read(self.key))
        st = os.stat(key)
        # Readable by the service through its group, writable by root alone
        # (docs/service.md, "The team key"): the firmware's reader accepts
        # 0640 and refuses group-writable.
        self.assertEqual(stat.S_IMODE(st.st_mode), 0o640)
        # root:rigidlift, the group of the vehicle's own database (its postinst made it).
        with open(os.path.join(self.root, "etc/group")) as f:
            gid = int([l.split(":") for l in f if l.startswith("rigidlift:")][0][2])
        self.assertNotEqual(gid, 0)
        self.assertEqual((st.st_uid, st.st_gid), (0, gid))
        self.assertEqual([n for n in os.listdir(os.path.dirname(key)) if n.startswith(".flash")],
                         [], "no temporary file left")
        self.assertNotIn("5a" * 8, r.stdout + r.stderr)
        # The restart comes after the key is in place.
        self.assertGreater(self.calls()[-1][0], st.st_mtime_ns)
        # A new key for the whole team: reflashing replaces it (rename, same mode and owner).
        new = write_key(os.path.join(self.root, "..", "new-" + os.path.basename(self.root) + ".key"),
                        "c3" * 32)
        r = self.flash("--vehicle", "1", key=new)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertEqual(read(key), read(new))
        st2 = os.stat(key)
        self.assertEqual((stat.S_IMODE(st2.st_mode), st2.st_uid, st2.st_gid), (0o640, 0, gid))
        self.assertNotEqual(st2.st_ino, st.st_ino, "replaced by a rename, not rewritten in place")
        os.remove(new)

    def test_a_world_readable_or_malformed_key_is_refused_before_connecting(self):
        logins = self.logins()
        bad = os.path.join(self.tmp, "bad.key")
        for mode, text, why in ((0o644, "5a" * 32, "mode 0644 lets every user read the team key"),
                                (0o602, "5a" * 32, "mode 0602 lets every user write"),
                                (0o620, "5a" * 32, "mode 0620 lets the file's group replace"),
                                (0o600, "5A" * 32, "expected one line"),
                                (0o600, "5a" * 31, "expected one line"),
                                (0o600, "0" * 64, "the key is all zeros")):
            with self.subTest(why):
                write_key(bad, text, mode)
                r = self.flash("--vehicle", "1", key=bad)
                self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
                self.assertIn(f"flash: --key {bad}: {why}", r.stderr)
                self.assertUntouched(self.root)
                os.remove(bad)
        link = os.path.join(self.tmp, "link.key")
        os.symlink(self.key, link)
        r = self.flash("--vehicle", "1", key=link)
        os.remove(link)
        self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
        self.assertIn("is a symbolic link", r.stderr)
        self.assertEqual(self.logins(), logins)  # refused here, before any connection
        self.assertEqual(os.listdir(self.root), [])

    def test_a_vehicle_without_a_key_needs_key(self):
        r = self.flash("--vehicle", "1", key=False)
        self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
        self.assertIn(f"vehicle 1 has no team key at {self.root}/etc/rigidlift/team.key: "
                      "give --key FILE", r.stderr)
        self.assertUntouched(self.root)

    def test_the_packages_are_the_last_lines_scripts_package_prints(self):
        # The contract: scripts/package prints the .debs' paths on its last lines.
        out = ("-- CPack: Create package\nbuild/aero/rigidlift_0.14.0_amd64.deb\n"
               "build/aero/rigidlift-tests_0.14.0_amd64.deb\n")
        self.assertEqual(flash.debs_of_package_output(out, "/src"),
                         ["/src/build/aero/rigidlift_0.14.0_amd64.deb",
                          "/src/build/aero/rigidlift-tests_0.14.0_amd64.deb"])
        self.assertEqual(flash.debs_of_package_output("/o/rigidlift-tests_1_arm64.deb\n"
                                                      "/o/rigidlift_1_arm64.deb\n", "/src"),
                         ["/o/rigidlift_1_arm64.deb", "/o/rigidlift-tests_1_arm64.deb"])
        with self.assertRaises(flash.Failed):
            flash.debs_of_package_output("build/aero/rigidlift_0.14.0_amd64.deb\n", "/src")

    def test_help_says_remote_root_is_for_testing(self):
        r = subprocess.run([FLASH, "--help"], capture_output=True, text=True)
        self.assertEqual(r.returncode, 0)
        self.assertIn("FOR TESTING into a temporary root", " ".join(r.stdout.split()))


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--deb-dir", required=True, help="where scripts/package put the real .debs")
    args, rest = ap.parse_known_args()
    REAL_DEBS = os.path.abspath(args.deb_dir)
    unittest.main(argv=[sys.argv[0]] + rest, verbosity=2)
