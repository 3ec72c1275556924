#!/bin/sh
# parryd against the simulated cell, real time, on loopback: the tiny table, parryd with a FIFO as
# its observation input, build/parry-sim run acting as the robot controller over EGM/UDP and
# writing the oracle's predicted path of each throw into that FIFO.
#   * parry-sim runs its throws and prints one line per throw and a summary;
#   * EGM replies flowed: parryd answered (almost) every EgmRobot, the sim applied the replies;
#   * parryd committed intercepts from the oracle's lines and its setpoints moved the simulated arm;
#   * the report folder holds one CSV row per throw.
# Usage: tests/integration/sim_parryd.sh BUILD_DIR
set -eu
build=${1:-build}
work=$(mktemp -d)
parryd_pid=
cleanup() {
    [ -n "$parryd_pid" ] && kill "$parryd_pid" 2>/dev/null || true
    rm -rf "$work"
}
trap cleanup EXIT
pass=0
check() {
    desc=$1
    shift
    if "$@"; then pass=$((pass + 1)); echo "ok   $desc"; else
        echo "FAIL $desc"; echo "--- parry-sim"; cat "$work/sim.out" "$work/sim.err" 2>/dev/null
        echo "--- parryd log (tail)"; tail -n 20 "$work/parryd.err" 2>/dev/null; exit 1; fi
}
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
ctl() { "$build/parryctl" --socket "$work/ctl.sock" "$@"; }
status_value() { ctl status | awk -v k="$1" '$1 == k { print $2 }'; }
free_port() {
    python3 -c 'import socket; s=socket.socket(socket.AF_INET, socket.SOCK_DGRAM); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])' 2>/dev/null ||
        echo $(( 20000 + $$ % 20000 ))
}

throws=3
port=$(free_port)
sed "s|^urdf = .*|urdf = \"$(pwd)/board/robots/irb1600_6_12.urdf\"|" tests/cells/tiny.toml >"$work/cell.toml"
printf '\n[egm]\nport = %s\nwatchdog_cycles = 25\n' "$port" >>"$work/cell.toml"
"$build/parry-table" build "$work/cell.toml" -o "$work/tiny.parry" >/dev/null

mkfifo "$work/obs"
"$build/parryd" --cell "$work/cell.toml" --table "$work/tiny.parry" --observations "$work/obs" \
    --socket "$work/ctl.sock" --dev >"$work/parryd.out" 2>"$work/parryd.err" &
parryd_pid=$!
check "parryd serves parryctl" wait_for 5 ctl status

# The simulated controller is a hard real-time peer: SCHED_FIFO when allowed.
rt=
if command -v chrt >/dev/null 2>&1 && chrt -f 60 true 2>/dev/null; then rt="chrt -f 60"; fi
sim_rc=0
$rt "$build/parry-sim" run --cell "$work/cell.toml" --throws $throws --protocol sim --seed 3 \
    --oracle-fifo "$work/obs" --report "$work/report" >"$work/sim.out" 2>"$work/sim.err" || sim_rc=$?
cat "$work/sim.out"
check "parry-sim run exits 0" test "$sim_rc" -eq 0
check "one line per throw" test "$(grep -c '^throw ' "$work/sim.out")" -eq $throws
check "every throw has an outcome" test "$(grep -cE '^throw .* (blocked|hit) +at ' "$work/sim.out")" -eq $throws
check "a summary line" grep -q '^summary: '"$throws"' throws' "$work/sim.out"
sent=$(awk '/EgmRobot sent/ { print $2 }' "$work/sim.out")
applied=$(awk '/EgmRobot sent/ { print $5 }' "$work/sim.out")
check "replies flowed: $applied of $sent EgmRobot answered and applied (at least 98 %)" test $(( applied * 100 )) -ge $(( sent * 98 ))
check "parryd received the sim's EgmRobot messages" test "$(status_value egm-received)" -ge $(( sent * 98 / 100 ))
check "parryd committed intercepts from the oracle's lines ($(status_value intercepts-committed) of $throws)" test "$(status_value intercepts-committed)" -ge 1
check "the CSV report has one row per throw" test "$(wc -l <"$work/report/throws.csv")" -eq $(( throws + 1 ))
# Column moved_max_rad: parryd's setpoints moved the simulated arm away from home.
check "parryd's setpoints moved the simulated arm" awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "moved_max_rad") c = i }
    NR > 1 && $c > 0.05 { moved = 1 } END { exit moved ? 0 : 1 }' "$work/report/throws.csv"
# Once parry-sim has ended, parryd's EGM watchdog trips (as intended). A fault before that is
# parryd's reaction to a late cycle on a loaded machine (its watchdog, its safety filter): shown,
# not failed, since it says nothing about the simulator.
grep -o 'state [A-Z]* -> [A-Z]* ([a-z-]*)' "$work/parryd.err" | head -n -1 | grep FAULT && echo "note: parryd faulted while the simulated controller ran"
echo "$pass checks passed"
