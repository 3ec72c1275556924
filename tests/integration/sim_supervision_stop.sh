#!/bin/sh
# The physical simulated arm's supervision stop, end to end: the tiny cell with a tracking limit
# of 0.002 rad (the drives as in the cell, so the arm holds at home), parryd (--dev) and parry-sim
# run, its oracle aiming one throw at the arm. parryd's motion makes the servo lag beyond the
# limit, the simulated controller stops:
#   * parry-sim exits 3 and names the supervision error (joint, error, limit);
#   * its summary says CONTROLLER STOPPED;
#   * parryd saw the robot stop (motors off, EGM in error) and went to FAULT (robot-not-ready).
# (That the stopped arm is held, whatever the sensor sends: arm_dynamics_test.)
# Usage: tests/integration/sim_supervision_stop.sh BUILD_DIR
build=${1:-build}
. tests/integration/lib/parryd_env.sh

tiny_cell
sed -i 's|^tracking_limit = .*|tracking_limit = [0.002, 0.002, 0.002, 0.002, 0.002, 0.002]|' "$work/cell.toml"
check "the cell's tracking limit is tightened" grep -q '^tracking_limit = \[0.002' "$work/cell.toml"
mkfifo "$work/obs"
start_parryd --observations "$work/obs" --dev
check "parryd serves parryctl" wait_for 5 ctl status

sim_rc=0
$rt_peer "$build/parry-sim" run --cell "$work/cell.toml" --throws 3 --protocol sim --seed 3 \
    --oracle-fifo "$work/obs" --report "$work/report" >"$work/sim.out" 2>"$work/sim.err" || sim_rc=$?
cat "$work/sim.out" "$work/sim.err"
check "parry-sim exits 3 (the controller stopped), got $sim_rc" test "$sim_rc" -eq 3
check "  and names the supervision error" grep -q 'stopped: supervision: joint [1-6] tracking error .* beyond its limit 0.0020 rad' "$work/sim.err"
check "the summary says so" grep -q 'CONTROLLER STOPPED: supervision' "$work/sim.out"
check "parryd went to FAULT (robot-not-ready)" grep -q 'state [A-Z]* -> FAULT (robot-not-ready)' "$work/parryd.err"
check "parryd is in FAULT now" state_is FAULT
echo "sim_supervision_stop: $pass checks passed"
