#!/bin/sh
# Camera faults between the simulated camera and parryd, on real processes: parry-sim
# camera --shm --faults renders the same seeded throw (seed 4) into the shared memory parryd's
# perception thread reads, with one fault per run, and a fresh parryd each run (the EGM test
# robot as the arm). What parryd must do (src/camera/frame_screen.hpp), checked by its
# counters (`parryctl status` camera-*), the fit's observation count (`parryctl stats` fit) and
# its log:
#   drop:P, burst:K:N  counted as dropped (the sequence gaps), the track goes on with the frames
#                      there are; a burst longer than the 0.1 s the fit bridges ends the track;
#   freeze(-time):K:N  every repeated image counted frozen and kept from the fit: the fit gets
#                      exactly N observations fewer than the clean run;
#   back:K:S:1         one frame stamped back: rejected (stale), the track goes on;
#   back:K:S           stamped back for good: 4 frames rejected, the 5th is the new time base,
#                      the track reset;
#   back/fwd by 1 h    (parryd's own clock) capture times off parryd's clock: rejected;
#   fwd:K:S            (lock-step, the camera's own clock) a forward jump: the track reset.
#   FAULTS_MATRIX=FILE writes the camera-faults section of the fault matrix (markdown) there
# Usage: tests/integration/parryd_camfaults.sh BUILD_DIR
build=${1:-build}
. tests/integration/lib/parryd_env.sh

camera=$(awk '/^\[camera\]/ { on = 1 } /^\[can\]/ { on = 0 } on' board/sim/cell.toml |
    sed -e "s|^calibration = \"|calibration = \"$(pwd)/board/sim/|" -e "s|^shm_name = .*|shm_name = \"/parry-test-camfaults-$$\"|")
tiny_cell "cycle_budget = 0.004" "$camera"
cp "$work/cell.toml" "$work/realtime.toml"
sed 's/^lockstep = false/lockstep = true/' "$work/realtime.toml" >"$work/lockstep.toml"
shm="/dev/shm/parry-test-camfaults-$$"
counter() { awk -v k="$1" '$1 == k { print $2 }' "$work/status.txt"; }
fitted() { awk '$1 == "fit" { print $2 }' "$work/stats.txt"; }

