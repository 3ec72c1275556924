#!/bin/sh
# EGM receive->reply latency of the whole daemon: a real parryd (control, logger threads; the
# tiny cell and its table) against the EGM test robot process on loopback, one EgmRobot every
# 4 ms for CYCLES cycles (default 100 000, 400 s). Prints the robot's view (send -> reply,
# matched/missing/late) and parryd's own (receive -> reply, from parryctl stats).
# Usage: tests/bench/parryd_egm_latency.sh BUILD_DIR [CYCLES]
build=${1:-build}
cycles=${2:-100000}
. tests/integration/lib/parryd_env.sh
tiny_cell
start_parryd --dev
start_robot "run:$cycles"
wait_for 5 ctl status || { echo "parryd did not start"; cat "$work/parryd.err"; exit 1; }
echo "parryd_egm_latency: $cycles cycles at 4 ms ($(( cycles * 4 / 1000 )) s) ..."
robot_rc=0
wait "$robot_pid" || robot_rc=$?
echo "robot (send -> reply, us): $(cat "$work/robot.out")"
ctl stats | grep -E '^(egm-receive-reply|cycle-work|egm-interval)' | sed 's/^/parryd: /'
ctl status | grep -E '^(egm-received|egm-replied|egm-stale-drained|egm-timeouts|cycle-overruns|allocations-after-init) ' | sed 's/^/parryd: /'
stop "$parryd_pid"
exit "$robot_rc"
