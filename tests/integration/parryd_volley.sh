#!/bin/sh
# Several balls in a row, continuous mode, on real processes: parryd with the observation FIFO
# (paths naming their ball) and the EGM test robot.
#   * two balls 0.5 s apart: both get an intercept; the second's first motion starts from the
#     first's aim (next-ball), the arm goes home only after the second; one throw result each;
#   * a ball seen while the arm holds at the previous ball's aim is intercepted from there (HOLD ->
#     EXECUTING, next-ball), one seen while it returns home from the way home (RETURNING ->
#     EXECUTING, next-ball), not after reaching home; the pair's second ball goes EXECUTING ->
#     EXECUTING: the control module takes a second ball's aim in each of the three states;
#   * which ball: of two paths read at once the first D_i crossing gets the arm; one too late for
#     eq. (1) gives it to the other;
#   * every EgmRobot got one reply, no allocation on the loop threads after init.
# Usage: tests/integration/parryd_volley.sh BUILD_DIR
build=${1:-build}
. tests/integration/lib/parryd_env.sh
tiny_cell
mkfifo "$work/obs"
start_parryd --observations "$work/obs" --intercept-mode continuous --dev
hold_observations
start_robot run:4500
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

# A ball seen while the arm holds at the previous ball's aim, then one seen while it returns home
# (which takes about 0.3 s, time enough for parryctl's 50 ms polls to see RETURNING): each is
# intercepted from where the arm is.
echo "path 0 8 0 0.55 -6 0 6 ball 3" >&3
check "hold: the arm holds after ball 3" wait_for 4 state_is HOLD
echo "path 0 8 -0.4 0.55 -6 0.4 6 ball 4" >&3
check "hold: ball 4 committed" wait_for 3 sh -c "test \$('$build/parryctl' --socket '$work/ctl.sock' status | awk '\$1 == \"intercepts-committed\" { print \$2 }') = 4"
check "returning: the arm returns after ball 4" wait_for 4 state_is RETURNING
echo "path 0 8 0.4 0.55 -6 -0.4 6 ball 5" >&3
check "returning: balls 3 to 5 intercepted" wait_for 6 completed_is 5
states | tail -n +"$(($(wc -l <"$work/pair.txt") + 1))" >"$work/later.txt"
cat "$work/later.txt"
check "hold: ball 4's motion starts from ball 3's aim (HOLD -> EXECUTING, next-ball)" \
    grep -qx 'state HOLD -> EXECUTING (next-ball)' "$work/later.txt"
check "returning: ball 5's motion starts from the way home (RETURNING -> EXECUTING, next-ball)" \
    grep -qx 'state RETURNING -> EXECUTING (next-ball)' "$work/later.txt"
check "no return home between ball 3 and ball 5" \
    sh -c "test \$(grep -c 'RETURNING -> IDLE' '$work/later.txt') -eq 1 && tail -n 1 '$work/later.txt' | grep -q 'RETURNING -> IDLE'"
check "five intercepts committed, none skipped or faulted" \
    sh -c "test $(status_value intercepts-committed) = 5 && test $(status_value intercepts-skipped) = 0 && test $(status_value faults) = 0"

# Which ball: two lines read at once. Ball 6 seen 0.5 s ago crosses D_i first: it gets the arm,
# ball 7 follows from its aim. Then ball 8 seen 1 s ago is too late (eq. (1) fails from home),
# and ball 9, crossing later, gets the arm instead.
printf 'path 0 8 0 0.55 -6 0 6 ball 7\npath 0.5 8 0.4 0.55 -6 -0.4 6 ball 6\n' >&3
check "choice: balls 6 and 7 intercepted" wait_for 6 completed_is 7
check "choice: the first D_i crossing first (ball 6), then ball 7 from its aim" \
    sh -c "grep -o 'aim [0-9]* ([a-z-]*, ball [67],' '$work/parryd.err' | sed 's/aim [0-9]* //' | tr '\n' ' ' | grep -qx '(first, ball 6, (next-ball, ball 7, '"
too_late=$(status_value aims-too-late)
printf 'path 0 8 0 0.55 -6 0 6 ball 9\npath 1.0 8 0.4 0.55 -6 -0.4 6 ball 8\n' >&3
check "choice: ball 9 intercepted" wait_for 6 completed_is 8
check "choice: ball 8 too late, ball 9 aimed instead" \
    sh -c "test $(status_value aims-too-late) -gt $too_late && grep -q 'aim [0-9]* (first, ball 9,' '$work/parryd.err' && ! grep -q 'ball 8,' '$work/parryd.err'"
wait "$robot_pid" || true
sent=$(awk '{ print $2 }' "$work/robot.out")
matched=$(awk '{ print $4 }' "$work/robot.out")
late=$(awk '{ print $8 }' "$work/robot.out")
stale=$(status_value egm-stale-drained)
check "one reply per message ($sent sent, $stale stale, $matched + $late late received)" test $((matched + late)) -eq $((sent - stale))
check "no allocation on the loop threads after init" test "$(status_value allocations-after-init)" = 0
stop "$parryd_pid"
echo "$pass checks passed"
