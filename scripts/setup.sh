#!/usr/bin/env bash
# scripts/setup.sh: installs what hiersah needs on Debian 12 (as root, or
# with sudo), then the optional offline glTF validator from npm.
# Sourced by run.sh and test.sh; safe to run again (installs only what is
# missing). Packages are installed with --no-install-recommends, so every
# package a configuration needs is named here, Recommends included (a
# debootstrap --variant=minbase root has nothing beyond Priority: required).
#
#   hs_setup PART...   PART is one of
#     gcc        the gcc Release and Debug configurations (and run.sh)
#     clang      the clang ASan/UBSan configuration
#     validator  the Khronos glTF validator test (nodejs, npm, npm package)
# The README's set-up section lists the same packages and why.
set -euo pipefail

# Build tools and the libraries of the modules (every configuration);
# libjansson-dev parses record files (analysis/jsonl_in.c, report.c);
# parallel (GNU parallel) runs `sweep --emit-jobs` in test_sweep_grid.
HS_DEBS_COMMON=(cmake make pkg-config
                libtinygltf-dev nlohmann-json3-dev libgeographiclib-dev
                libcgal-dev libgmp-dev libmpfr-dev libpng-dev libstb-dev
                gnuplot-nox assimp-testmodels libjansson-dev parallel)
HS_DEBS_GCC=(gcc g++)
# clang's sanitizer runtimes (libclang_rt.asan, .ubsan) are in
# libclang-rt-14-dev, only a Recommends of clang; llvm-14 brings
# llvm-symbolizer-14, which turns sanitizer stack traces into file:line.
HS_DEBS_CLANG=(clang libclang-rt-14-dev llvm-14)
# Debian's nodejs uses the system CA store (ca-certificates, a Recommends)
# for npm's HTTPS downloads.
HS_DEBS_VALIDATOR=(ca-certificates)

hs_setup() {
    local parts=("$@") want=() missing=() p part
    [ ${#parts[@]} -eq 0 ] && parts=(gcc clang validator)
    want=("${HS_DEBS_COMMON[@]}")
    for part in "${parts[@]}"; do
        case $part in
            gcc) want+=("${HS_DEBS_GCC[@]}") ;;
            clang) want+=("${HS_DEBS_CLANG[@]}") ;;
            validator) want+=("${HS_DEBS_VALIDATOR[@]}") ;;
            *) echo "setup: unknown part '$part' (gcc, clang, validator)" >&2; return 2 ;;
        esac
    done
    for p in "${want[@]}"; do
        dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
    done
    local validator=0
    for part in "${parts[@]}"; do [ "$part" = validator ] && validator=1; done
    # node/npm may come from elsewhere than Debian: look for the commands.
    if [ $validator = 1 ]; then
        command -v node >/dev/null 2>&1 || missing+=(nodejs)
        command -v npm >/dev/null 2>&1 || missing+=(npm)
    fi
    if [ ${#missing[@]} -gt 0 ]; then
        echo "setup: installing ${missing[*]}" >&2
        local SUDO=""
        [ "$(id -u)" -ne 0 ] && SUDO="sudo"
        $SUDO apt-get update -qq
        DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
    fi
    # The Khronos glTF validator (npm gltf-validator) for the validator tests;
    # optional: those tests are skipped, and say why, when it cannot be installed.
    if [ $validator = 1 ] && [ -f tools/package.json ] && [ ! -d tools/node_modules/gltf-validator ] &&
        command -v npm >/dev/null 2>&1; then
        echo "setup: npm install --prefix tools (gltf-validator)" >&2
        npm install --prefix tools --no-audit --no-fund --loglevel=error >/dev/null 2>&1 ||
            echo "setup: warning: npm install failed; the validator tests will be skipped" >&2
    fi
}
