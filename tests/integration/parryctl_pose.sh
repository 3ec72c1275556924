#!/bin/sh
# `parryctl pose`, how a user captures the robot poses of a hand-eye calibration: parryd against
# the EGM test robot holding its home pose; the line printed is the flange's pose from the
# measured joints (the same line `parry-sim camera --board` writes for that joint vector), and
# without fresh feedback (before the robot talks, or once it stopped) it refuses with a reason.
# Usage: tests/integration/parryctl_pose.sh BUILD_DIR
build=${1:-build}
. tests/integration/lib/parryd_env.sh

tiny_cell
mkfifo "$work/obs"
start_parryd --observations "$work/obs" --dev
hold_observations
ctl pose >"$work/none.out" 2>"$work/none.err" && none_rc=0 || none_rc=$?
check "before any EGM feedback: refused (exit 1), saying so" \
    sh -c "[ $none_rc -eq 1 ] && grep -q 'no EGM feedback yet' '$work/none.err' && [ ! -s '$work/none.out' ]"

start_robot run:3000
check "IDLE with EGM feedback" wait_for 5 state_is IDLE
ctl pose board-01.png >"$work/pose.out" 2>"$work/pose.err"
check "pose prints one poses-file line labelled with the image" grep -q '^board-01.png ' "$work/pose.out"
check "... and the joints on stderr" grep -q 'joints \[deg\]' "$work/pose.err"
# The reference: the same joints through parry-sim's writer of the poses file.
echo "$home" | tr ',' ' ' >"$work/joints.txt"
"$build/parry-sim" camera --board chessboard:7x6:0.04 --poses "$work/joints.txt" --out "$work/ref" >/dev/null
grep '^board-01.png ' "$work/ref/poses.txt" >"$work/ref.line"
close() {  # the two lines agree within 0.001 mm and 1e-8 of the quaternion (EGM carries degrees)
    awk 'NR == FNR { for (i = 2; i <= 8; i++) a[i] = $i; next }
         { for (i = 2; i <= 8; i++) { d = $i - a[i]; if (d < 0) d = -d; if (d > (i <= 4 ? 1e-3 : 1e-8)) bad = 1 } }
         END { exit bad }' "$work/ref.line" "$work/pose.out"
}
check "the pose is the flange's at the robot's home (forward kinematics of the measured joints)" close

kill -STOP "$robot_pid"
sleep 0.7
ctl pose >"$work/stale.out" 2>"$work/stale.err" && stale_rc=0 || stale_rc=$?
kill -CONT "$robot_pid"
check "feedback older than 0.5 s: refused (exit 1), saying the EGM session stopped" \
    sh -c "[ $stale_rc -eq 1 ] && grep -q 'EGM session has stopped' '$work/stale.err'"
stop "$parryd_pid"
stop "$robot_pid"
echo "$pass checks passed"
