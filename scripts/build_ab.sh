#!/usr/bin/env bash
# scripts/build_ab.sh: lean build times of two builds side by side, for a
# before/after claim such as "within 2%": for each scene file and builder,
# REPEAT interleaved runs of `hiersah-lean build FILE --kd K --json` with
# each build directory, and the fastest build_s of each, with the ratio.
# Wall-clock: run it on a quiet machine (nothing else running), and read
# the cachegrind counts of scripts/cg_ab.sh beside it.
#
#   scripts/build_ab.sh BEFORE_DIR AFTER_DIR [REPEAT] FILE...
# BUILDERS (environment) lists the builders (default: sort sort-clip scan
# hier hier-scan). Example (1M-triangle scenes):
#   build-release/hiersah gen courtyard --n 1M -o cy1m.glb
#   scripts/build_ab.sh ../old/build-release build-release 5 cy1m.glb
set -euo pipefail
a=${1:?usage: build_ab.sh BEFORE_DIR AFTER_DIR [REPEAT] FILE...}
b=${2:?usage: build_ab.sh BEFORE_DIR AFTER_DIR [REPEAT] FILE...}
shift 2
rep=5
if [[ ${1:-} =~ ^[0-9]+$ ]]; then rep=$1; shift; fi
[ $# -gt 0 ] || { echo "build_ab.sh: no scene FILE" >&2; exit 2; }
builders=${BUILDERS:-sort sort-clip scan hier hier-scan}
t() { "$1/hiersah-lean" build "$2" --kd "$3" --json 2>/dev/null | grep -o '"build_s":[0-9.e+-]*' | head -1 | cut -d: -f2; }
printf "%-24s %-10s %10s %10s %8s\n" scene builder before after ratio
for f in "$@"; do
    for k in $builders; do
        ba=inf; bb=inf
        for ((r = 0; r < rep; r++)); do
            x=$(t "$a" "$f" "$k"); y=$(t "$b" "$f" "$k")
            ba=$(awk -v p="$ba" -v q="$x" 'BEGIN{print (p == "inf" || q < p) ? q : p}')
            bb=$(awk -v p="$bb" -v q="$y" 'BEGIN{print (p == "inf" || q < p) ? q : p}')
        done
        printf "%-24s %-10s %10.3f %10.3f %8.3f\n" "$(basename "$f")" "$k" "$ba" "$bb" \
            "$(awk -v p="$ba" -v q="$bb" 'BEGIN{print q / p}')"
    done
done
