#!/usr/bin/env bash
# test.sh: installs what is needed, then builds and runs every test suite in
# three configurations, all with -Werror:
#   build-release  gcc Release (-O2, NDEBUG)
#   build-debug    gcc Debug (-O1 -g, HS_ASSERT live, _GLIBCXX_ASSERTIONS,
#                  _FORTIFY_SOURCE)
#   build-asan     clang RelWithDebInfo with AddressSanitizer + UBSan
# Exit status non-zero if any build or test fails.
#   ./test.sh            all three configurations
#   ./test.sh quick      gcc Release only
set -euo pipefail
cd "$(dirname "$0")"
source scripts/setup.sh
if [ "${1:-}" = quick ]; then hs_setup gcc validator; else hs_setup gcc clang validator; fi

jobs=$(nproc 2>/dev/null || echo 2)
run_config() {
    local dir=$1; shift
    local t0=$SECONDS
    echo "== configure $dir: $*"
    cmake -S . -B "$dir" -DHS_WERROR=ON "$@" >"$dir.configure.log" 2>&1 || { cat "$dir.configure.log"; return 1; }
    echo "== build $dir"
    cmake --build "$dir" -j "$jobs" >"$dir.build.log" 2>&1 || { grep -E -A3 'error|warning' "$dir.build.log" | head -80; return 1; }
    echo "== test $dir"
    (cd "$dir" && ctest --output-on-failure -j "$jobs" -LE bench)
    echo "== $dir: $((SECONDS - t0)) s"
}

run_config build-release -DCMAKE_BUILD_TYPE=Release -DCMAKE_C_COMPILER=gcc -DCMAKE_CXX_COMPILER=g++
if [ "${1:-}" != quick ]; then
    run_config build-debug -DCMAKE_BUILD_TYPE=Debug -DCMAKE_C_COMPILER=gcc -DCMAKE_CXX_COMPILER=g++
    # Debian's llvm-14 installs the symbolizer under a versioned name only.
    if ! command -v llvm-symbolizer >/dev/null 2>&1 && [ -x /usr/bin/llvm-symbolizer-14 ]; then
        export ASAN_SYMBOLIZER_PATH=/usr/bin/llvm-symbolizer-14
    fi
    ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
        run_config build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHS_SANITIZE=ON \
                   -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++
fi
echo "== all tests passed"
