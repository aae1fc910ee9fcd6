#!/usr/bin/env bash
# scripts/tree_hashes.sh: hashes of dumped k-d trees and of their work
# counters, for every generated family and every builder, eager and lazy
# (expanded all, and traced), with a few variations of seed, --a, --samples,
# --order, --dig and --sah; the lean program (counters compiled out) must
# dump the same trees. Used to prove that a refactoring changes no tree and
# no counter: run it on the old and the new build and diff the outputs.
#
#   scripts/tree_hashes.sh BUILDDIR [N] > hashes.txt
#
# BUILDDIR holds hiersah and hiersah-lean; N is the triangle count (20k).
# One line per case: "<case> tree=<sha256> counters=<sha256>" (times are
# removed from the JSON before hashing). Exit 1 when a build fails, or when
# a lean tree differs from the counting build's.
set -euo pipefail
bd=${1:?usage: tree_hashes.sh BUILDDIR [N]}
n=${2:-20k}
hs=$bd/hiersah
lean=$bd/hiersah-lean
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

families=$("$hs" gen --help 2>&1 | awk '/^families:/{f=1;next} f && NF {print $1}')
builders="sort sort-clip scan hier hier-scan"
notime() { sed -E 's/"(build_s|expand_s|trace_s|rays_per_s)":[-0-9.e+]+,?//g'; }
h() { sha256sum | cut -c1-16; }
status=0

one() { # case-name, then build options
    local name=$1; shift
    if ! "$hs" build "$@" --json --dump "$tmp/t.json" >"$tmp/c.json" 2>"$tmp/err"; then
        echo "$name FAILED: $(head -1 "$tmp/err")"
        status=1
        return
    fi
    local th ch
    th=$(h <"$tmp/t.json")
    ch=$(notime <"$tmp/c.json" | h)
    echo "$name tree=$th counters=$ch"
}

lean_check() { # case-name, then build options: lean tree == counting tree
    local name=$1; shift
    "$hs" build "$@" --dump "$tmp/a.json" >/dev/null 2>&1 || true
    "$lean" build "$@" --dump "$tmp/b.json" >/dev/null 2>&1 || true
    if cmp -s "$tmp/a.json" "$tmp/b.json"; then
        echo "$name lean=same"
    else
        echo "$name lean=DIFFERENT"
        status=1
    fi
}

trace_one() { # case-name, then trace options (lazy: counters of the rays' expansion)
    local name=$1; shift
    if ! "$hs" trace "$@" --res 48x32 --threads 1 --json >"$tmp/r.json" 2>"$tmp/err"; then
        echo "$name FAILED: $(head -1 "$tmp/err")"
        status=1
        return
    fi
    echo "$name traced=$(notime <"$tmp/r.json" | h)"
}

for f in $families; do
    for m in $builders; do
        base=(--family "$f" --n "$n" --kd "$m")
        one "$f/$m/eager" "${base[@]}"
        one "$f/$m/lazy-all" "${base[@]}" --lazy --expand-all
        trace_one "$f/$m/lazy-traced" "${base[@]}" --lazy
        lean_check "$f/$m" "${base[@]}"
    done
done
# Variations on a few families.
for f in courtyard city hard random; do
    for m in $builders; do
        base=(--family "$f" --n "$n" --kd "$m")
        one "$f/$m/seed3" "${base[@]}" --seed 3
        one "$f/$m/pbrt" "${base[@]}" --sah pbrt
    done
    for m in hier hier-scan; do
        base=(--family "$f" --n "$n" --kd "$m")
        one "$f/$m/a10" "${base[@]}" --a 10
        one "$f/$m/a500" "${base[@]}" --a 500
        one "$f/$m/area" "${base[@]}" --order area
        one "$f/$m/dig0" "${base[@]}" --dig 0
        one "$f/$m/a10-lazy-all" "${base[@]}" --a 10 --lazy --expand-all
    done
    for m in scan hier-scan; do
        base=(--family "$f" --n "$n" --kd "$m")
        one "$f/$m/samples8" "${base[@]}" --samples 8
        one "$f/$m/samples100" "${base[@]}" --samples 100
    done
done
exit $status
