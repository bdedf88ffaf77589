"""TEST FIXTURE: stand-in rigidlift and rigidlift-tests .debs, built with
dpkg-deb --build from a staged tree in the install layout of the issue 14
contract (/work/notes/issue14-contract.md). They stand in for scripts/package's
CPack packages until that script exists: the files sit at the contract's paths,
but the executables are shell scripts. rigidlift-fw only writes a status file;
run-tests runs two "suites" (shell scripts that read their data from
/usr/share/rigidlift/tests relative to their own directory, as the real ones do)
and prints a ctest-like summary. Once scripts/package lands, the flash test
must install the real packages (TODO, the integrator's: see test_flash.py)."""
import os
import shutil
import subprocess

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))

UNIT = """[Unit]
Description=rigidlift flight firmware (stand-in package for the flash test)
After=network-online.target

[Service]
Type=notify
User=rigidlift
ExecStartPre=/usr/lib/rigidlift/rigidlift-prestart
ExecStart=/usr/bin/rigidlift-fw --board /etc/rigidlift/team.toml --vehicle-file /etc/rigidlift/vehicle --status-file /run/rigidlift/status --log /var/lib/rigidlift/log
WatchdogSec=2
Restart=on-failure

[Install]
WantedBy=multi-user.target
"""

SUITE = """#!/bin/sh
# Stand-in suite: reads its data from ../../share/rigidlift/tests, relative to
# its own directory (the install prefix), never from the source tree.
data="$(dirname "$0")/../../share/rigidlift/tests"
grep -q '^\\[\\[vehicle\\]\\]' "$data/board/qdrone-pair.toml" || { echo "no data at $data"; exit 1; }
exit {status}
"""

RUN_TESTS = """#!/bin/sh
# Stand-in run-tests: every *_tests beside it, a ctest-like summary, exit 1 on a failure.
here="$(dirname "$0")"
n=0; failed=0; list=""
for t in "$here"/*_tests; do n=$((n + 1)); done
i=0
for t in "$here"/*_tests; do
  i=$((i + 1)); name=$(basename "$t")
  if "$t" >/dev/null 2>&1; then r="  Passed"; else r="***Failed"; failed=$((failed + 1)); list="$list $name"; fi
  printf '%d/%d Test #%d: %s .......... %s    0.01 sec\\n' "$i" "$n" "$i" "$name" "$r"
done
echo
printf '%d%% tests passed, %d tests failed out of %d\\n' $(( (n - failed) * 100 / n )) "$failed" "$n"
[ "$failed" -eq 0 ] && exit 0
echo; echo "The following tests FAILED:"
for f in $list; do echo "	$f (Failed)"; done
exit 1
"""


def write(path, text, mode=0o644):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        f.write(text)
    os.chmod(path, mode)


def control(path, package, version, arch, description, depends=None):
    lines = [f"Package: {package}", f"Version: {version}", f"Architecture: {arch}",
             "Maintainer: rigidlift tests <tests@example.invalid>", "Section: misc",
             "Priority: optional"]
    if depends:
        lines.append(f"Depends: {depends}")
    lines.append(f"Description: {description}")
    write(os.path.join(path, "DEBIAN", "control"), "\n".join(lines) + "\n")


def build(stage, out):
    subprocess.run(["fakeroot", "dpkg-deb", "--root-owner-group", "--build", stage, out],
                   check=True, stdout=subprocess.DEVNULL)
    return out


def build_standin_debs(outdir, version="0.0.1", arch="amd64", failing_suite=False,
                       example_conf="# rigidlift example configuration\n"):
    """Builds rigidlift_VERSION_ARCH.deb and rigidlift-tests_VERSION_ARCH.deb in
    outdir; returns their paths. failing_suite: one suite exits 1."""
    os.makedirs(outdir, exist_ok=True)
    stage = os.path.join(outdir, "stage")
    shutil.rmtree(stage, ignore_errors=True)
    fw = os.path.join(stage, "firmware")
    control(fw, "rigidlift", version, arch, "rigidlift flight firmware (test stand-in)")
    write(os.path.join(fw, "DEBIAN", "conffiles"), "/etc/rigidlift/rigidlift.conf.example\n")
    # The service's user, as the real postinst makes it (scripts/flash --key
    # gives the team key to it).
    write(os.path.join(fw, "DEBIAN", "postinst"),
          "#!/bin/sh\nset -e\nif [ \"$1\" = configure ]; then\n"
          "    systemd-sysusers ${DPKG_ROOT:+--root=\"$DPKG_ROOT\"} rigidlift.conf\nfi\nexit 0\n",
          0o755)
    write(os.path.join(fw, "usr/bin/rigidlift-fw"),
          "#!/bin/sh\n# stand-in firmware\necho rigidlift-fw stand-in \"$@\"\n", 0o755)
    for tool in ("rigidlift-inspect", "rigidlift-gcs", "rigidlift-keygen"):
        write(os.path.join(fw, "usr/bin", tool), f"#!/bin/sh\necho {tool} stand-in\n", 0o755)
    boards = os.path.join(ROOT, "board")
    for sub in ("", "scenarios"):
        for name in sorted(os.listdir(os.path.join(boards, sub))):
            if name.endswith(".toml"):
                with open(os.path.join(boards, sub, name)) as f:
                    write(os.path.join(fw, "usr/share/rigidlift/board", sub, name), f.read())
    write(os.path.join(fw, "lib/systemd/system/rigidlift.service"), UNIT)
    write(os.path.join(fw, "usr/lib/rigidlift/rigidlift-prestart"), "#!/bin/sh\nexit 0\n", 0o755)
    write(os.path.join(fw, "usr/lib/sysusers.d/rigidlift.conf"),
          "u rigidlift - \"rigidlift flight firmware\" /var/lib/rigidlift\n")
    write(os.path.join(fw, "etc/rigidlift/rigidlift.conf.example"), example_conf)

    tests = os.path.join(stage, "tests")
    control(tests, "rigidlift-tests", version, arch, "rigidlift on-target unit tests (stand-in)",
            depends=f"rigidlift (= {version})")
    libexec = os.path.join(tests, "usr/libexec/rigidlift-tests")
    write(os.path.join(libexec, "run-tests"), RUN_TESTS, 0o755)
    write(os.path.join(libexec, "base_tests"), SUITE.replace("{status}", "0"), 0o755)
    write(os.path.join(libexec, "control_tests"),
          SUITE.replace("{status}", "1" if failing_suite else "0"), 0o755)
    with open(os.path.join(boards, "qdrone-pair.toml")) as f:
        write(os.path.join(tests, "usr/share/rigidlift/tests/board/qdrone-pair.toml"), f.read())

    debs = [build(fw, os.path.join(outdir, f"rigidlift_{version}_{arch}.deb")),
            build(tests, os.path.join(outdir, f"rigidlift-tests_{version}_{arch}.deb"))]
    shutil.rmtree(stage)
    return debs
