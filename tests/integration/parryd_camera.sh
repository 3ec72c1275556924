#!/bin/sh
# parryd seeing the ball itself: a throw rendered by the simulated stereo camera (parry-sim
# camera --record), replayed to parryd at its recorded timestamps through [camera] source =
# "replay"; parryd's perception thread detects the ball in every frame, fits its flight, commits
# a tunnel and hands the intercept to the control thread, with the EGM test robot as the arm.
#   * the commit comes from the camera fit and names its cells and trajectory;
#   * the control thread acts on it (TRACKING -> EXECUTING or a logged skip);
#   * frame-processing and fit timings are counted; no allocation after init;
#   * parryctl status counts the commit by its criterion, and as would-miss when the track's
#     end log line says the refined prediction passes outside the committed trajectory's plate;
#     it counts the ball's one confirmed track (the board's distractors confirm none);
#   * live: parry-sim camera --shm renders a throw in real time into the shared memory parryd
#     reads, and is killed mid-throw (the camera unplugged): parryd logs the lost frames and the
#     lost track, stays up, and never reports a fault other than perception-stalled.
# Usage: tests/integration/parryd_camera.sh BUILD_DIR
build=${1:-build}
. tests/integration/lib/parryd_env.sh

# The camera as board/sim/cell.toml has it (its calibration file made absolute), first for the
# recorder, then for parryd replaying the recording.
camera=$(awk '/^\[camera\]/ { on = 1 } /^\[can\]/ { on = 0 } on' board/sim/cell.toml |
    sed "s|^calibration = \"|calibration = \"$(pwd)/board/sim/|")
tiny_cell "cycle_budget = 0.004" "$camera"
"$build/parry-sim" camera --cell "$work/cell.toml" --record "$work/throw.rec" --seed 4 --truth "$work/truth.csv" \
    >"$work/record.out" 2>&1
check "a throw was recorded" test -s "$work/throw.rec"
sed -i "s|^source = \"shm\"|source = \"replay\"\nreplay_path = \"$work/throw.rec\"|" "$work/cell.toml"

start_robot run:1500
start_parryd --dev
check "parryd reaches IDLE" wait_for 5 state_is IDLE
check "the camera fit commits an intercept" wait_for 5 grep -q 'prediction 1: trajectory: camera fit: [0-9]* frames, [a-z]* commit, cells [0-9]*/[0-9]* trajectory [0-9]*' "$work/parryd.err"
check "the control thread acts on it" wait_for 3 grep -qE 'state TRACKING -> (EXECUTING|IDLE)' "$work/parryd.err"
check "the recording plays to its end" wait_for 5 grep -q 'camera: end-of-stream' "$work/parryd.err"
ctl stats >"$work/stats.txt"
frames=$(( $(wc -l <"$work/truth.csv") - 1 ))
check "every recorded frame was processed, the ball fitted in most ($frames frames)" sh -c \
    "awk -v n=$frames '\$1 == \"frame-processing\" && \$2 == n { f = 1 } \$1 == \"fit\" && \$2 >= n / 2 { g = 1 } END { exit (f && g) ? 0 : 1 }' '$work/stats.txt'"
check "no allocation on the loop threads after init" test "$(status_value allocations-after-init)" = 0
check "the track ends after the recording" wait_for 2 grep -q 'track lost' "$work/parryd.err"
ctl status >"$work/status.txt"
check "parryctl status counts the one commit by its criterion" sh -c \
    "awk '\$1 ~ /^commits-(confident|covers|deadline|last-view)\$/ { n++; s += \$2 } END { exit (n == 4 && s == 1) ? 0 : 1 }' '$work/status.txt'"
misses=$(grep -c "track lost.*the refined path misses the plate" "$work/parryd.err" || true)
check "and counts it would-miss as the track-end log line says ($misses)" \
    test "$(awk '$1 == "commits-would-miss" { print $2 }' "$work/status.txt")" = "$misses"
check "parryctl status: the ball's one confirmed track, none live after the recording" sh -c \
    "grep -qx 'tracks-confirmed 1' '$work/status.txt' && grep -qx 'tracks-live 0' '$work/status.txt' && ! grep -q '^track ' '$work/status.txt'"
grep -E '^(commits|tracks)-' "$work/status.txt" | sed 's/^/    /'
grep -E 'camera fit|TRACKING ->|track lost' "$work/parryd.err" | sed 's/^/    /'
stop "$parryd_pid"
stop "$robot_pid"

# ---- live shared memory, the camera unplugged mid-throw ----
shm="/parry-test-camera-$$"
sed -i -e "s|^source = \"replay\"|source = \"shm\"|" -e "/^replay_path = /d" -e "s|^shm_name = .*|shm_name = \"$shm\"|" "$work/cell.toml"
start_robot run:1500
"$build/parry-sim" camera --cell "$work/cell.toml" --shm --seed 4 >"$work/live.out" 2>&1 &
sim_pid=$!
spawned="$spawned $sim_pid"
check "live: the simulated camera publishes" wait_for 3 test -e "/dev/shm$shm"
start_parryd --dev
check "live: parryd reads the camera's shared memory" wait_for 3 grep -q 'perception (camera)' "$work/parryd.err"
check "live: the ball is tracked" wait_for 2 grep -q 'state IDLE -> TRACKING (ball-tracked)' "$work/parryd.err"
kill -9 "$sim_pid" 2>/dev/null || true
check "live: the lost frames end the track with a log line" wait_for 3 grep -qE 'track lost \((no frames|no-ball)\)|FAULT \(perception-stalled\)' "$work/parryd.err"
check "live: parryd is still up and answering" wait_for 1 ctl status
check "live: no fault but perception-stalled" sh -c "! grep -E 'FAULT \(' '$work/parryd.err' | grep -qv perception-stalled"
grep -E 'camera|track lost|FAULT' "$work/parryd.err" | sed 's/^/    /'
stop "$parryd_pid"
stop "$robot_pid"
rm -f "/dev/shm$shm"
echo "$pass checks passed"
