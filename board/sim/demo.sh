#!/bin/sh
# The main job on the simulated cell (`make demo`): parryd and parry-sim as real processes on
# loopback — parry-sim is the robot controller over EGM/UDP and the launcher; until the stereo
# camera is wired into parryd, parry-sim's oracle writes each throw's predicted path into parryd's
# observation FIFO (a perfect perception, delayed by the paper's perception time).
# Usage: board/sim/demo.sh BUILD_DIR CELL TABLE THROWS PROTOCOL SEED
set -eu
build=$1 cell=$2 table=$3 throws=$4 protocol=$5 seed=$6
report="$build/demo"
rm -rf "$report"
mkdir -p "$report/records"
work=$(mktemp -d)
parryd_pid=
cleanup() {
    [ -n "$parryd_pid" ] && kill "$parryd_pid" 2>/dev/null || true
    rm -rf "$work"
}
trap cleanup EXIT
mkfifo "$work/obs"
"$build/parryd" --cell "$cell" --table "$table" --observations "$work/obs" --record "$report/records" \
    --socket "$work/ctl.sock" --dev >"$report/parryd.out" 2>"$report/parryd.log" &
parryd_pid=$!
n=0
until "$build/parryctl" --socket "$work/ctl.sock" status >/dev/null 2>&1; do
    n=$((n + 1))
    if [ "$n" -ge 100 ]; then echo "demo: parryd did not start:"; cat "$report/parryd.log"; exit 1; fi
    sleep 0.05
done
rt=
if command -v chrt >/dev/null 2>&1 && chrt -f 60 true 2>/dev/null; then rt="chrt -f 60"; fi
echo "demo: $throws throws, $protocol protocol, seed $seed; parryd on $cell with $table (oracle perception, 82.9 ms)"
$rt "$build/parry-sim" run --cell "$cell" --throws "$throws" --protocol "$protocol" --seed "$seed" \
    --oracle-fifo "$work/obs" --oracle-age 0.0829 --report "$report" | tee "$report/sim.txt"
{ "$build/parryctl" --socket "$work/ctl.sock" status; "$build/parryctl" --socket "$work/ctl.sock" stats; } >"$report/parryd-stats.txt" 2>&1 || true
grep -E '^(state|intercepts-|egm-received|egm-replied|cycle-overruns|safety-clamps|allocations)' "$report/parryd-stats.txt" | sed 's/^/parryd: /'
"$build/parry-sim" render --cell "$cell" --out "$report/scene.png" >/dev/null 2>&1 && echo "demo: picture $report/scene.png"
echo "demo: report in $report/ (throws.csv, sim.txt, parryd.log, records/)"
