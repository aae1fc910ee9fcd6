#!/usr/bin/env bash
# scripts/coplanar_table.sh: the coplanar target of issue 11 (README "Hard
# build cases"): N overlapping triangles in one plane (THICK 0) or in a
# slab THICK x 100 thick, built by every standalone registered builder,
# eager and --lazy --expand-all where the builder has a lazy mode: CPU
# seconds (user + sys, load and build), peak RSS, nodes, references per
# triangle. Times are of build/hiersah-lean (counters compiled out).
#   scripts/coplanar_table.sh [BUILD_DIR [N [THICK]]]   (defaults: build 1000000 0)
# BUILD_DIR must hold hiersah-lean and tests/test_kd_hard (a Release build).
set -euo pipefail
b=${1:-build}
n=${2:-1000000}
thick=${3:-0}
for x in "$b/hiersah-lean" "$b/hiersah" "$b/tests/test_kd_hard"; do
    [ -x "$x" ] || { echo "coplanar_table.sh: $x: not built (cmake --build $b)" >&2; exit 2; }
done
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
f=$tmp/coplanar.glb
"$b/tests/test_kd_hard" write coplanar "$n" "$thick" "$f"
# The builders from the registry's help text: "kd builders" and "bvh
# builders" sections, standalone ones only (bvh-refit and bvh-temporal
# need a previous frame).
builders=$("$b/hiersah" --help | awk '
    /^kd builders/ {s = "kd"; next} /^bvh builders/ {s = "bvh"; next}
    /^$/ {s = ""} s != "" && $1 != "bvh-refit" && $1 != "bvh-temporal" {print s ":" $1}')
row='
import json, sys
m, mode, u, s, kb, n, path = sys.argv[1:]
x = json.loads(open(path).readline())["metrics"]
c = x.get("cost", {}).get("tree", {}).get("c_sam")
nodes, refs = x["nodes"], x["refs"] / int(n)
cs = format(c, "12.6g") if c else ""
print(f"{m:<14} {mode:<5} {float(u) + float(s):8.2f} {int(kb) / 1024:9.0f} {nodes:10d} {refs:9.2f} {cs:>12}")
'
printf '%-14s %-5s %8s %9s %10s %9s %12s\n' builder mode "cpu s" "peak MB" nodes refs/tri C_SAM
for e in $builders; do
    st=${e%%:*} m=${e#*:}
    for mode in eager lazy; do
        args=(build "$f" "--$st" "$m" --json --quiet)
        [ "$mode" = lazy ] && args+=(--lazy --expand-all)
        if ! /usr/bin/time -f "%U %S %M" -o "$tmp/t" "$b/hiersah-lean" "${args[@]}" >"$tmp/j" 2>"$tmp/e"; then
            if [ "$mode" = lazy ] && grep -q "no lazy variant" "$tmp/e"; then continue; fi # no lazy mode
            echo "$m $mode: failed: $(head -c 300 "$tmp/e")" >&2
            exit 1
        fi
        read -r u s kb <"$tmp/t"
        python3 -c "$row" "$m" "$mode" "$u" "$s" "$kb" "$n" "$tmp/j"
    done
done
