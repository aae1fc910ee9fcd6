#!/usr/bin/env bash
# scripts/bvh_table.sh: the README's BVH table: build time (lean build,
# best of 3), C_SAM (default SAH) and first-hit rays/s on the near view
# (one thread, 1024x768; and nodes + triangles per ray, exact) of bvh-sweep, bvh-binned, bvh-hier and the k-d
# hier and sort builders, over the glTF files given.
#   scripts/bvh_table.sh [BUILD_DIR] FILE...
# e.g.  hiersah gen courtyard --n 1000000 -o /tmp/cy1m.glb
#       hiersah gen conference --n 1000000 -o /tmp/conf1m.glb
#       scripts/bvh_table.sh build /tmp/cy1m.glb /tmp/conf1m.glb
# Prints one markdown row per (file, builder). Wall-clock figures: run on
# an idle machine, and compare rows of one run.
set -euo pipefail
dir=build
if [ $# -gt 0 ] && [ -d "$1" ]; then dir=$1; shift; fi
exe=$dir/hiersah-lean
[ -x "$exe" ] || { echo "bvh_table.sh: no $exe (build first)" >&2; exit 2; }
[ $# -gt 0 ] || { echo "usage: scripts/bvh_table.sh [BUILD_DIR] FILE..." >&2; exit 2; }
echo "| scene | builder | build s (best of 3) | C_SAM | nodes + tris per ray | M rays/s (near, 1 thread) |"
echo "|---|---|---|---|---|---|"
for f in "$@"; do
    for b in "--bvh bvh-sweep" "--bvh bvh-binned" "--bvh bvh-hier" "--kd hier" "--kd sort"; do
        best=
        csam=
        for r in 1 2 3; do
            out=$($exe build "$f" $b 2>&1)
            t=$(echo "$out" | awk '/^build time/ {print $3}')
            csam=$(echo "$out" | awk '/cost \(default\)/ {print $4}')
            if [ -z "$best" ] || awk "BEGIN{exit !($t < $best)}"; then best=$t; fi
        done
        tr=$($exe trace "$f" $b --threads 1 --view near --res 1024x768 2>&1)
        rays=$(echo "$tr" | awk '/^trace/ {print $4}')
        cost=$(echo "$tr" | awk '/^per ray/ {printf "%.2f", $3 + $5}')
        echo "| $(basename "$f") | ${b#--* } | $best | $csam | $cost | $rays |"
    done
done
