#!/bin/sh
# parryd end to end with real processes on loopback: the tiny table, parryd with a FIFO as its
# observation input, the EGM test robot process (build/tests/parryd_robot --robot) sending
# EgmRobot every 4 ms and following the setpoints, parryctl over the ctl socket.
#   * one intercept: IDLE -> TRACKING -> EXECUTING -> HOLD -> RETURNING -> IDLE, the replies move
#     to the trajectory's goal and come back home, a flight record is written;
#   * every EgmRobot got exactly one reply;
#   * EGM silence trips the watchdog into FAULT; clear-fault is refused while the robot is
#     silent and accepted once it is back; BOOT -> IDLE again;
#   * no allocation on the loop threads after init (and the guard does catch one: --alloc-probe);
#   * production mode without real-time privileges refuses to start, --dev warns and runs.
# Usage: tests/integration/parryd_intercept.sh BUILD_DIR
set -eu
build=${1:-build}
work=$(mktemp -d)
parryd_pid=
robot_pid=
cleanup() {
    [ -n "$robot_pid" ] && kill "$robot_pid" 2>/dev/null || true
    [ -n "$parryd_pid" ] && kill "$parryd_pid" 2>/dev/null || true
    rm -rf "$work"
}
trap cleanup EXIT
[ -n "${KEEP_WORK:-}" ] && trap "cp -r $work /tmp/parryd_keep; cleanup" EXIT
pass=0
check() {
    desc=$1
    shift
    if "$@"; then pass=$((pass + 1)); echo "ok   $desc"; else echo "FAIL $desc"; echo "--- parryd log"; cat "$work/parryd.err" 2>/dev/null; exit 1; fi
}
# wait_for SECONDS COMMAND...: polls every 50 ms until COMMAND succeeds.
wait_for() {
    limit=$(( $1 * 20 ))
    shift
    n=0
    until "$@" >/dev/null 2>&1; do
        n=$((n + 1))
        [ "$n" -ge "$limit" ] && return 1
        sleep 0.05
    done
}
ctl() { "$build/parryctl" --socket "$work/ctl.sock" "$@"; }
state_is() { ctl status | grep -q "^state $1"; }
status_value() { ctl status | awk -v k="$1" '$1 == k { print $2 }'; }

free_port() {
    python3 -c 'import socket; s=socket.socket(socket.AF_INET, socket.SOCK_DGRAM); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])' 2>/dev/null ||
        echo $(( 20000 + $$ % 20000 ))
}

# The tiny cell with its URDF path made absolute and an [egm] section on a free port.
port=$(free_port)
sed "s|^urdf = .*|urdf = \"$(pwd)/board/robots/irb1600_6_12.urdf\"|" tests/cells/tiny.toml >"$work/cell.toml"
printf '\n[egm]\nport = %s\nwatchdog_cycles = 25\n' "$port" >>"$work/cell.toml"
# Any valid table will do here: without INSAT detours it builds in seconds.
"$build/parry-table" build "$work/cell.toml" -o "$work/tiny.parry" --insat off >/dev/null
home=$(awk -F'[][]' '/^home *=/ { gsub(/ /, "", $2); print $2 }' "$work/cell.toml")

# A lob from 8 m in front (base frame), answered by the table with time to spare.
path="path 0 8 0 0.55 -6 0 6"
"$build/parry-table" query "$work/tiny.parry" --p0 8,0,0.55 --v0 -6,0,6 >"$work/query.txt"
check "the test throw has a trajectory in the table" grep -q 'goal q (rad)' "$work/query.txt"
goal=$(awk -F': ' '/goal q \(rad\)/ { print $2 }' "$work/query.txt")

mkfifo "$work/obs"
mkdir "$work/rec"
"$build/parryd" --cell "$work/cell.toml" --table "$work/tiny.parry" --observations "$work/obs" --record "$work/rec" \
    --socket "$work/ctl.sock" --dev >"$work/parryd.out" 2>"$work/parryd.err" &
parryd_pid=$!
check "parryd serves parryctl" wait_for 5 ctl status
check "parryd waits in BOOT before any EGM feedback" state_is BOOT

# robot: 3.2 s of messages, 0.5 s of silence, 2.4 s of messages
# The robot controller is a hard real-time peer: give the test robot SCHED_FIFO when allowed, so
# its own scheduling delays are not counted as parryd's missing replies.
rt_peer=
if command -v chrt >/dev/null 2>&1 && chrt -f 60 true 2>/dev/null; then rt_peer="chrt -f 60"; fi
$rt_peer "$build/tests/parryd_robot" --robot --port "$port" --home "$home" --schedule run:800,silence:500,run:600 \
    --out "$work/replies.txt" >"$work/robot.out" 2>&1 &
