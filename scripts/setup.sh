#!/usr/bin/env bash
# scripts/setup.sh: installs what hiersah needs on Debian 12 (as root, or
# with sudo), then the optional offline glTF validator from npm.
# Sourced by run.sh and test.sh; safe to run again (installs only what is
# missing).
set -euo pipefail

HS_DEBS=(cmake make gcc g++ clang pkg-config
         libtinygltf-dev nlohmann-json3-dev libgeographiclib-dev
         libcgal-dev libgmp-dev libmpfr-dev libpng-dev libstb-dev
         gnuplot-nox assimp-testmodels)

hs_setup() {
    local missing=() p
    for p in "${HS_DEBS[@]}"; do
        dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
    done
    if ! command -v node >/dev/null 2>&1; then missing+=(nodejs npm); fi
    if [ ${#missing[@]} -gt 0 ]; then
        echo "setup: installing ${missing[*]}" >&2
        local SUDO=""
        [ "$(id -u)" -ne 0 ] && SUDO="sudo"
        $SUDO apt-get update -qq
        DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
    fi
    # The Khronos glTF validator (npm gltf-validator) for one test; optional:
    # that test is skipped, and says why, when it cannot be installed.
    if [ -f tools/package.json ] && [ ! -d tools/node_modules/gltf-validator ] && command -v npm >/dev/null 2>&1; then
        echo "setup: npm install --prefix tools (gltf-validator)" >&2
        npm install --prefix tools --no-audit --no-fund --loglevel=error >/dev/null 2>&1 ||
            echo "setup: warning: npm install failed; the validator test will be skipped" >&2
    fi
}
