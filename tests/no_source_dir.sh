#!/bin/sh
# No board binary embeds the source tree's path: the board has no such tree, so
# a test reading its data from there, or __FILE__ / debug info naming it, would
# only work on this machine. CONTROL is a file that does name the tree, so a
# wrong pattern cannot pass vacuously.
#   no_source_dir.sh SOURCE_DIR CONTROL BINARY...
set -u
src=$1
control=$2
shift 2
status=0
if [ "$(grep -c -F -a -- "$src" "$control")" -eq 0 ]; then
    echo "no_source_dir: the control $control does not name $src: check the check" >&2
    status=1
fi
for f in "$@"; do
    n=$(grep -c -F -a -- "$src" "$f")
    if [ "$n" -ne 0 ]; then
        echo "no_source_dir: $f names $src ($n lines), e.g.:" >&2
        strings "$f" | grep -F -- "$src" | head -3 >&2
        status=1
    fi
done
[ $status -eq 0 ] && echo "no_source_dir: none of $# binaries names $src"
exit $status
