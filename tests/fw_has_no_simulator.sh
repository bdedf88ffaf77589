#!/bin/sh
# A flight board's rigidlift-fw carries no simulator code (issue 14):
#   1. CMake's link closure of the binary holds neither rigidlift_hal_host,
#      rigidlift_bus_devices nor rigidlift_sil*;
#   2. the binary defines no symbol of hal::host (world wire included: the board
#      firmware has no world to talk to) or firmware::sil;
#   3. its --help offers no `--hal host` and no `--world` (run under EMULATOR
#      for a cross build).
# The control: the same fw_main built as the host builds build it (--hal host,
# bus models linked), by the same compiler, read by the same nm. Checks 2 and 3
# must find the simulator there, so a stripped binary, a wrong nm or a wrong
# pattern cannot pass vacuously.
#   fw_has_no_simulator.sh BOARD_FW CONTROL_FW CLOSURE...
# Environment: NM (the target's nm), EMULATOR (empty, or e.g. qemu-aarch64 -L DIR).
set -u
NM=${NM:-nm}
EMULATOR=${EMULATOR:-}
fw=$1
control=$2
shift 2
status=0
for lib in "$@"; do
    case $lib in
        rigidlift_sil | rigidlift_sil_* | rigidlift_hal_host | rigidlift_bus_devices)
            echo "fw_has_no_simulator: rigidlift-fw links $lib" >&2
            status=1
            ;;
    esac
done
# Defined symbols only: what the binary carries, not what it names.
simulator_symbols() {
    "$NM" -C --defined-only "$1" | grep -E 'rigidlift::(firmware::sil|hal::host)::'
}
# The options --help lists for --hal and --world ("host" as a --hal value).
sil_options() {
    # shellcheck disable=SC2086
    $EMULATOR "$1" --help 2>&1 | grep -E -e '--world|--hal.*host'
}
if [ -z "$(simulator_symbols "$control")" ]; then
    echo "fw_has_no_simulator: the control $control defines no simulator symbol: check the check" >&2
    status=1
fi
if [ -z "$(sil_options "$control")" ]; then
    echo "fw_has_no_simulator: the control's --help shows no --hal host / --world: check the check" >&2
    status=1
fi
if ! $EMULATOR "$fw" --help >/dev/null 2>&1; then
    echo "fw_has_no_simulator: $fw --help failed" >&2
    status=1
fi
hits=$(simulator_symbols "$fw")
if [ -n "$hits" ]; then
    echo "fw_has_no_simulator: $fw carries simulator code:" >&2
    echo "$hits" | head -20 >&2
    status=1
fi
hits=$(sil_options "$fw")
if [ -n "$hits" ]; then
    echo "fw_has_no_simulator: $fw offers simulator options:" >&2
    echo "$hits" >&2
    status=1
fi
[ $status -eq 0 ] && echo "fw_has_no_simulator: rigidlift-fw links $# libraries, none of the simulator, defines no hal::host or firmware::sil symbol and has no --hal host or --world (the control has all three)"
exit $status
