#!/bin/sh
# The on-target suites as the rigidlift-tests package installs them, run by
# their run-tests: `cmake --install BUILD --component tests` into ROOT/usr,
# rigidlift-inspect, rigidlift-gcs and rigidlift-keygen copied into ROOT/usr/bin (standing in for
# the rigidlift package, which installs them there; this test is about the
# tests' package), then ROOT/usr/libexec/rigidlift-tests/run-tests from /.
# The suites must find their data in ROOT/usr/share/rigidlift/tests.
#   installed_tests_run.sh BUILD_DIR ROOT INSPECT GCS KEYGEN
set -eu
build=$1
root=$2
rm -rf "$root"
cmake --install "$build" --component tests --prefix "$root/usr" >/dev/null
mkdir -p "$root/usr/bin"
cp "$3" "$4" "$5" "$root/usr/bin/"
for d in board board/scenarios firmware; do
    [ -d "$root/usr/share/rigidlift/tests/$d" ] || { echo "installed_tests_run: no share/rigidlift/tests/$d" >&2; exit 1; }
done
# run-tests must be able to fail: beside a copy of it, two stand-in suites
# (shell scripts, not CppUTest: only their exit status matters to run-tests),
# one passing and one failing.
mkdir -p "$root/selftest"
cp "$root/usr/libexec/rigidlift-tests/run-tests" "$root/selftest/"
printf '#!/bin/sh\nexit 0\n' >"$root/selftest/passes_tests"
printf '#!/bin/sh\necho a failed check\nexit 1\n' >"$root/selftest/fails_tests"
chmod +x "$root/selftest/passes_tests" "$root/selftest/fails_tests"
if out=$("$root/selftest/run-tests" 2>&1); then
    echo "installed_tests_run: run-tests exited 0 with a failing suite:" >&2
    echo "$out" >&2
    exit 1
fi
case $out in
    *"50% tests passed, 1 tests failed out of 2"*"fails_tests (Failed)"*) ;;
    *) echo "installed_tests_run: run-tests' report of a failing suite:" >&2; echo "$out" >&2; exit 1 ;;
esac
cd /
"$root/usr/libexec/rigidlift-tests/run-tests"
