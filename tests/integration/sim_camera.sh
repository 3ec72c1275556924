#!/bin/sh
# parry-sim camera as a user runs it: a recording of a seeded throw is deterministic, its size
# is its header plus one record per frame, the truth CSV has a row per frame, and bad
# arguments or a broken cell are refused with a message and exit status.
# Usage: tests/integration/sim_camera.sh BUILD_DIR
. tests/integration/lib/check.sh
build=${1:-build}
tool="$build/parry-sim"

"$tool" camera --record "$work/a.rec" --truth "$work/a.csv" --seed 7 --frames 12 >"$work/a.log"
cat "$work/a.log"
check "reports the frames it wrote" grep -q "12 frames of 1344x376 at 100 fps" "$work/a.log"
"$tool" camera --record "$work/b.rec" --seed 7 --frames 12 >/dev/null
check "the same seed gives a byte-identical recording" cmp -s "$work/a.rec" "$work/b.rec"
"$tool" camera --record "$work/c.rec" --seed 8 --frames 12 >/dev/null
check "another seed gives another recording" sh -c "! cmp -s '$work/a.rec' '$work/c.rec'"
# 48-byte header, then per frame a 24-byte record and 1344 x 376 x 3 bytes of BGR.
size=$(wc -c <"$work/a.rec")
check "the file is header + 12 frames ($size bytes)" test "$size" -eq $((48 + 12 * (24 + 1344 * 376 * 3)))
check "PARRYREC magic" sh -c "head -c 8 '$work/a.rec' | grep -q PARRYREC"
check "truth CSV: a header and 12 rows" test "$(wc -l <"$work/a.csv")" -eq 13

status=0
"$tool" camera --seed 1 >"$work/err.log" 2>&1 || status=$?
check "no output chosen: exit 2" test "$status" -eq 2
check "... and says so" grep -q "give --record FILE and/or --shm" "$work/err.log"
status=0
"$tool" bogus >"$work/err.log" 2>&1 || status=$?
check "unknown subcommand: exit 2 with the list" sh -c "test $status -eq 2 && grep -q 'camera' '$work/err.log'"
sed -e 's/^width = 672 /width = 671 /' -e "s|\.\./robots/|$PWD/board/robots/|" board/sim/cell.toml >"$work/cell.toml"
status=0
"$tool" camera --cell "$work/cell.toml" --record "$work/x.rec" >"$work/err.log" 2>&1 || status=$?
check "a broken [camera] is refused: exit 1" test "$status" -eq 1
check "... naming the key" grep -q "camera.width" "$work/err.log"
echo "$pass checks passed"