robot_pid=$!
check "at home with EGM feedback: IDLE" wait_for 3 state_is IDLE
echo "$path" >"$work/obs"
check "the intercept runs to completion" wait_for 4 sh -c "'$build/parryctl' --socket '$work/ctl.sock' status | grep -qx 'intercepts-completed 1'"
check "EGM silence trips the watchdog" wait_for 4 state_is FAULT
check "the fault cause is the EGM watchdog" sh -c "'$build/parryctl' --socket '$work/ctl.sock' status | grep -q '^state FAULT (fault: egm-watchdog)'"
check "clear-fault is refused while the robot is silent" sh -c "'$build/parryctl' --socket '$work/ctl.sock' clear-fault | grep -q 'clear-fault clear-refused (still: egm-watchdog)'"
check "clear-fault succeeds once EGM is back" wait_for 3 sh -c "'$build/parryctl' --socket '$work/ctl.sock' clear-fault | grep -q 'clear-fault ok'"
check "after clear-fault: back to IDLE" wait_for 2 state_is IDLE
ctl stats >"$work/stats.txt"
check "parryctl stats shows the receive->reply latency" grep -q '^egm-receive-reply' "$work/stats.txt"
robot_rc=0
wait "$robot_pid" || robot_rc=$?
robot_pid=
cat "$work/robot.out"
sent=$(awk '{ print $2 }' "$work/robot.out")
late=$(awk '{ print $8 }' "$work/robot.out")
stale=$(status_value egm-stale-drained)
check "the robot peer ran" test "$robot_rc" -eq 0
# Exactly one reply per message, independent of timing: parryd numbers its replies 1, 2, 3, ...;
# the robot received every number once, in order, and as many as the messages parryd acted on
# (all it received but those superseded in the same drain: newest wins).
check "parryd's replies are numbered 1..N without gap or repeat" awk '$1 == "reply" { if ($3 != NR) bad = 1 } END { exit bad ? 1 : 0 }' "$work/replies.txt"
# A reply that reached the robot after its next send is still a reply (the robot counts it as
# late/unmatched rather than pairing it with the wrong message).
matched=$(awk '{ print $4 }' "$work/robot.out")
check "one reply per message: received by the robot = sent - stale ($sent sent, $stale stale, $late late)" \
    test $(( matched + late )) -eq $(( sent - stale ))
check "parryd replied once to every message it acted on (received - stale = replied)" \
    test $(( $(status_value egm-received) - stale )) -eq "$(status_value egm-replied)"
# Timing sanity (loaded shared VM: a few late replies are scheduling, not protocol).
check "replies in the robot's cycle window: $late of $sent late (at most 1 %)" test $(( late * 100 )) -le "$sent"
check "no allocation on the loop threads after init (live count)" test "$(status_value allocations-after-init)" = 0

kill "$parryd_pid"
parryd_rc=0
wait "$parryd_pid" || parryd_rc=$?
parryd_pid=
check "parryd stops cleanly with 0 allocations after init" sh -c "test $parryd_rc -eq 0 && grep -q 'stopped: 0 allocations on loop threads after init' '$work/parryd.err'"

# The state log, in order, journald style.
grep -o 'state [A-Z]* -> [A-Z]* ([a-z-]*)' "$work/parryd.err" >"$work/states.txt"
cat >"$work/expected.txt" <<'X'
state BOOT -> IDLE (boot-complete)
state IDLE -> TRACKING (ball-tracked)
state TRACKING -> EXECUTING (intercept-committed)
state EXECUTING -> HOLD (trajectory-done)
state HOLD -> RETURNING (hold-elapsed)
state RETURNING -> IDLE (returned-home)
state IDLE -> FAULT (egm-watchdog)
state FAULT -> BOOT (fault-cleared)
state BOOT -> IDLE (boot-complete)
X
check "state log IDLE->TRACKING->EXECUTING->HOLD->RETURNING->IDLE, FAULT, cleared" sh -c "head -n 9 '$work/states.txt' | cmp -s - '$work/expected.txt'"
check "log lines are journald-friendly" sh -c "grep -v '^parryd: ' '$work/parryd.err' | grep -qv '^parryd\[[0-9]*\]: \(info\|notice\|warning\|error\) ' && exit 1 || true"
check "the watchdog line is an error" grep -q '^parryd\[[0-9]*\]: error state IDLE -> FAULT (egm-watchdog)' "$work/parryd.err"

