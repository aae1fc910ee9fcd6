#!/usr/bin/env bash
# scripts/measure.sh: reruns every measurement quoted in README.md
# ("Measured figures") and writes the raw outputs to out/measure/.
# Run on a quiet machine: times are wall clock. Takes about 15 minutes.
#   scripts/measure.sh            everything
#   scripts/measure.sh NAME...    only some of: scale bench table1 check sweeps
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/setup.sh
hs_setup
cmake -S . -B build-release -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build-release -j "$(nproc)" --target hiersah hiersah-lean >/dev/null
hs=build-release/hiersah
lean=build-release/hiersah-lean
o=out/measure
mkdir -p "$o"
want() { [ $# -eq 0 ] || [[ " $ARGS " == *" $1 "* ]]; }
ARGS="$*"
run() { local f=$1; shift; echo "\$ $*" | tee "$o/$f"; /usr/bin/time -f "elapsed %e s, peak %M KiB" "$@" >>"$o/$f" 2>&1; tail -n +2 "$o/$f"; echo; }

if [ -z "$ARGS" ] || want scale; then
    run gen10m.txt $hs gen courtyard --n 10M -o out/courtyard-10m.glb
    run info10m.txt $hs info out/courtyard-10m.glb
    run wide10m.txt $hs info --family wide --n 10M
fi
if [ -z "$ARGS" ] || want bench; then
    # The Embree rows only when libembree-dev is installed (an optional peer).
    peer=(); [ -e /usr/include/embree3/rtcore.h ] && peer=(--peer embree)
    run bench-courtyard.txt $hs bench courtyard --n 1000000 --repeat 3 "${peer[@]}"
    run bench-conference.txt $hs bench conference --n 1000000 --repeat 3 "${peer[@]}"
    run trace1m.txt $lean trace --family courtyard --n 1M --kd sort --view near --view far --threads 1
fi
if [ -z "$ARGS" ] || want table1; then
    run table1-courtyard.txt $hs table1 --scene courtyard --n 500k
    run table1-courtyard-mg16.txt $hs table1 --scene courtyard --n 500k --mesh-group 16
    run table1-conference.txt $hs table1 --scene conference --n 500k
fi
if [ -z "$ARGS" ] || want check; then
    run check1m.txt $hs check kd --family courtyard --n 1M --kd sort-clip
    run check-city.txt $hs check kd --family city --n 15000 --seed 2 --kd sort-clip --rays 0
fi
if [ -z "$ARGS" ] || want sweeps; then
    run fig5.txt $hs sweep n --base 100k --max 10M --points 7 -o $o/fig5
    run fig5-lazy.txt $hs sweep n --base 100k --max 10M --points 7 --lazy --view near -o $o/fig5-lazy
    run fig6.txt $hs sweep v --n 500k --points 10 -o $o/fig6
fi
