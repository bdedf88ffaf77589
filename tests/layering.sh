#!/bin/sh
# Fails when an include crosses an arrow that must never exist:
#   base/      -> anything of the project but base/ (standard library only)
#   control/   -> anything of the project but control/ (and anything but Eigen + std)
#   hal/       -> firmware/, drivers/; hal/linux -> hal/host
#   drivers/   -> hal/host, firmware/
#   the flight core (control/, drivers/ and the files directly in firmware/)
#              -> the loader (firmware/config), logs, ground station, gcs, sil,
#                 runtime, console, tuning, apps; hal/host, hal/linux; toml++, json,
#                 iostreams, heap containers. It takes plain parameter structs at boot.
#   firmware/console/'s line editor and output buffer -> I/O, threads, hal/
#              (pure: every byte rule is unit-tested without a terminal)
#   firmware/scenario/, firmware/gcs/, rigidlift-gcs -> firmware/sil/, hal/host/
#              (the ground station carries no simulator; the one exception is
#              hal/host/world_wire.hpp, the served world's datagram format)
# Also: control/ uses no I/O, threads, clocks or heap containers.
root="$1"
status=0
check() { # folder, forbidden-regex, why
    hits=$(grep -rnE "$2" "$root/$1" --include='*.hpp' --include='*.cpp' --include='*.h' 2>/dev/null)
    if [ -n "$hits" ]; then
        echo "layering: $3" >&2
        echo "$hits" >&2
        status=1
    fi
}
check base '#include *"(control|hal|drivers|firmware)/' "base/ must not include anything of the project but base/"
check base '#include *<(Eigen|toml|nlohmann|CLI)' "base/ uses the standard library only"
check control '#include *"(hal|drivers|firmware)/' "control/ must not include hal/, drivers/ or firmware/"
check control '#include *<(iostream|fstream|cstdio|thread|mutex|chrono|vector|string|map|memory|functional)>' \
    "control/ is pure math: no I/O, threads, clocks or heap containers"
check control '(\bnew [A-Za-z_:<]|\bmalloc\(|\bthrow\b)' "control/ must not allocate or throw"
check hal '#include *"(firmware|drivers)/' "hal/ must not include firmware/ or drivers/ (the bus models speak the protocols themselves)"
check hal/linux '#include *"hal/host/' "hal/linux must not include hal/host (the board build carries no simulator)"
check drivers '#include *"(hal/host|hal/linux|firmware)/' "drivers/ must not include a HAL backend or firmware/ (a driver cannot tell a model from a chip)"
core_files=$(find "$root/firmware" -maxdepth 1 \( -name '*.hpp' -o -name '*.cpp' \))
core_check() { # forbidden-regex, why
    hits=$(grep -nE "$1" $core_files "$root"/drivers/*.hpp "$root"/drivers/*.cpp \
        "$root"/drivers/*/*.hpp "$root"/drivers/*/*.cpp 2>/dev/null)
    if [ -n "$hits" ]; then
        echo "layering: $2" >&2
        echo "$hits" >&2
        status=1
    fi
}
core_check '#include *"firmware/(config|record|ground|gcs|scenario|sil|runtime|console|tuning|apps)/' \
    "the flight core must not include the loader, logs, ground station, gcs, scenarios, sil, runtime, console, tuning or apps"
check firmware/tuning '#include *"(firmware/(sil|runtime|console|apps)|hal/(host|linux))/' \
    "firmware/tuning/ (the parameter store and the console's commands) must not include the simulator, the runtime, the console's transport or a HAL backend: both the board and the lockstep SIL drive it"
core_check '#include *"hal/(host|linux)/' "the flight core sees hal/ interfaces only, never a backend"
core_check '#include *<(toml|nlohmann|iostream|fstream|sstream|string|vector|map|unordered_map|memory|list|deque|functional)>' \
    "the flight core knows no file format and uses no heap containers"
# The core library links no loader: the board binary carries toml++ only in its composition root.
if sed -n '/^add_library(rigidlift_firmware /,/^target_link_libraries(rigidlift_firmware .*)/p' \
    "$root/firmware/CMakeLists.txt" | grep -qE 'toml|rigidlift_config|nlohmann'; then
    echo "layering: rigidlift_firmware (the flight core) must not link the loader or toml++" >&2
    status=1
fi
console_pure=$(ls "$root"/firmware/console/line_editor.* "$root"/firmware/console/output_buffer.* 2>/dev/null)
if [ -n "$console_pure" ]; then
    hits=$(grep -nE '#include *(<(thread|mutex|atomic|chrono|iostream|fstream|cstdio|string|vector|unistd\.h|poll\.h|fcntl\.h|termios\.h|sys/[a-z]+\.h)>|"hal/)' \
        $console_pure)
    if [ -n "$hits" ]; then
        echo "layering: the console's line editor and output buffer are pure (no I/O, threads, clocks, strings or hal/)" >&2
        echo "$hits" >&2
        status=1
    fi
fi
check firmware/scenario '#include *"(firmware/sil|hal/host)/' \
    "firmware/scenario/ (scenario files as the operator reads them) must not include the simulator"
gcs_hits=$(grep -nE '#include *"(firmware/sil|hal/host)/' -r "$root/firmware/gcs" \
    "$root/firmware/apps/gcs_main.cpp" --include='*.hpp' --include='*.cpp' 2>/dev/null |
    grep -v '#include *"hal/host/world_wire.hpp"')
if [ -n "$gcs_hits" ]; then
    echo "layering: the ground station (firmware/gcs, gcs_main) must not include the simulator" >&2
    echo "$gcs_hits" >&2
    status=1
fi
[ $status -eq 0 ] && echo "layering: all arrows point the right way"
exit $status