# The replies: from home to the goal of the trajectory and back home.
check "replies move to the trajectory's goal" awk -v goal="$goal" -v tol=0.05 '
    BEGIN { n = split(goal, g, " "); for (i = 1; i <= n; i++) g[i] = g[i] * 180 / 3.141592653589793 }
    $1 == "reply" { d = 0; for (i = 1; i <= 6; i++) { e = $(3 + i) - g[i]; if (e < 0) e = -e; if (e > d) d = e } if (d < tol) hit = 1 }
    END { exit hit ? 0 : 1 }' "$work/replies.txt"
check "replies start and end at home" awk -v home="$home" '
    BEGIN { split(home, h, ","); for (i = 1; i <= 6; i++) h[i] = h[i] * 180 / 3.141592653589793 }
    function at_home(   i, e) { for (i = 1; i <= 6; i++) { e = $(3 + i) - h[i]; if (e < 0) e = -e; if (e > 1e-3) return 0 } return 1 }
    $1 == "reply" { n++; if (n == 1 && !at_home()) bad = 1; last = at_home() }
    END { exit (!bad && last) ? 0 : 1 }' "$work/replies.txt"
# Speed limits of the tiny cell (150 160 170 320 400 450 deg/s): no step between two replies is
# larger than two 4 ms cycles at the limit (the robot's own send jitter stays far below that).
check "consecutive setpoints stay within the speed limits" awk '
    BEGIN { split("150 160 170 320 400 450", v, " ") }
    $1 == "reply" { if (seen) for (i = 1; i <= 6; i++) { e = $(3 + i) - p[i]; if (e < 0) e = -e; if (e > v[i] * 0.008) bad = 1 } for (i = 1; i <= 6; i++) p[i] = $(3 + i); seen = 1 }
    END { exit bad ? 1 : 0 }' "$work/replies.txt"
check "a flight record was written for the intercept" sh -c "grep -q '^outcome completed' '$work/rec/intercept-0001.txt' && test \$(grep -c '^setpoint' '$work/rec/intercept-0001.txt') -gt 100"

# The allocation guard does catch an allocation on a loop thread.
"$build/parryd" --cell "$work/cell.toml" --table "$work/tiny.parry" --socket "$work/ctl2.sock" --dev --alloc-probe \
    >/dev/null 2>"$work/probe.err" &
probe_pid=$!
wait_for 5 ctl --socket "$work/ctl2.sock" status || true
kill "$probe_pid"
probe_rc=0
wait "$probe_pid" || probe_rc=$?
check "an allocation after init on a loop thread fails parryd (exit 3)" sh -c "test $probe_rc -eq 3 && grep -q 'allocations on loop threads after init' '$work/probe.err'"

# Real-time privileges: without CAP_SYS_NICE / CAP_IPC_LOCK (and no rlimits) production refuses.
if command -v setpriv >/dev/null 2>&1 && [ "$(id -u)" -eq 0 ]; then
    unpriv="setpriv --inh-caps=-all --bounding-set=-sys_nice,-ipc_lock --"
    if prlimit --memlock=0:0 --rtprio=0:0 $unpriv true 2>/dev/null; then
        rc=0
        prlimit --memlock=0:0 --rtprio=0:0 $unpriv "$build/parryd" --cell "$work/cell.toml" --table "$work/tiny.parry" \
            --socket "$work/ctl3.sock" >/dev/null 2>"$work/prod.err" || rc=$?
        check "production mode without privileges refuses to start" sh -c "test $rc -eq 1 && grep -q 'refusing to start' '$work/prod.err'"
        prlimit --memlock=0:0 --rtprio=0:0 $unpriv "$build/parryd" --cell "$work/cell.toml" --table "$work/tiny.parry" \
            --socket "$work/ctl3.sock" --dev >/dev/null 2>"$work/dev.err" &
        dev_pid=$!
        wait_for 5 ctl --socket "$work/ctl3.sock" status || true
        kill "$dev_pid"
        rc=0
        wait "$dev_pid" || rc=$?
        check "--dev without privileges warns and runs" sh -c "test $rc -eq 0 && grep -q 'warning .*(--dev)' '$work/dev.err'"
    else
        echo "skip privilege checks: prlimit/setpriv not usable here"
    fi
fi
echo "$pass checks passed"
