#!/bin/sh
# The system clock stepped mid-throw, without touching this machine's clock:
# parryd runs under libfaketime (Debian's faketime), CLOCK_MONOTONIC left alone
# (FAKETIME_DONT_FAKE_MONOTONIC=1), CLOCK_REALTIME / time() / gettimeofday offset by what a
# timestamp file says, re-read on every call (FAKETIME_NO_CACHE=1). Three throws of the same ball
# against the EGM test robot: the first with the clock untouched (the reference), the second
# with CLOCK_REALTIME stepped 1 h forward while the arm moves, the third 1 h back. Each must
# complete as the reference did (the same prediction, trajectory and outcome, the same held
# setpoint, as many setpoints within 5 %), with no watchdog, no fault, no clamp and no
# overrun: parryd keeps every time that matters on CLOCK_MONOTONIC. A `date` under the same
# preload shows the step took effect. Plus the property it rests on, by grep: the firmware
# reads no wall clock at all.
#   FAULTS_MATRIX=FILE writes the clock-step section of the fault matrix (markdown) there
# Usage: tests/integration/parryd_clockstep.sh BUILD_DIR
build=${1:-build}
. tests/integration/lib/parryd_env.sh

check "clock: the firmware reads no wall clock (CLOCK_REALTIME, time(), gettimeofday, system_clock)" \
    sh -c "! grep -rnE 'CLOCK_REALTIME|gettimeofday|[^_a-z]time\\(nullptr\\)|[^_a-z]time\\(NULL\\)|system_clock' src include/parry"
