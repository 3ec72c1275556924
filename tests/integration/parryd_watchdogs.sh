#!/bin/sh
# Every watchdog of parryd tripped on real processes (parryd, the EGM test robot, the CAN test
# peer), each checked by the state it reaches and the log line it leaves (the EGM watchdog is in
# parryd_intercept.sh):
#   * perception stalled: a tracked ball whose frames stop -> FAULT (perception-stalled);
#   * table invalid: the mapped table corrupted in place under parryd -> FAULT (table-invalid),
#     and clear-fault is refused while it stays corrupt;
#   * control-cycle overrun: a cycle budget below the cycle's real work -> FAULT (cycle-overrun);
#   * CAN: the PLC's enable brings BOOT to IDLE, EStop -> FAULT (estop), FaultReset clears it,
#     silence -> FAULT (can-enable-lost); heartbeat at 100 Hz with state and fault bits; a
#     throw-result frame per intercept decision; a required bus that is absent refuses the start,
#     an optional one runs without it;
#   * systemd: READY=1, WATCHDOG=1 while the control loop runs, STATUS=, STOPPING=1.
# Usage: tests/integration/parryd_watchdogs.sh BUILD_DIR
build=${1:-build}
. tests/integration/lib/parryd_env.sh
transitions() { grep -o 'state [A-Z]* -> [A-Z]* ([a-z-]*)' "$work/parryd.err"; }

# ---- perception stalled ----
tiny_cell "cycle_budget = 0.004
perception_timeout = 0.1"
mkfifo "$work/obs"
start_parryd --observations "$work/obs" --dev
start_robot run:600
check "perception: IDLE with EGM feedback" wait_for 5 state_is IDLE
echo "track 0" >"$work/obs"
check "perception: a track whose frames stop trips the watchdog" wait_for 2 state_is 'FAULT (fault: perception-stalled)'
check "perception: the log line is an error, TRACKING -> FAULT" \
    grep -q '^parryd\[[0-9]*\]: error state TRACKING -> FAULT (perception-stalled)' "$work/parryd.err"
stop "$parryd_pid"
stop "$robot_pid"

# ---- recovery: a fault mid-trajectory, cleared away from home: back home along the path ----
"$build/parry-table" query "$work/tiny.parry" --p0 8,0,0.55 --v0 -6,0,6 >"$work/query.txt"
check "recovery: the test throw has a trajectory in the table" grep -q 'goal q (rad)' "$work/query.txt"
start_parryd --observations "$work/obs" --dev
start_robot run:2000
check "recovery: IDLE" wait_for 5 state_is IDLE
echo "path 0 8 0 0.55 -6 0 6" >"$work/obs"
check "recovery: the intercept starts" wait_for 2 state_is EXECUTING
sleep 0.1
# The robot controller freezes mid-trajectory (the arm stands where it was): the EGM watchdog trips.
kill -STOP "$robot_pid"
sleep 0.3
kill -CONT "$robot_pid"
check "recovery: the EGM watchdog tripped mid-trajectory" wait_for 2 state_is 'FAULT (fault: egm-watchdog)'
check "recovery: clear-fault accepted once EGM is back" wait_for 3 sh -c "'$build/parryctl' --socket '$ctl_sock' clear-fault | grep -q 'clear-fault ok'"
check "recovery: BOOT away from home goes home along the path, then IDLE" wait_for 6 state_is IDLE
transitions | tail -n 3 >"$work/states.txt"
printf 'state FAULT -> BOOT (fault-cleared)\nstate BOOT -> RETURNING (recover-home)\nstate RETURNING -> IDLE (returned-home)\n' >"$work/expected.txt"
check "recovery: the transitions FAULT -> BOOT -> RETURNING (recover-home) -> IDLE" cmp -s "$work/states.txt" "$work/expected.txt"
check "recovery: no setpoint was clamped" test "$(status_value safety-clamps)" = 0
stop "$parryd_pid"
stop "$robot_pid"

# ---- table invalid: corrupted in place under the running parryd ----
tiny_cell "cycle_budget = 0.004
table_check_period = 0.2"
cp "$work/tiny.parry" "$work/live.parry"
table_file="$work/live.parry"
start_parryd --dev
start_robot run:700
check "table: IDLE with a valid table" wait_for 5 state_is IDLE
check "table: re-verified while running" wait_for 2 table_checks_at_least 2
size=$(wc -c <"$work/live.parry")
printf 'XXXXXXXX' | dd of="$work/live.parry" bs=1 seek=$(( size / 2 )) conv=notrunc 2>/dev/null
check "table: the corruption trips table-invalid" wait_for 2 state_is 'FAULT (fault: table-invalid)'
check "table: the log names the failed check" grep -q 'error table re-verification failed' "$work/parryd.err"
check "table: clear-fault is refused while the table stays corrupt" sh -c "'$build/parryctl' --socket '$ctl_sock' clear-fault | grep -q 'still: table-invalid'"
stop "$parryd_pid"
stop "$robot_pid"
table_file=

# ---- control-cycle overrun: a 1 us budget is below any real cycle's work ----
tiny_cell "cycle_budget = 0.000001"
start_parryd --dev
start_robot run:300
check "overrun: the first cycle with feedback overruns" wait_for 3 state_is 'FAULT (fault: cycle-overrun)'
check "overrun: the log line gives the work and the budget" grep -q 'error control cycle overrun: [0-9.]* ms of work, budget 0.001 ms' "$work/parryd.err"
check "overrun: counted" test "$(status_value cycle-overruns)" -ge 1
stop "$parryd_pid"
stop "$robot_pid"

