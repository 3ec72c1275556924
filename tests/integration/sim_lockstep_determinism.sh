#!/bin/sh
# Lock-step determinism end to end: parry-sim run --lockstep publishes its simulated time in a
# clock page and parryd runs on it (--sim-clock, development mode), so two runs with the same seed
# (parry-bench e2e --lockstep, the oracle path) give the same throws, the same outcomes and the
# same intercepts, setpoint by setpoint:
#   * production mode refuses --sim-clock;
#   * two runs: identical throws.csv (but the wall-clock launch column), e2e.csv and streamed
#     setpoints (flight records);
#   * the runs did something worth comparing: parryd executed at least one intercept.
# Usage: tests/integration/sim_lockstep_determinism.sh BUILD_DIR
build=${1:-build}
. tests/integration/lib/parryd_env.sh

throws=4
tiny_cell
mkfifo "$work/obs"
refused=0
"$build/parryd" --cell "$work/cell.toml" --table "$work/tiny.parry" --socket "$work/refuse.sock" \
    --observations "$work/obs" --sim-clock /parry-clock-refused >"$work/refuse.out" 2>"$work/parryd.err" || refused=$?
check "production mode refuses --sim-clock (exit $refused)" test "$refused" -eq 1
check "  and says why" grep -q 'sim-clock.*only in development mode' "$work/parryd.err"

run() {
    "$build/parry-bench" e2e --build "$build" --cell "$work/cell.toml" --table "$work/tiny.parry" --throws $throws \
        --protocol sim --seed 11 --perception oracle --oracle-age 0.05 --lockstep --report "$work/$1" >"$work/$1.out" 2>&1
}
rc=0
run a || rc=$?
cat "$work/a.out"
check "first lock-step run exits 0" test "$rc" -eq 0
rc=0
run b || rc=$?
check "second lock-step run exits 0" test "$rc" -eq 0
cp "$work/a/parryd.log" "$work/parryd.err"  # what check prints on a failure
check "one row per throw" test "$(wc -l <"$work/a/e2e.csv")" -eq $(( throws + 1 ))
check "parryd executed an intercept" awk -F, 'NR > 1 && $9 == 1 { n++ } END { exit n > 0 ? 0 : 1 }' "$work/a/e2e.csv"
without_wall() {
    awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "launched_wall_s") c = i }
        { $c = ""; print }' "$1"
}
without_wall "$work/a/throws.csv" >"$work/a.throws"
without_wall "$work/b/throws.csv" >"$work/b.throws"
check "same throws and outcomes (throws.csv)" cmp "$work/a.throws" "$work/b.throws"
check "same fates and time budgets (e2e.csv)" cmp "$work/a/e2e.csv" "$work/b/e2e.csv"
# The setpoints parryd streamed along each intercept's trajectory (record lines "start" and
# "budget" give its window, in simulated time): the same in both runs. Outside that window a
# record's edges depend on when the logger thread opened and closed it, so they are left out.
setpoints() {
    for f in "$1"/records/*; do
        awk '$1 == "start" { s = $2 } $1 == "budget" { e = $5 }
             $1 == "setpoint" && s != "" && $2 >= s + 0.02 && $2 <= s + e - 0.02' "$f"
    done | sort
}
setpoints "$work/a" >"$work/a.setpoints"
setpoints "$work/b" >"$work/b.setpoints"
check "flight records written ($(wc -l <"$work/a.setpoints") setpoints)" test -s "$work/a.setpoints"
check "same setpoints, one by one" cmp "$work/a.setpoints" "$work/b.setpoints"
echo "sim_lockstep_determinism: $pass checks passed"
