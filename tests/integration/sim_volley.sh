#!/bin/sh
# parry-sim run's volleys from the command line, lock-step with the in-process scripted sensor
# (the kinematic arm, so no stop ends the run): bad volley options exit 2 naming the option before
# anything starts; a run of 3 volleys of 2 balls 0.5 s apart writes one throws.csv row per ball
# with its volley, index and interval, a summary per ball index, and the oracle's lines name their
# ball; the same run is the same on a second go.
# Usage: tests/integration/sim_volley.sh BUILD_DIR
build=${1:-build}
. tests/integration/lib/check.sh

sim="$build/parry-sim"
refused() {  # refused 'NAME' ARGS...: exit 2, stderr names NAME
    name=$1
    shift
    rc=0
    "$sim" run --scripted --kinematic "$@" >"$work/bad.out" 2>"$work/bad.err" || rc=$?
    [ "$rc" -eq 2 ] && grep -q -- "$name" "$work/bad.err" && ! grep -q '^throw' "$work/bad.out"
}
check "--volley 5 is refused (4 ball bodies)" refused "--volley '5'" --volley 5 --interval 0.5
check "--volley 0 is refused" refused "--volley '0'" --volley 0
check "--volley 2 without --interval is refused" refused "--interval" --volley 2
check "--interval without --volley is refused" refused "--volley K" --interval 0.5
check "a negative --interval is refused" refused "--interval '-0.5'" --volley 2 --interval -0.5
check "a negative --interval-jitter is refused" refused "--interval-jitter '-0.1'" --volley 2 --interval 0.5 \
    --interval-jitter -0.1
check "--interval-jitter beyond --interval less 0.1 s is refused" refused "--interval-jitter 0.5" --volley 2 \
    --interval 0.5 --interval-jitter 0.5
check "--volley with --idle is refused" refused "--idle" --volley 2 --interval 0.5 --idle 1

run() {
    "$sim" run --scripted --kinematic --throws 3 --volley 2 --interval 0.5 --protocol sim --seed 2 \
        --report "$1" >"$1.out" 2>&1
}
check "3 volleys of 2 run lock-step" run "$work/a"
rows=$(($(wc -l <"$work/a/throws.csv") - 1))
check "throws.csv has one row per ball ($rows of 6)" test "$rows" -eq 6
header=$(head -n 1 "$work/a/throws.csv")
check "  ending in volley, ball_index, interval_s" sh -c "echo '$header' | grep -q ',volley,ball_index,interval_s\$'"
# volley,ball_index,interval_s of each row: 0,0, then 0,1,0.5xx ...
tail -n +2 "$work/a/throws.csv" | awk -F, '{print $(NF-2) "," $(NF-1) "," $NF}' >"$work/places"
check "  the places 0,0 0,1 1,0 1,1 2,0 2,1, the first of each without an interval" sh -c \
    "awk -F, '{printf \"%s,%s%s \", \$1, \$2, (\$3 == \"\" ? \"\" : \"+\")}' '$work/places' | grep -qx '0,0 0,1+ 1,0 1,1+ 2,0 2,1+ '"
check "  and intervals of 0.500-0.504 s (launches on the 4 ms cycle)" sh -c \
    "awk -F, '\$3 != \"\" && (\$3 < 0.5 || \$3 >= 0.504) {bad = 1} END {exit bad}' '$work/places'"
check "the oracle's lines name balls 1-6" sh -c \
    "for n in 1 2 3 4 5 6; do grep -q \" ball \$n\\\"\" '$work/a/throws.csv' || exit 1; done"
check "the summary gives the block rate per ball index" grep -q 'blocked per ball (index 0-based, launch order): 0: [0-9]*/3 .* 1: [0-9]*/3' "$work/a.out"
check "the same run again" run "$work/b"
check "  gives the same outcomes, decisions and launch times" sh -c \
    "cut -d, -f1,15,16,56 '$work/a/throws.csv' >'$work/a.cut' && cut -d, -f1,15,16,56 '$work/b/throws.csv' | diff '$work/a.cut' -"
echo "sim_volley: $pass checks passed"
