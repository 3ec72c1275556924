#!/bin/sh
# A CAN e-stop mid-throw, on real processes: the safety PLC (build/tests/parryd_can
# --peer on the unix: test bus), the EGM test robot behind parry-fault-proxy (no fault injected:
# it checks every setpoint parryd sends), parryd with an intercept under way. The PLC asserts
# EStop while parryd streams the trajectory; parryd must
#   * latch FAULT (estop) from EXECUTING, with its log line;
#   * stop commanding motion: hold the last setpoint (the proxy, told "motion forbidden" the
#     moment the EStop is sent, allows 25 replies = 100 ms for the frame to reach parryd, then
#     every setpoint must repeat the previous position), every setpoint within the joint,
#     velocity and acceleration limits throughout;
#   * stay latched when the PLC releases EStop, and clear only on the PLC's FaultReset: then back
#     home along the path (BOOT -> RETURNING (recover-home) -> IDLE).
#   FAULTS_MATRIX=FILE writes the can-estop section of the fault matrix (markdown) there
# Usage: tests/integration/parryd_estop.sh BUILD_DIR
build=${1:-build}
. tests/integration/lib/parryd_env.sh
transitions() { grep -o 'state [A-Z]* -> [A-Z]* ([a-z-]*)' "$work/parryd.err"; }
field() { echo "$1" | awk -v k="$2" '{ for (i = 1; i < NF; ++i) if ($i == k) { print $(i + 1); exit } }'; }

tiny_cell "cycle_budget = 0.004" "[can]
interface = \"unix:$work/bus\"
required = true
enable_timeout = 0.1"
source_port=$(free_port)
sed -i "s/^watchdog_cycles = 25$/&\nrobot_port = $source_port/" "$work/cell.toml"
parryd_port=$port
proxy_port=$(free_port)
# PLC: Enable until the test's signal (mid-throw), EStop 0.3 s, Enable 0.7 s (EStop released,
# no FaultReset: still latched), FaultReset 0.1 s, Enable.
"$build/tests/parryd_can" --peer --bus "$work/bus" --out "$work/can.txt" \
    --schedule enable-until-usr1:20000,estop:300,enable:700,reset:100,enable:4000 >"$work/peer.out" 2>&1 &
peer_pid=$!
spawned="$spawned $peer_pid"
check "the PLC peer listens" wait_for 3 grep -q listening "$work/peer.out"
"$build/parry-fault-proxy" proxy --listen "$proxy_port" --parryd "$parryd_port" --source-port "$source_port" \
    --cell "$work/cell.toml" --grace 25 --report "$work/proxy.txt" >"$work/proxy.out" 2>&1 &
proxy_pid=$!
spawned="$spawned $proxy_pid"
mkfifo "$work/obs"
start_parryd --observations "$work/obs" --dev
hold_observations
port=$proxy_port
start_robot run:5000
check "the PLC's enable brings parryd to IDLE" wait_for 5 state_is IDLE
echo "path 0 8 0 0.55 -6 0 6" >&3
check "the intercept starts" wait_for 3 state_is EXECUTING
sleep 0.1
# EStop now; from the same moment the proxy judges every setpoint as forbidden motion.
kill -USR1 "$proxy_pid"  # closes the report's segment before the EStop
kill -USR2 "$proxy_pid"
kill -USR1 "$peer_pid"
check "EStop mid-trajectory latches FAULT (estop)" wait_for 1 state_is 'FAULT (fault: estop)'
check "from EXECUTING, logged as the PLC's EStop" sh -c \
    "grep -q 'error state EXECUTING -> FAULT (estop)' '$work/parryd.err' && grep -q 'error CAN: PLC asserts EStop' '$work/parryd.err'"
sleep 0.6  # the PLC released EStop 0.3 s after asserting it, and sends no FaultReset yet
check "EStop released without FaultReset: still latched" state_is 'FAULT (fault: estop)'
kill -HUP "$proxy_pid"  # closes the e-stop's segment (and lifts the motion ban for the recovery)
check "the e-stop's segment is reported" wait_for 2 sh -c "test \$(grep -c '^segment ' '$work/proxy.txt') -ge 2"
seg=$(grep '^segment ' "$work/proxy.txt" | sed -n 2p)
checked=$(field "$seg" checked) violations=$(field "$seg" violations) moved=$(field "$seg" moved-forbidden)
check "after the EStop: $checked setpoints, $moved moved after the 100 ms grace, $violations violations" \
    test "$checked" -ge 100 -a "$violations" = 0 -a "$moved" = 0
check "FaultReset clears it: back home along the path, IDLE" wait_for 5 state_is IDLE
transitions | sed -n '/EXECUTING -> FAULT/,$p' >"$work/states.txt"
printf 'state EXECUTING -> FAULT (estop)\nstate FAULT -> BOOT (fault-cleared)\nstate BOOT -> RETURNING (recover-home)\nstate RETURNING -> IDLE (returned-home)\n' >"$work/expected.txt"
check "the transitions EXECUTING -> FAULT (estop) -> BOOT -> RETURNING (recover-home) -> IDLE" \
    cmp -s "$work/states.txt" "$work/expected.txt"
exec 3>&-
stop "$parryd_pid"
stop "$proxy_pid"
stop "$robot_pid"
check "every setpoint of the run within the limits (before, during and after the e-stop)" \
    sh -c "! grep '^segment ' '$work/proxy.txt' | awk '{ for (i = 1; i < NF; ++i) if (\$i == \"violations\" && \$(i + 1) != 0) print }' | grep -q ."
check "the PLC saw the heartbeat say e-stop" grep -q '^status e-stop ' "$work/can.txt"
total=$(grep '^segment ' "$work/proxy.txt" | awk '{ for (i = 1; i < NF; ++i) if ($i == "checked") s += $(i + 1) } END { print s }')
all_violations=$(grep '^segment ' "$work/proxy.txt" | awk '{ for (i = 1; i < NF; ++i) if ($i == "violations") s += $(i + 1) } END { print s }')
if [ -n "${FAULTS_MATRIX:-}" ]; then
    cat >"$work/section.md" <<X
## CAN e-stop mid-throw

Written by \`${PARRYD_INTERCEPT_MODE:+PARRYD_INTERCEPT_MODE=$PARRYD_INTERCEPT_MODE }FAULTS_MATRIX=$FAULTS_MATRIX sh tests/integration/parryd_estop.sh build\` ($(date -u +%Y-%m-%d), at $(git rev-parse --short HEAD 2>/dev/null || echo "an unknown commit")).
The safety PLC (\`parryd_can --peer\`, unix: test bus) asserts EStop 0.1 s into the intercept's trajectory;
parry-fault-proxy (no fault injected) checks every setpoint, and from the EStop on (after a grace of 25
replies, 100 ms) that each repeats the previous position. Required: FAULT (estop) from EXECUTING, the last
setpoint held, still latched once EStop is released, cleared only by the PLC's FaultReset, then home.

| fault | runs | blocks kept | safe hold | fault latched | setpoints checked (after the EStop) | moved after the grace | violations | cleared by |
|---|---|---|---|---|---|---|---|---|
| can-estop mid-throw | 1 | 0 | 0 | 1 (estop) | $total ($checked) | $moved | $all_violations | FaultReset -> BOOT -> RETURNING (recover-home) -> IDLE |
X
    matrix_section "$FAULTS_MATRIX" can-estop "$work/section.md"
    echo "wrote the can-estop section of $FAULTS_MATRIX"
fi
echo "$pass checks passed"
