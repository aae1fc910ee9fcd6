#!/usr/bin/env bash
# scripts/cg_ab.sh: instructions and simulated branch mispredicts of one
# lean build (valgrind cachegrind), for two build directories: counts that
# do not depend on the machine's load, the companion of build_ab.sh.
#
#   scripts/cg_ab.sh BEFORE_DIR AFTER_DIR FILE...     (BUILDERS as build_ab.sh)
# Use scenes of about 10^5 triangles (cachegrind runs ~50x slower).
set -euo pipefail
a=${1:?usage: cg_ab.sh BEFORE_DIR AFTER_DIR FILE...}
b=${2:?usage: cg_ab.sh BEFORE_DIR AFTER_DIR FILE...}
shift 2
[ $# -gt 0 ] || { echo "cg_ab.sh: no scene FILE" >&2; exit 2; }
builders=${BUILDERS:-sort sort-clip scan hier hier-scan}
cg() {
    valgrind --tool=cachegrind --cache-sim=no --branch-sim=yes --cachegrind-out-file=/dev/null \
        "$1/hiersah-lean" build "$2" --kd "$3" --json 2>&1 >/dev/null |
        awk '/I *refs:/{gsub(",","",$4); ir=$4} /Mispredicts:/{gsub(",","",$3); mp=$3} END{print ir, mp}'
}
printf "%-24s %-10s %14s %12s %14s %12s\n" scene builder Ir_before mp_before Ir_after mp_after
for f in "$@"; do
    for k in $builders; do
        read -r ia ma < <(cg "$a" "$f" "$k")
        read -r ib mb < <(cg "$b" "$f" "$k")
        printf "%-24s %-10s %14s %12s %14s %12s\n" "$(basename "$f")" "$k" "$ia" "$ma" "$ib" "$mb"
    done
done
