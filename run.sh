#!/usr/bin/env bash
# run.sh: the demo on an embedded default. Installs what is needed, builds
# hiersah, generates the default scene (courtyard, 500k triangles, seed 1),
# writes it as glTF, reads it back and prints its statistics and the audit
# of its scene graph, builds every registered k-d tree and BVH side by side
# (hiersah bench), traces the near and far views lazily, renders one,
# checks the paper's claims (check all), and reproduces its Table 1.
# Everything it prints can be reproduced with the commands it echoes.
set -euo pipefail
cd "$(dirname "$0")"
source scripts/setup.sh
hs_setup gcc
jobs=$(nproc 2>/dev/null || echo 2)
cmake -S . -B build-release -DCMAKE_BUILD_TYPE=Release -DCMAKE_C_COMPILER=gcc -DCMAKE_CXX_COMPILER=g++ \
    >build-release.configure.log 2>&1 ||
    { cat build-release.configure.log; exit 1; }
cmake --build build-release -j "$jobs" --target hiersah hiersah-lean >build-release.build.log 2>&1 ||
    { tail -40 build-release.build.log; exit 1; }
hs=build-release/hiersah
mkdir -p out
run() { echo "\$ $*"; "$@"; echo; }
run $hs gen courtyard --n 500k --seed 1 -o out/courtyard.glb
run $hs info out/courtyard.glb
run $hs audit out/courtyard.glb
run $hs bench out/courtyard.glb --repeat 1
run $hs trace out/courtyard.glb --kd hier-scan --lazy --view near --view far
run $hs render out/courtyard.glb --kd hier-scan --view far -o out/courtyard-far.png
run $hs render out/courtyard.glb --kd hier-scan --view far --heatmap -o out/courtyard-far-heat.png
run $hs check all --family courtyard --n 100k --quick
run $hs table1 --scene courtyard --n 500k