# ---- CAN over the unix: test bus ----
tiny_cell "cycle_budget = 0.004" "[can]
interface = \"unix:$work/bus\"
required = true
enable_timeout = 0.1"
# PLC: enable 1.6 s, EStop 0.3 s, enable 0.4 s, FaultReset 0.1 s, enable 1.2 s, then silence.
"$build/tests/parryd_can" --peer --bus "$work/bus" --schedule enable:1600,estop:300,enable:400,reset:100,enable:1200,silence:600 \
    --out "$work/can.txt" >"$work/peer.out" 2>&1 &
peer_pid=$!
spawned="$spawned $peer_pid"
check "can: the PLC peer listens" wait_for 3 grep -q listening "$work/peer.out"
mkfifo "$work/obs2"
start_parryd --observations "$work/obs2" --dev
start_robot run:1100
check "can: the enable brings parryd to IDLE" wait_for 3 state_is IDLE
echo "path 0 8 0 0.55 6 0 6" >"$work/obs2"  # flying away: no tunnel, a throw-result all the same
check "can: EStop trips FAULT (estop)" wait_for 3 state_is 'FAULT (fault: estop)'
check "can: FaultReset clears it, back to IDLE" wait_for 3 state_is IDLE
check "can: the PLC going silent trips FAULT (can-enable-lost)" wait_for 4 state_is 'FAULT (fault: can-enable-lost)'
wait "$peer_pid" || true
stop "$parryd_pid"
stop "$robot_pid"
transitions >"$work/states.txt"
cat >"$work/expected.txt" <<'X'
state BOOT -> IDLE (boot-complete)
state IDLE -> TRACKING (ball-tracked)
state TRACKING -> IDLE (skip-no-tunnel)
state IDLE -> FAULT (estop)
state FAULT -> BOOT (fault-cleared)
state BOOT -> IDLE (boot-complete)
state IDLE -> FAULT (can-enable-lost)
X
check "can: the transitions, in order" cmp -s "$work/states.txt" "$work/expected.txt"
check "can: the EStop is logged as the PLC's" grep -q 'error CAN: PLC asserts EStop' "$work/parryd.err"
statuses=$(grep -c '^status ' "$work/can.txt")
# The peer saw parryd for about 4.2 s: 100 Hz is about 420 heartbeats (a loaded VM may lose a few).
check "can: heartbeat at 100 Hz ($statuses frames in ~4.2 s)" test "$statuses" -ge 350 -a "$statuses" -le 440
check "can: no malformed frame from parryd" sh -c "! grep -q '^bad' '$work/can.txt'"
check "can: heartbeat states ready, e-stop, fault (command timeout bit 0x20)" sh -c \
    "grep -q '^status ready 0 ' '$work/can.txt' && grep -q '^status e-stop 128 ' '$work/can.txt' && grep -q '^status fault 32 ' '$work/can.txt'"
check "can: heartbeat counter rolls 0..15 without gap" awk '$1 == "status" { if (seen && $4 != (last + 1) % 16) bad = 1; last = $4; seen = 1 } END { exit bad ? 1 : 0 }' "$work/can.txt"
check "can: one throw-result frame, outcome no-tunnel (1)" sh -c "test \$(grep -c '^result ' '$work/can.txt') -eq 1 && grep -q '^result 1 1 0 ' '$work/can.txt'"

# A required bus that is not there refuses the start; an optional one runs without it.
tiny_cell "cycle_budget = 0.004" "[can]
interface = \"unix:$work/no-bus\"
required = true"
rc=0
"$build/parryd" --cell "$work/cell.toml" --table "$work/tiny.parry" --socket "$ctl_sock" --dev >/dev/null 2>"$work/required.err" || rc=$?
check "can: a required bus that is absent refuses the start" sh -c "test $rc -eq 1 && grep -q 'CAN unix:$work/no-bus: cannot connect to the unix: test bus.*refusing to start' '$work/required.err'"
tiny_cell "cycle_budget = 0.004" "[can]
interface = \"can0\"
required = false"
start_parryd --dev
check "can: an optional bus that cannot open: parryd runs" wait_for 5 ctl status
check "can: ... and says why (no CAN in this kernel, or no can0)" grep -q 'warning CAN can0: .*running without the bus' "$work/parryd.err"
stop "$parryd_pid"

# ---- systemd notifications ----
tiny_cell
python3 - "$work/notify" "$work/notify.txt" <<'PY' &
import socket, sys
s = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
s.bind(sys.argv[1])
with open(sys.argv[2], "w") as out:
    while True:
        out.write(s.recv(4096).decode() + "\n")
        out.flush()
PY
notify_pid=$!
spawned="$spawned $notify_pid"
wait_for 3 test -S "$work/notify"
NOTIFY_SOCKET="$work/notify" WATCHDOG_USEC=100000 start_parryd --dev
start_robot run:250
check "systemd: READY=1 once the threads run" wait_for 5 grep -qx 'READY=1' "$work/notify.txt"
check "systemd: STATUS=IDLE" wait_for 3 grep -qx 'STATUS=IDLE' "$work/notify.txt"
check "systemd: WATCHDOG=1 every 50 ms while the control loop runs" wait_for 3 sh -c "test \$(grep -cx 'WATCHDOG=1' '$work/notify.txt') -ge 10"
stop "$parryd_pid"
check "systemd: STOPPING=1 on SIGTERM" wait_for 2 grep -qx 'STOPPING=1' "$work/notify.txt"
stop "$robot_pid"
echo "$pass checks passed"
