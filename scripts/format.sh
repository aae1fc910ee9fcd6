#!/usr/bin/env bash
# scripts/format.sh: clang-format (the repository's .clang-format) over
# every tracked .c/.h/.cpp/.hpp file.
#   scripts/format.sh           format the files in place
#   scripts/format.sh --check   change nothing; list the files that would
#                               change and exit 1 if there is any
# CLANG_FORMAT selects the binary (default clang-format; the style is tuned
# for clang-format 14, Debian 12's).
set -euo pipefail
cd "$(dirname "$0")/.."
cf=${CLANG_FORMAT:-clang-format}
check=0
case "${1:-}" in
    --check) check=1 ;;
    "") ;;
    *) echo "usage: scripts/format.sh [--check]" >&2; exit 2 ;;
esac
# --check exits 77 (ctest's skip, tests/style.cmake) where it cannot judge:
# no clang-format, another major version than the style was tuned for (14:
# others break lines differently), or no git checkout to list files from.
skip() { echo "format.sh: $*; not checked" >&2; exit 77; }
if ! command -v "$cf" >/dev/null; then
    [ $check = 1 ] && skip "$cf not found (apt-get install clang-format)"
    echo "format.sh: $cf not found (apt-get install clang-format)" >&2
    exit 2
fi
if [ $check = 1 ]; then
    ver=$("$cf" --version | grep -o 'version [0-9]*' | head -1 | cut -d' ' -f2)
    [ "$ver" = 14 ] || skip "clang-format ${ver:-?} found, the style is for clang-format 14"
    git rev-parse --is-inside-work-tree >/dev/null 2>&1 || skip "not a git checkout"
fi
mapfile -d '' files < <(git ls-files -z -- '*.c' '*.h' '*.cpp' '*.hpp')
[ ${#files[@]} -gt 0 ] || exit 0
if [ $check = 0 ]; then
    "$cf" -i --style=file -- "${files[@]}"
    exit 0
fi
bad=0
for f in "${files[@]}"; do
    if ! "$cf" --style=file -- "$f" | cmp -s - "$f"; then
        echo "would reformat: $f"
        bad=1
    fi
done
exit $bad
