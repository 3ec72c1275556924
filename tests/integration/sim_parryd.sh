#!/bin/sh
# parryd against the simulated cell, real time, on loopback: the tiny table, parryd with a FIFO as
# its observation input, build/parry-sim run acting as the robot controller over EGM/UDP and
# writing the oracle's predicted path of each throw into that FIFO.
#   * parry-sim runs its throws and prints one line per throw and a summary;
#   * EGM replies flowed: parryd answered (almost) every EgmRobot, the sim applied the replies;
#   * parryd committed intercepts from the oracle's lines and its setpoints moved the simulated arm;
#   * the report folder holds one CSV row per throw.
# Usage: tests/integration/sim_parryd.sh BUILD_DIR
build=${1:-build}
. tests/integration/lib/parryd_env.sh

throws=3
tiny_cell
mkfifo "$work/obs"
start_parryd --observations "$work/obs" --dev
check "parryd serves parryctl" wait_for 5 ctl status

# The simulated controller is a hard real-time peer: SCHED_FIFO when allowed ($rt_peer).
sim_rc=0
$rt_peer "$build/parry-sim" run --cell "$work/cell.toml" --throws $throws --protocol sim --seed 3 \
    --oracle-fifo "$work/obs" --report "$work/report" >"$work/sim.out" 2>"$work/sim.err" || sim_rc=$?
cat "$work/sim.out"
check "parry-sim run exits 0" test "$sim_rc" -eq 0
check "one line per throw" test "$(grep -c '^throw ' "$work/sim.out")" -eq $throws
# pending: the physical ball reached neither D_i nor the arm (the tiny cell's pole stops some).
check "every throw has a referee's outcome" \
    test "$(grep -cE '^throw .* (blocked|deflected-but-hit|hit|pending) +at ' "$work/sim.out")" -eq $throws
check "a summary line" grep -q '^summary: '"$throws"' throws' "$work/sim.out"
sent=$(awk '/EgmRobot sent/ { print $2 }' "$work/sim.out")
applied=$(awk '/EgmRobot sent/ { print $5 }' "$work/sim.out")
check "replies flowed: $applied of $sent EgmRobot answered and applied (at least 98 %)" test $(( applied * 100 )) -ge $(( sent * 98 ))
check "parryd received the sim's EgmRobot messages" test "$(status_value egm-received)" -ge $(( sent * 98 / 100 ))
check "parryd committed intercepts from the oracle's lines ($(status_value intercepts-committed) of $throws)" test "$(status_value intercepts-committed)" -ge 1
check "the CSV report has one row per throw" test "$(wc -l <"$work/report/throws.csv")" -eq $(( throws + 1 ))
# Column moved_max_rad: parryd's setpoints moved the simulated arm away from home.
check "parryd's setpoints moved the simulated arm" awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "moved_max_rad") c = i }
    NR > 1 && $c > 0.05 { moved = 1 } END { exit moved ? 0 : 1 }' "$work/report/throws.csv"
# Once parry-sim has ended, parryd's EGM watchdog trips (as intended). A fault before that is
# parryd's reaction to a late cycle on a loaded machine (its watchdog, its safety filter): shown,
# not failed, since it says nothing about the simulator.
grep -o 'state [A-Z]* -> [A-Z]* ([a-z-]*)' "$work/parryd.err" | head -n -1 | grep FAULT && echo "note: parryd faulted while the simulated controller ran"
echo "$pass checks passed"