# run NAME CELL FAULTS [--lockstep]: one throw through the fault, parryd's counters after it.
run() {
    name=$1
    cp "$work/$2.toml" "$work/cell.toml"
    start_robot run:2500
    "$build/parry-sim" camera --cell "$work/cell.toml" --shm --seed 4 --delay 1.0 ${3:+--faults "$3"} ${4:-} \
        >"$work/sim.out" 2>&1 &
    sim_pid=$!
    spawned="$spawned $sim_pid"
    wait_for 3 test -e "$shm"
    sleep 0.1  # the segment's header is written right after it is created
    start_parryd --dev
    wait "$sim_pid" || { echo "FAIL $name: parry-sim camera"; cat "$work/sim.out"; exit 1; }
    sleep 0.2
    ctl status >"$work/status.txt"
    ctl stats >"$work/stats.txt"
    stop "$parryd_pid"
    stop "$robot_pid"
    cp "$work/parryd.err" "$work/$name.err"
    log="$work/$name.err"
    # The injected drops parryd can see as sequence gaps: those between its first and last frame.
    rendered=$(sed -n 's/.*camera: \([0-9]*\) frames of.*/\1/p' "$work/sim.out")
    seen_drops=$(sed -n 's/.*(dropped frames \(.*\))/\1/p' "$work/sim.out" | tr ' ' '\n' |
        awk -v n="$rendered" '
            NF { d[$1] = 1 } END { lo = 1; while (d[lo]) ++lo; hi = n; while (d[hi]) --hi
                                   for (k in d) if (k + 0 > lo && k + 0 < hi) ++c; print c + 0 }')
    injected=$(sed -n 's/.*faults: dropped \([0-9]*\) frozen \([0-9]*\) time-shifted \([0-9]*\).*/\1 \2 \3/p' "$work/sim.out")
    injected=${injected:-0 0 0}
    dropped=$(counter camera-frames-dropped) frozen=$(counter camera-frames-frozen) stale=$(counter camera-frames-stale)
    off=$(counter camera-frames-off-clock) jumps=$(counter camera-time-jumps) steps=$(counter camera-clock-steps)
    fit=$(fitted)
    # Published frames parryd did not take (a loaded machine: it reads the newest of 3 slots, or
    # it started after the first): they may show as drops, or as fewer frozen/stale frames.
    missed=$(( rendered - ${injected%% *} - $(counter camera-frames) ))
    resets=$(grep -c 'track reset' "$log" || true)
    # The fit acts: a commit (commit-once); in continuous mode the aim search decides on it (a
    # first motion, or none in time: this throw fails eq. (1) in either mode).
    commit=$(grep -o 'camera fit: [0-9]* frames, [a-z]* commit' "$log" | head -n 1)
    if [ "${PARRYD_INTERCEPT_MODE:-}" = continuous ]; then
        aims="$(counter aims-first) $(counter aims-too-late) $(counter aims-refused-certification)"
        [ "$aims" != "0 0 0" ] && commit="aims (first, too late, refused certification) $aims"
    fi
    state=$(sed -n 's/^state //p' "$work/status.txt")
    echo "$name: ${3:-none}: injected (dropped frozen shifted) $injected, $seen_drops drops visible, $missed missed;" \
        "parryd: frames $(counter camera-frames) dropped $dropped frozen $frozen stale $stale off-clock $off" \
        "jumps $jumps clock-steps $steps; fit $fit observations; ${commit:-no commit}; $state"
    grep -E 'camera: [0-9]* frames dropped|camera: frame|camera: [0-9]* [a-z-]* frames|track lost' "$log" | head -n 12 | sed 's/^/    /'
    echo "| ${3:-none}$([ "$2" = lockstep ] && echo ' (lock-step)') | $injected | $dropped | $frozen | $stale | $off | $jumps | $steps | $fit | ${commit:-none} | $state |" >>"$work/rows.txt"
}
: >"$work/rows.txt"

run clean realtime ""
clean_fit=$fit
check "clean: no frame rejected, no drop but frames parryd missed ($missed), the camera fit commits" \
    test "$frozen$stale$off$jumps$steps" = 00000 -a -n "$commit" -a "$dropped" -le "$missed"

run frozen realtime freeze:3:4,freeze-time:20:3,back:30:0.05:1
check "frozen: the 4 + 3 repeated images counted frozen, the one frame stamped back counted stale" \
    test "$frozen" -le 7 -a "$frozen" -ge $((7 - missed)) -a "$stale" -eq 1 -a "$off$jumps$steps" = 000
# The clean run's fit count itself varies by a frame or two (the detector's window follows the
# track, and a loaded machine delays frames past the track's 0.1 s), so the 8 kept back are
# judged within a band that a screen letting the repeated images through (a difference of 1,
# the stale frame) cannot reach.
check "frozen: none of the 8 reached the fit ($fit observations, clean $clean_fit)" \
    test $((clean_fit - fit)) -ge 6 -a $((clean_fit - fit)) -le 10
check "frozen: one log line per run of frozen frames, and where it ended" sh -c \
    "test \$(grep -c 'camera: frame [0-9]* frozen (same image again' '$log') -eq 2 && grep -q 'camera: 4 frozen frames until frame 8' '$log' && grep -q 'camera: 3 frozen frames until frame 24' '$log'"
check "frozen: the track went on (the camera fit commits, no reset)" test -n "$commit" -a "$resets" -eq 0

run drop realtime drop:0.2
check "drop 20 %: every visible gap counted ($dropped of $seen_drops, $missed missed), a log line each, the fit commits" sh -c \
    "test '$dropped' -ge '$seen_drops' -a '$dropped' -le $((seen_drops + missed)) -a '$seen_drops' -gt 0 && grep -q 'frames dropped before frame' '$log' && test -n '$commit' -a '$frozen$stale$off$jumps$steps' = 00000"

run burst realtime burst:3:3,burst:20:15
check "bursts: the 3 + 15 lost frames counted dropped" test "$dropped" -ge 18 -a "$dropped" -le $((18 + missed))
check "bursts: 30 ms bridged (the camera fit commits), 150 ms ends the track before frame 35" sh -c \
    "test -n '$commit' && sed -n '/camera: 15 frames dropped before frame 35/q;p' '$log' | grep -q 'track lost (no frames)'"

run back realtime back:5:0.05
check "stamped back 50 ms for good: 4 frames rejected stale, the 5th the new time base" \
    test "$stale" -eq 4 -a "$steps" -eq 1 -a "$jumps$off" = 00
check "stamped back: the track reset across the step, with its log line" sh -c \
    "grep -q 'camera: frame 9 clock-step: -0.050 s off its sequence number, track reset' '$log'"

run hour realtime back:5:3600:10,fwd:20:3600
check "stamped 1 h back, then 1 h ahead (parryd's own clock): all 35 frames rejected off-clock" \
    test "$off" -eq 35 -a "$stale$jumps$steps" = 000
check "1 h off: a log line per run of them" test "$(grep -c 'camera: frame [0-9]* off-clock' "$log")" -eq 2

run lockstep lockstep fwd:10:0.5,back:25:3600 --lockstep
check "lock-step (the camera's own clock): a 0.5 s forward jump resets the track" sh -c \
    "test '$jumps' -eq 1 && grep -q 'camera: frame 10 time-jump: +0.500 s off its sequence number, track reset' '$log'"
check "lock-step: stamped 1 h back for good: 4 stale, then a new time base (the clock mapped anew)" \
    test "$stale" -eq 4 -a "$steps" -eq 1 -a "$off" -eq 0
check "no allocation on the loop threads after init" test "$(counter allocations-after-init)" = 0

if [ -n "${FAULTS_MATRIX:-}" ]; then
    {
        echo "## Camera faults"
        echo
        echo "Written by \`${PARRYD_INTERCEPT_MODE:+PARRYD_INTERCEPT_MODE=$PARRYD_INTERCEPT_MODE }FAULTS_MATRIX=$FAULTS_MATRIX sh tests/integration/parryd_camfaults.sh build\`"
        echo "($(date -u +%Y-%m-%d), at $(git rev-parse --short HEAD 2>/dev/null || echo "an unknown commit"), $(nproc) cores shared). One run per row: the same seeded throw (\`parry-sim camera"
        echo "--shm --seed 4\`, 44 frames at 100 fps, real time unless lock-step) with \`--faults\` injected between the"
        echo "renderer and parryd's shared memory, a fresh parryd. Injected: frames dropped, frozen, time-shifted. The"
        echo "parryd columns are \`parryctl status\` camera-* counters; fit = observations fed to the drag fit"
        echo "(\`parryctl stats\`). Required: dropped frames counted and the track kept while the fit can bridge"
        echo "the gap (0.1 s); frozen and stale frames never fed; a clock stepped for good or a forward jump resets"
        echo "the track; capture times off parryd's own clock rejected. A ball tracked while no usable frame arrives"
        echo "for [realtime] perception_timeout (0.1 s) latches perception-stalled, as frames that stop do (state after;"
        echo "a loaded machine that delays the simulator's frames does the same at the end of a throw)."
        echo
        echo "| faults | injected (dropped frozen shifted) | dropped | frozen | stale | off-clock | time-jumps | clock-steps | fit | first commit | state after |"
        echo "|---|---|---|---|---|---|---|---|---|---|---|"
        cat "$work/rows.txt"
    } >"$work/section.md"
    matrix_section "$FAULTS_MATRIX" camera-faults "$work/section.md"
    echo "wrote the camera-faults section of $FAULTS_MATRIX"
fi
rm -f "$shm"
echo "$pass checks passed"
