# Shared by the integration tests that run a real parryd (sourced, not run):
#   work       a temporary directory, removed at exit with every process started through spawn
#   check      DESC COMMAND...   (lib/check.sh) counts a passing check, or prints parryd's log and exits 1
#   wait_for   SECONDS COMMAND... polls every 50 ms until COMMAND succeeds
#   ctl        parryctl on $ctl_sock (default $work/ctl.sock)
#   state_is STATE, status_value KEY, table_checks_at_least N (the logger's table re-verifications)
#   tiny_cell [REALTIME_KEYS [EXTRA_TOML]]
#              writes $work/cell.toml (the tiny test cell, absolute URDF, [egm] on a free port,
#              [realtime] with REALTIME_KEYS — by default a full 4 ms cycle_budget, as a shared VM
#              needs —, then EXTRA_TOML) and builds its table $work/tiny.parry once (without INSAT:
#              parryd is under test, not the planner), or copies $PARRY_TEST_TABLE if set
#   start_parryd ARGS...   parryd on that cell and its table (or $table_file), log in $work/parryd.err,
#                          pid in $parryd_pid
#   start_robot SCHEDULE   the EGM test robot process (build/tests/parryd_robot --robot) on $port
#                          (with $robot_args appended, e.g. --source-port P --latency FILE)
#   stop PID                SIGTERM, wait, and its exit status in $stopped_rc
#   hold_observations       opens $work/obs (parryd's --observations FIFO) on fd 3, read-write:
#                           that open never blocks, so a parryd that died before opening the FIFO
#                           fails the next check instead of hanging the test; closing fd 3 is EOF.
#                           Then waits (5 s at most) until parryd answers parryctl: by then its EGM
#                           socket is bound, so a robot started next loses no message
#   matrix_section FILE NAME BODY_FILE
#              puts BODY_FILE into the fault matrix FILE between `<!-- section NAME -->` and
#              `<!-- /section NAME -->`, replacing that section or appending it
# Expects $build (the build directory) to be set before it is sourced.
. tests/integration/lib/check.sh
fail_log="$work/parryd.err"  # what a failed check prints: parryd's log
ctl_sock="$work/ctl.sock"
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
ctl() { "$build/parryctl" --socket "$ctl_sock" "$@"; }
state_is() { ctl status | grep -q "^state $1"; }
status_value() { ctl status | awk -v k="$1" '$1 == k { print $2 }'; }
table_checks_at_least() { test "$(status_value table-checks)" -ge "$1"; }
free_port() {
    python3 -c 'import socket; s=socket.socket(socket.AF_INET, socket.SOCK_DGRAM); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])' 2>/dev/null ||
        echo $(( 20000 + $$ % 20000 ))
}
tiny_cell() {
    port=$(free_port)
    sed "s|^urdf = .*|urdf = \"$(pwd)/board/robots/irb1600_6_12.urdf\"|" tests/cells/tiny.toml >"$work/cell.toml"
    printf '\n[egm]\nport = %s\nwatchdog_cycles = 25\n[realtime]\n%s\n%s\n' "$port" "${1:-cycle_budget = 0.004}" \
        "${2:-}" >>"$work/cell.toml"
    # The table does not depend on the [egm]/[realtime]/[camera]/[can] keys added here (they are
    # not in the cell hash), so make test builds it once for every test (PARRY_TEST_TABLE).
    if [ ! -f "$work/tiny.parry" ] && [ -n "${PARRY_TEST_TABLE:-}" ]; then
        cp "$PARRY_TEST_TABLE" "$work/tiny.parry"
    fi
    [ -f "$work/tiny.parry" ] || "$build/parry-table" build "$work/cell.toml" -o "$work/tiny.parry" --insat off >/dev/null
    home=$(awk -F'[][]' '/^home *=/ { gsub(/ /, "", $2); print $2 }' "$work/cell.toml")
}
hold_observations() {
    exec 3<>"$work/obs"
    wait_for 5 ctl status || true
}
# PARRYD_INTERCEPT_MODE=continuous runs the same tests with parryd --intercept-mode continuous.
start_parryd() {
    "$build/parryd" --cell "$work/cell.toml" --table "${table_file:-$work/tiny.parry}" --socket "$ctl_sock" \
        ${PARRYD_INTERCEPT_MODE:+--intercept-mode "$PARRYD_INTERCEPT_MODE"} "$@" \
        >"$work/parryd.out" 2>"$work/parryd.err" &
    parryd_pid=$!
    spawned="$spawned $parryd_pid"
}
# The robot controller is a hard real-time peer: give the test robot SCHED_FIFO when allowed, so
# its own scheduling delays are not counted as parryd's missing replies.
rt_peer=
if command -v chrt >/dev/null 2>&1 && chrt -f 60 true 2>/dev/null; then rt_peer="chrt -f 60"; fi
start_robot() {
    $rt_peer "$build/tests/parryd_robot" --robot --port "$port" --home "$home" --schedule "$1" \
        --out "$work/replies.txt" ${robot_args:-} >"$work/robot.out" 2>&1 &
    robot_pid=$!
    spawned="$spawned $robot_pid"
}
matrix_section() {
    mkdir -p "$(dirname "$1")"
    touch "$1"
    sed "/^<!-- section $2 -->/,/^<!-- \/section $2 -->/d" "$1" >"$work/matrix.tmp"
    { cat "$work/matrix.tmp"; echo; echo "<!-- section $2 -->"; cat "$3"; echo "<!-- /section $2 -->"; } | cat -s >"$1"
}
stop() {
    kill "$1" 2>/dev/null || true
    stopped_rc=0
    { wait "$1"; } 2>/dev/null || stopped_rc=$?
}
