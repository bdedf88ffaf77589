#!/bin/sh
# Fails when an include crosses an arrow that must never exist:
#   base/      -> anything of the project but base/ (standard library only)
#   control/   -> anything of the project but control/ (and anything but Eigen + std)
#   hal/       -> firmware/, drivers/; hal/linux -> hal/host
#   drivers/   -> hal/host, firmware/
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
check hal '#include *"firmware/' "hal/ must not include firmware/"
check hal/linux '#include *"hal/host/' "hal/linux must not include hal/host (the board build carries no simulator)"
check drivers '#include *"(hal/host|firmware)/' "drivers/ must not include hal/host/ or firmware/"
[ $status -eq 0 ] && echo "layering: all arrows point the right way"
exit $status
