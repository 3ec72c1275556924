#!/bin/sh
# Volleys end to end (parry-bench e2e: parry-sim and parryd as real processes, the tiny test cell,
# the sim protocol, the oracle path, lock-step): 3 volleys of 2 balls 0.5 s apart +- 0.3 s give
# one e2e.csv row per ball with its volley, index and interval, e2e.txt's block rate per ball
# index and per interval bin beside the ceiling, and both volley charts; contradictory volley
# options are refused before parryd starts.
# Usage: tests/integration/e2e_volley.sh BUILD_DIR
build=${1:-build}
. tests/integration/lib/parryd_env.sh

tiny_cell
rc=0
"$build/parry-bench" e2e --build "$build" --cell "$work/cell.toml" --table "$work/tiny.parry" --volley 2 \
    >"$work/bad.out" 2>&1 || rc=$?
check "--volley 2 without --interval exits 2" test "$rc" -eq 2
check "  naming --interval, before parryd starts" sh -c "grep -q -- '--interval' '$work/bad.out' && ! grep -q '^e2e:' '$work/bad.out'"
rc=0
"$build/parry-bench" e2e --build "$build" --cell "$work/cell.toml" --table "$work/tiny.parry" --throws 3 \
    --volley 2 --interval 0.5 --interval-jitter 0.3 --protocol sim --seed 1 --perception oracle --lockstep \
    --report "$work/run" >"$work/run.out" 2>&1 || rc=$?
cp "$work/run/parryd.log" "$work/parryd.err" 2>/dev/null
check "the lock-step volley run exits 0" sh -c "test $rc -eq 0 || { cat '$work/run.out'; exit 1; }"
rows=$(($(wc -l <"$work/run/e2e.csv") - 1))
check "e2e.csv has one row per ball ($rows of 6)" test "$rows" -eq 6
check "  ending in volley, ball_index, interval_s" sh -c "head -n 1 '$work/run/e2e.csv' | grep -q ',volley,ball_index,interval_s\$'"
tail -n +2 "$work/run/e2e.csv" | awk -F, '{printf "%s,%s%s ", $(NF-2), $(NF-1), ($NF == "" ? "" : "+")}' >"$work/places"
check "  the places 0,0 0,1 1,0 1,1 2,0 2,1, the first of each without an interval" grep -qx '0,0 0,1+ 1,0 1,1+ 2,0 2,1+ ' "$work/places"
check "e2e.txt gives the block rate per ball index beside the ceiling" sh -c \
    "grep -A2 'block rate per ball index' '$work/run/e2e.txt' | grep -Eq '^ +1 +3 balls +blocked +[0-9.]+ % +ceiling +[0-9.]+ %'"
check "  and against the interval" grep -q 'block rate against the interval to the previous ball' "$work/run/e2e.txt"
for chart in block-rate-vs-ball-index block-rate-vs-interval; do
    check "the chart $chart" test -s "$work/run/$chart.png"
done
echo "e2e_volley: $pass checks passed"
