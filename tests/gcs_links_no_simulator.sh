#!/bin/sh
# rigidlift-gcs carries no simulator code (issue 11, item 6):
#   1. CMake's link closure of the binary (every library it links, directly
#      or not) holds neither rigidlift_sil* nor rigidlift_hal_host;
#   2. the binary defines no symbol of firmware::sil or hal::host, but for the
#      live SIL's world wire (hal::host::wire), the datagram format the served
#      world's motion capture arrives in, which the gcs reads.
# The same symbol check must find both namespaces in rigidlift-sim (the
# control), so a stripped binary or a wrong pattern cannot pass vacuously.
#   gcs_links_no_simulator.sh GCS_BINARY SIM_BINARY CLOSURE...
# NM (environment): the target's nm (aarch64-linux-gnu-nm for the cross build).
set -u
NM=${NM:-nm}
gcs=$1
sim=$2
shift 2
status=0
for lib in "$@"; do
    case $lib in
        rigidlift_sil | rigidlift_sil_* | rigidlift_hal_host)
            echo "gcs_links_no_simulator: rigidlift-gcs links $lib" >&2
            status=1
            ;;
    esac
done
# Defined symbols only (T/D/B/R/W...): what the binary carries, not what it names.
simulator_symbols() {
    "$NM" -C --defined-only "$1" | grep -E 'rigidlift::(firmware::sil|hal::host)::' |
        grep -v 'rigidlift::hal::host::wire::'
}
for ns in 'rigidlift::firmware::sil::' 'rigidlift::hal::host::'; do
    if ! "$NM" -C --defined-only "$sim" | grep -q "$ns"; then
        echo "gcs_links_no_simulator: the control $sim has no $ns symbol: check the check" >&2
        status=1
    fi
done
hits=$(simulator_symbols "$gcs")
if [ -n "$hits" ]; then
    echo "gcs_links_no_simulator: rigidlift-gcs carries simulator code:" >&2
    echo "$hits" | head -20 >&2
    status=1
fi
[ $status -eq 0 ] && echo "gcs_links_no_simulator: rigidlift-gcs links $# libraries, none of the simulator, and defines no simulator symbol"
exit $status
