#!/bin/sh
# Several balls in a row, continuous mode, on real processes: parryd with the observation FIFO
# (paths naming their ball) and the EGM test robot.
#   * two balls 0.5 s apart: both get an intercept; the second's first motion starts from the
#     first's aim (next-ball), the arm goes home only after the second; one throw result each;
#   * a ball seen while the arm returns home is intercepted from the way home (RETURNING ->
#     EXECUTING, next-ball), not after reaching home;
#   * every EgmRobot got one reply, no allocation on the loop threads after init.
# Usage: tests/integration/parryd_volley.sh BUILD_DIR
build=${1:-build}
. tests/integration/lib/parryd_env.sh
tiny_cell
mkfifo "$work/obs"
start_parryd --observations "$work/obs" --intercept-mode continuous --dev
hold_observations
start_robot run:2500
check "IDLE" wait_for 5 state_is IDLE
completed_is() { test "$(status_value intercepts-completed)" = "$1"; }
states() { grep -o 'state [A-Z]* -> [A-Z]* ([a-z-]*)' "$work/parryd.err"; }

# Two lobs from 8 m, 0.5 s apart, from two directions.
echo "path 0 8 0 0.55 -6 0 6 ball 1" >&3
sleep 0.5
echo "path 0 8 0.4 0.55 -6 -0.4 6 ball 2" >&3
check "pair: both balls intercepted" wait_for 6 completed_is 2
states >"$work/pair.txt"
cat "$work/pair.txt"
cat >"$work/expected.txt" <<'X'
state BOOT -> IDLE (boot-complete)
state IDLE -> TRACKING (ball-tracked)
state TRACKING -> EXECUTING (intercept-committed)
X
check "pair: the first ball is committed from home" sh -c "head -n 3 '$work/pair.txt' | cmp -s - '$work/expected.txt'"
# From the first ball's aim (EXECUTING or HOLD), never from home: one return, after the second.
check "pair: the second ball's motion starts from the first's (next-ball)" \
    grep -Eq '^state (EXECUTING|HOLD) -> EXECUTING \(next-ball\)$' "$work/pair.txt"
check "pair: the arm went home once, after the second ball" \
    sh -c "test \$(grep -c 'RETURNING -> IDLE' '$work/pair.txt') -eq 1 && tail -n 1 '$work/pair.txt' | grep -q 'RETURNING -> IDLE (returned-home)'"
check "pair: one intercept per ball, in order" \
    sh -c "grep -q 'intercept 1 completed (next-ball)' '$work/parryd.err' && grep -q 'intercept 2 completed (returned-home)' '$work/parryd.err'"
check "pair: the second ball's aim names its ball and the first's motion" grep -q 'aim 2 (next-ball, ball 2, from 1)' "$work/parryd.err"

# A ball seen while the arm returns: intercepted from the way home (which takes about 0.3 s, time
# enough for parryctl's 50 ms polls to see RETURNING and send ball 4).
echo "path 0 8 0 0.55 -6 0 6 ball 3" >&3
check "returning: the arm returns after ball 3" wait_for 4 state_is RETURNING
echo "path 0 8 -0.4 0.55 -6 0.4 6 ball 4" >&3
check "returning: ball 4 intercepted too" wait_for 6 completed_is 4
states | tail -n +"$(($(wc -l <"$work/pair.txt") + 1))" >"$work/returning.txt"
cat "$work/returning.txt"
check "returning: ball 4's motion starts from the way home (RETURNING -> EXECUTING, next-ball)" \
    grep -qx 'state RETURNING -> EXECUTING (next-ball)' "$work/returning.txt"
check "returning: no return home between ball 3 and ball 4" \
    sh -c "test \$(grep -c 'RETURNING -> IDLE' '$work/returning.txt') -eq 1 && tail -n 1 '$work/returning.txt' | grep -q 'RETURNING -> IDLE'"
check "four intercepts committed, none skipped or faulted" \
    sh -c "test $(status_value intercepts-committed) = 4 && test $(status_value intercepts-skipped) = 0 && test $(status_value faults) = 0"
wait "$robot_pid" || true
sent=$(awk '{ print $2 }' "$work/robot.out")
matched=$(awk '{ print $4 }' "$work/robot.out")
late=$(awk '{ print $8 }' "$work/robot.out")
stale=$(status_value egm-stale-drained)
check "one reply per message ($sent sent, $stale stale, $matched + $late late received)" test $((matched + late)) -eq $((sent - stale))
check "no allocation on the loop threads after init" test "$(status_value allocations-after-init)" = 0
stop "$parryd_pid"
echo "$pass checks passed"