faketime_lib=$(ls /usr/lib/*/faketime/libfaketime.so.1 2>/dev/null | head -n 1)
check "libfaketime is installed (Debian package faketime, make deps)" test -n "$faketime_lib"
echo "+0" >"$work/clock"
fake() { FAKETIME_TIMESTAMP_FILE="$work/clock" FAKETIME_NO_CACHE=1 FAKETIME_DONT_FAKE_MONOTONIC=1 LD_PRELOAD="$faketime_lib" "$@"; }
skew() { echo $(( $(fake date +%s) - $(date +%s) )); }  # the preloaded CLOCK_REALTIME minus the real one, s

tiny_cell
mkfifo "$work/obs"
mkdir -p "$work/rec"
FAKETIME_TIMESTAMP_FILE="$work/clock" FAKETIME_NO_CACHE=1 FAKETIME_DONT_FAKE_MONOTONIC=1 LD_PRELOAD="$faketime_lib" \
    start_parryd --observations "$work/obs" --record "$work/rec" --dev
hold_observations
start_robot run:3000
check "parryd under libfaketime reaches IDLE" wait_for 5 state_is IDLE
# throw N STEP: one throw; the clock file set to STEP once the arm moves.
throw() {
    before=$(status_value intercepts-completed)
    echo "path 0 8 0 0.55 -6 0 6" >&3
    wait_for 3 state_is EXECUTING || true
    sleep 0.05
    echo "$2" >"$work/clock"
    echo "    throw $1: CLOCK_REALTIME stepped to $2 s mid-trajectory (a date under the preload is $(skew) s off)"
    wait_for 4 sh -c "test \$('$build/parryctl' --socket '$ctl_sock' status | awk '\$1 == \"intercepts-completed\" { print \$2 }') -gt $before" || true
    wait_for 3 state_is IDLE || true
}
throw 1 "+0"
check "throw 1 (clock untouched): completed, back IDLE" test "$(status_value intercepts-completed)" = 1
throw 2 "+3600"
check "the step took effect for a preloaded process (+3600 s)" test "$(skew)" -ge 3590 -a "$(skew)" -le 3610
check "throw 2 (CLOCK_REALTIME 1 h forward mid-trajectory): completed, back IDLE" \
    sh -c "test $(status_value intercepts-completed) = 2 && '$build/parryctl' --socket '$ctl_sock' status | grep -qx 'state IDLE'"
throw 3 "-3600"
check "the step took effect for a preloaded process (-3600 s)" test "$(skew)" -ge -3610 -a "$(skew)" -le -3590
check "throw 3 (CLOCK_REALTIME 1 h back mid-trajectory): completed, back IDLE" \
    sh -c "test $(status_value intercepts-completed) = 3 && '$build/parryctl' --socket '$ctl_sock' status | grep -qx 'state IDLE'"
ctl status >"$work/status.txt"
exec 3>&-
stop "$parryd_pid"
stop "$robot_pid"
value() { awk -v k="$1" '$1 == k { print $2 }' "$work/status.txt"; }
echo "    faults $(value faults), egm-timeouts $(value egm-timeouts) (cycles without a robot message, from the start), cycle-overruns $(value cycle-overruns), safety-clamps $(value safety-clamps)"
check "no fault, no overrun, no clamp over the steps" \
    test "$(value faults)$(value cycle-overruns)$(value safety-clamps)" = 000
check "no error line (watchdog, fault, overrun) in the log" sh -c "! grep -qE '^parryd\\[[0-9]*\\]: error|FAULT' '$work/parryd.err'"
# The flight records: the same prediction and outcome, the same setpoint held at the end of the
# trajectory (where the shield blocks; the last setpoint stamped before HOLD -> RETURNING: the
# return's first setpoint has the transition's time and may be written before it), as many
# setpoints.
summary() {
    f="$work/rec/intercept-000$1.txt"
    printf '%s | %s | %s | %s\n' "$(sed -n 's/^prediction //p' "$f" | sed 's/ query-ns [0-9]*//')" \
        "$(awk '/^outcome/ { print $2, $3 }' "$f")" \
        "$(awk 'NR == FNR { if ($0 ~ /^transition .* HOLD -> RETURNING/) t = $2; next }
                /^setpoint / && $2 < t && $2 >= last { last = $2; q = $4 " " $5 " " $6 " " $7 " " $8 " " $9 }
                END { print q }' "$f" "$f")" \
        "$(grep -c '^setpoint ' "$f")"
}
for n in 1 2 3; do summary "$n" >"$work/throw$n.txt"; sed 's/^/    throw '"$n"': /' "$work/throw$n.txt"; done
same() {  # prediction, outcome and final setpoint equal; setpoint counts within 5 %
    awk -F' [|] ' 'NR == FNR { p = $1; o = $2; q = $3; n = $4; next }
                   { exit ($1 == p && $2 == o && $3 == q && ($4 - n) * 20 <= n && (n - $4) * 20 <= n) ? 0 : 1 }' "$work/throw1.txt" "$work/throw$1.txt"
}
check "throw 2 (+1 h) ran as throw 1: same prediction, outcome, final setpoint, setpoint count" same 2
check "throw 3 (-1 h) ran as throw 1: same prediction, outcome, final setpoint, setpoint count" same 3
if [ -n "${FAULTS_MATRIX:-}" ]; then
    {
        echo "## System clock stepped"
        echo
        echo "Written by \`${PARRYD_INTERCEPT_MODE:+PARRYD_INTERCEPT_MODE=$PARRYD_INTERCEPT_MODE }FAULTS_MATRIX=$FAULTS_MATRIX sh tests/integration/parryd_clockstep.sh build\` ($(date -u +%Y-%m-%d), at $(git rev-parse --short HEAD 2>/dev/null || echo "an unknown commit"))."
        echo "parryd under libfaketime (CLOCK_MONOTONIC untouched, CLOCK_REALTIME offset from a file re-read on every"
        echo "call; the machine's clock is never changed), three throws of the same ball, the step made 0.05 s into the"
        echo "trajectory. Required: each throw as the reference (prediction, outcome, held setpoint, setpoint count),"
        echo "no fault, overrun or clamp. The firmware reads no wall clock (grep in the test)."
        echo
        echo "| CLOCK_REALTIME step | runs | blocks kept | safe hold | fault latched | same as the reference | setpoints |"
        echo "|---|---|---|---|---|---|---|"
        for n in 1 2 3; do
            step=$(echo "+0 (reference)|+3600 s|-3600 s" | cut -d'|' -f$n)
            kept=$(grep -c 'completed' "$work/throw$n.txt")
            if [ "$n" = 1 ]; then verdict=-; elif same "$n"; then verdict=yes; else verdict=no; fi
            echo "| $step | 1 | $kept | 0 | $(value faults) | $verdict | $(awk -F' [|] ' '{ print $4 }' "$work/throw$n.txt") |"
        done
    } >"$work/section.md"
    matrix_section "$FAULTS_MATRIX" clock-step "$work/section.md"
    echo "wrote the clock-step section of $FAULTS_MATRIX"
fi
echo "$pass checks passed"
