#!/bin/sh
# parryd --record-frames: a track seen by parryd through the simulated camera's shared memory
# (parry-sim camera --lockstep: parryd takes every frame) is written after the track to
# DIR/track-0001.rec, and that recording replayed through parryd ([camera] source = "replay")
# makes the same commit. Compared, between the live run and the replay:
#   * the perception's commit line: frames fitted, commit criterion, outer/inner cells,
#     trajectory id and ball-at-shield time (`prediction 1: ... camera fit: ...`), all functions
#     of the frames and their capture times alone;
#   * the recordings themselves: parryd's file is byte for byte the simulator's own --record of
#     the track, and the replay, recorded again, gives the same bytes once more.
# The control thread's decision on the commit (eq. (1), the transition out of TRACKING) is printed
# but not compared: it adds the measured T_d and T_p, which a replay cannot reproduce (a lock-step
# simulator renders slower than real time, so the live T_d is longer), and this throw's slack is
# a few ms either way.
# Both runs: no allocation on the loop threads after init (parryctl status, and the exit line).
# Then the failures: an unusable DIR (a warning at start, a counted failure per track) and a
# file-size limit as a full disk does to write() (a counted failure, no part file left, parryd up).
# Usage: tests/integration/parryd_record_frames.sh BUILD_DIR
build=${1:-build}
. tests/integration/lib/parryd_env.sh

shm="/parry-test-record-$$"
camera=$(awk '/^\[camera\]/ { on = 1 } /^\[can\]/ { on = 0 } on' board/sim/cell.toml |
    sed -e "s|^calibration = \"|calibration = \"$(pwd)/board/sim/|" -e "s|^shm_name = .*|shm_name = \"$shm\"|" \
        -e "s|^lockstep = .*|lockstep = true|")
tiny_cell "cycle_budget = 0.004" "$camera"
cp "$work/cell.toml" "$work/live.toml"
mkdir "$work/live" "$work/again"

# From parryd's log: the perception's commit line, and the control thread's decision on it.
commit_line() { sed -n 's/.*\(prediction 1: .*camera fit: .* ball-at-shield=[-0-9.]* s\).*/\1/p' "$work/parryd.err" | head -1; }
decision() { sed -n 's/.*state TRACKING -> \([A-Z]* ([a-z-]*)\).* slack=\([-0-9.]* s\).*/\1, slack \2/p' "$work/parryd.err" | head -1; }
finished_cleanly() { test "$stopped_rc" -eq 0 && grep -q 'stopped: 0 allocations on loop threads after init' "$work/parryd.err"; }

# ---- live: the simulated camera in lock-step, parryd recording ----
start_robot run:6000
start_parryd --dev --intercept-mode commit-once --record-frames "$work/live" --record-seconds 2
check "parryd reaches IDLE, recording" wait_for 5 state_is IDLE
check "it names the ring it allocated" grep -q "recording tracks to $work/live (from track-0001.rec): a ring of 200 frames" "$work/parryd.err"
"$build/parry-sim" camera --cell "$work/cell.toml" --lockstep --seed 4 --record "$work/sim.rec" --truth "$work/truth.csv" \
    >"$work/sim.out" 2>&1
frames=$(( $(wc -l <"$work/truth.csv") - 1 ))
check "the camera fit commits" grep -q 'prediction 1: trajectory: camera fit:' "$work/parryd.err"
check "after the track the recorder writes it" wait_for 10 grep -q "recording track-0001.rec: $frames frames, sequence 1..$frames" "$work/parryd.err"
check "parryd's recording is the simulator's own, byte for byte ($frames frames)" cmp "$work/sim.rec" "$work/live/track-0001.rec"
check "no part file is left" test "$(ls "$work/live")" = "track-0001.rec"
ctl status >"$work/status.txt"
value() { awk -v k="$1" '$1 == k { print $2 }' "$work/status.txt"; }
check "parryctl status: $frames frames, 1 track, no failure, none lost or missed" test \
    "$(value record-frames) $(value record-tracks) $(value record-write-failures) $(value record-frames-lost) $(value record-tracks-missed)" = "$frames 1 0 0 0"
check "no allocation on the loop threads with the recorder on" test "$(value allocations-after-init)" = 0
commit_line >"$work/live.commit"
echo "    live:   $(cat "$work/live.commit"); decision: $(decision)"
stop "$parryd_pid"
check "parryd stops cleanly: 0 allocations after init" finished_cleanly
stop "$robot_pid"
check "the live run has a commit line" test -s "$work/live.commit"

# ---- replay: parryd plays its own recording, recording it again ----
sed -e 's|^source = "shm"|source = "replay"\nreplay_path = "'"$work"'/live/track-0001.rec"|' -e '/^lockstep = /d' \
    "$work/live.toml" >"$work/cell.toml"
start_robot run:6000
start_parryd --dev --intercept-mode commit-once --record-frames "$work/again" --record-seconds 2
check "replay: the recording plays to its end" wait_for 10 grep -q 'camera: end-of-stream' "$work/parryd.err"
check "replay: the recorder writes the track again" wait_for 10 grep -q "recording track-0001.rec: $frames frames" "$work/parryd.err"
commit_line >"$work/replay.commit"
echo "    replay: $(cat "$work/replay.commit"); decision: $(decision)"
check "replay: the same commit line (frames, criterion, cells, trajectory, ball-at-shield)" \
    cmp "$work/live.commit" "$work/replay.commit"
check "replay: recorded again, the same bytes" cmp "$work/live/track-0001.rec" "$work/again/track-0001.rec"
check "replay: no allocation on the loop threads" test "$(status_value allocations-after-init)" = 0
stop "$parryd_pid"
check "replay: parryd stops cleanly" finished_cleanly

# ---- failures: never a stall, a log line and a count ----
start_parryd --dev --intercept-mode commit-once --record-frames "$work/missing"
check "an unusable DIR: a warning at start" wait_for 5 grep -q "warning --record-frames $work/missing: No such file or directory" "$work/parryd.err"
check "... and a counted failure after the track" wait_for 10 grep -q 'recording track-0001.rec: cannot create: No such file or directory after 0 of' "$work/parryd.err"
check "... parryctl counts it" test "$(status_value record-write-failures)" = 1
stop "$parryd_pid"
check "... parryd stops cleanly" finished_cleanly
# A file-size limit (1 MB: less than one frame) fails write() part way, as a full disk does;
# SIGXFSZ ignored, as parryd's unit would have it, so the write returns the error.
mkdir "$work/small"
(
    trap '' XFSZ
    ulimit -f 2048
    exec "$build/parryd" --cell "$work/cell.toml" --table "$work/tiny.parry" --socket "$ctl_sock" --dev \
        --record-frames "$work/small" >"$work/parryd.out" 2>"$work/parryd.err"
) &
parryd_pid=$!
spawned="$spawned $parryd_pid"
check "a full disk: the failed write is logged" wait_for 10 grep -q 'recording track-0001.rec: cannot write: File too large after [0-9]* of' "$work/parryd.err"
check "... counted, parryd still answering" test "$(status_value record-write-failures)" = 1
check "... and the part file removed" test -z "$(ls "$work/small")"
stop "$parryd_pid"
check "... parryd stops cleanly" finished_cleanly
rm -f "/dev/shm$shm"
echo "$pass checks passed"
