#!/bin/sh
# The pytest suite N times in a row with two CPU hogs beside it: the proof
# that no test depends on the machine being idle (docs/testing.md).
#
#   scripts/stress.sh [N] [pytest arguments...]     (default: 20 rounds, the whole suite)
#   scripts/stress.sh 20 tests/python/test_live.py tests/python/test_faults.py
#
# Each round's output goes to build/stress/round-K.log; one line per round
# says pass or FAIL (with the failed tests), the time and the load average.
# Exit status 0 when every round passed, 1 otherwise. Run from the top of
# the tree after 'make .venv/.installed test-c' (make test-stress does both).
set -u
rounds=${1:-20}
[ $# -gt 0 ] && shift
case $rounds in ''|*[!0-9]*) echo "stress.sh: N must be a whole number, not '$rounds'" >&2; exit 2;; esac
py=${VPY:-.venv/bin/python}
build=${ECOMPASS_C_BUILD:-build/host}
logs=build/stress
mkdir -p "$logs"

# The hogs: one busy loop per core of a 2-core machine, ended by their ids.
python3 -c 'while 1: pass' & hog1=$!
python3 -c 'while 1: pass' & hog2=$!
trap 'kill "$hog1" "$hog2" 2>/dev/null' EXIT
trap 'exit 130' INT TERM HUP

passed=0
failed=0
k=1
while [ "$k" -le "$rounds" ]; do
    log=$logs/round-$k.log
    start=$(date +%s)
    if ECOMPASS_C_BUILD=$build "$py" -m pytest -q -p no:cacheprovider -rf "$@" >"$log" 2>&1; then
        verdict=pass
        passed=$((passed + 1))
    else
        verdict="FAIL: $(grep -E '^(FAILED|ERROR) ' "$log" | cut -d' ' -f2 | tr '\n' ' ')"
        failed=$((failed + 1))
    fi
    load=$(cut -d' ' -f1-3 /proc/loadavg 2>/dev/null || echo "?")
    summary=$(tail -n 1 "$log")
    echo "round $k/$rounds: $verdict ($(( $(date +%s) - start )) s; load $load; $summary)"
    k=$((k + 1))
done
echo "stress: $rounds rounds, $passed passed, $failed failed (logs in $logs/)"
[ "$failed" -eq 0 ]
