#!/bin/sh
# The C layout check of make lint: clang-format (.clang-format) on the lines of
# C files changed since a base revision, the tree as it is left alone (a
# tree-wide reformat would touch every branch in flight; docs/testing.md).
#   scripts/check_format.sh [BASE]
# BASE: a revision (default: $BASE, else the merge base of HEAD with
# origin/main, else with main). The lines compared are those of the working
# tree that differ from BASE (committed or not). CLANG_FORMAT names the tool
# (default: clang-format of .venv, else on PATH). Exit 0 when every changed
# line is formatted, 1 with clang-format's diagnostics when one is not, 2 on
# a usage problem.
set -eu

cd "$(git rev-parse --show-toplevel)"

base=${1:-${BASE:-}}
if [ -z "$base" ]; then
    base=$(git merge-base HEAD origin/main 2>/dev/null || git merge-base HEAD main 2>/dev/null) || {
        echo "check_format: error: no base revision (give one: scripts/check_format.sh BASE)" >&2
        exit 2
    }
fi
git rev-parse --verify --quiet "$base^{commit}" >/dev/null || {
    echo "check_format: error: $base is not a revision" >&2
    exit 2
}

cf=${CLANG_FORMAT:-}
if [ -z "$cf" ]; then
    if [ -x .venv/bin/clang-format ]; then cf=.venv/bin/clang-format; else cf=clang-format; fi
fi
command -v "$cf" >/dev/null 2>&1 || {
    echo "check_format: error: $cf not found (pip install '.[lint]')" >&2
    exit 2
}

status=0
checked=0
# added, copied, modified or renamed C files, as they are in the working tree
files=$(git diff --name-only --diff-filter=ACMR "$base" -- '*.c' '*.h')
for f in $files; do
    [ -f "$f" ] || continue
    # the changed line ranges of the new file: "+start,count" of each hunk
    ranges=$(git diff -U0 "$base" -- "$f" | sed -n 's/^@@ -[0-9,]* +\([0-9,]*\) @@.*/\1/p')
    args=""
    for r in $ranges; do
        start=${r%%,*}
        case $r in *,*) count=${r#*,} ;; *) count=1 ;; esac
        [ "$count" -eq 0 ] && continue # a pure deletion: no line to check
        args="$args --lines=$start:$((start + count - 1))"
    done
    [ -n "$args" ] || continue
    checked=$((checked + 1))
    # shellcheck disable=SC2086 # $args is a list of options
    if ! "$cf" --style=file --dry-run --Werror $args "$f"; then
        status=1
    fi
done
if [ "$status" -ne 0 ]; then
    echo "check_format: changed C lines differ from .clang-format (see above);" \
        "clang-format -i --lines=A:B FILE applies it" >&2
else
    echo "check_format: $checked changed C file(s) since $(git rev-parse --short "$base"), formatted"
fi
exit "$status"
