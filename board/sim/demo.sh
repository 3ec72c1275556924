#!/bin/sh
# The main job on the simulated cell (`make demo`): parryd and parry-sim as real processes on
# loopback. parry-sim is the robot controller over EGM/UDP, the launcher and the stereo camera:
# it renders each frame into the camera shared memory, where parryd's perception thread detects
# the ball, fits its flight and commits a tunnel. PERCEPTION=oracle instead feeds parryd
# parry-sim's predicted path of each throw through the observation FIFO, 82.9 ms late (the
# paper's perception time), to separate planning from perception.
# Usage: board/sim/demo.sh BUILD_DIR CELL TABLE THROWS PROTOCOL SEED [camera|oracle]
set -eu
build=$1 cell=$2 table=$3 throws=$4 protocol=$5 seed=$6 perception=${7:-camera}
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
input=
[ "$perception" = oracle ] && input="--observations $work/obs"
# shellcheck disable=SC2086
"$build/parryd" --cell "$cell" --table "$table" $input --record "$report/records" \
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
if [ "$perception" = oracle ]; then
    source="--oracle-fifo $work/obs --oracle-age 0.0829"
else
    source="--camera"
fi
echo "demo: $throws throws, $protocol protocol, seed $seed; parryd on $cell with $table; perception: $perception"
# shellcheck disable=SC2086
$rt "$build/parry-sim" run --cell "$cell" --throws "$throws" --protocol "$protocol" --seed "$seed" $source \
    --report "$report" | tee "$report/sim.txt"
{ "$build/parryctl" --socket "$work/ctl.sock" status; "$build/parryctl" --socket "$work/ctl.sock" stats; } >"$report/parryd-stats.txt" 2>&1 || true
grep -E '^(state|intercepts-|egm-received|egm-replied|cycle-overruns|safety-clamps|allocations)' "$report/parryd-stats.txt" | sed 's/^/parryd: /'
"$build/parry-sim" render --cell "$cell" --out "$report/scene.png" >/dev/null 2>&1 && echo "demo: picture $report/scene.png"
echo "demo: report in $report/ (throws.csv, sim.txt, parryd.log, records/)"
