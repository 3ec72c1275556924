#!/bin/sh
# board/irb1600-zed2i/COMMISSIONING.md stays true to the tree: its eleven steps are there, every
# integration test it names for a step exists (and so runs in `make test`), every repository
# file and folder it names exists, every build/ binary it runs is one the Makefile builds, and
# the parry-sim, parry-calib, parryctl and check-rt.sh commands it gives are in their usage.
# Usage: tests/integration/commissioning_guide.sh BUILD_DIR
build=${1:-build}
. tests/integration/lib/check.sh
guide=board/irb1600-zed2i/COMMISSIONING.md
check "the guide has its 11 numbered steps" sh -c "[ \$(grep -c '^## [0-9][0-9]*\. ' '$guide') -eq 11 ]"
for t in $(grep -o 'tests/integration/[a-z_]*\.sh' "$guide" | sort -u); do
    check "named test $t exists" test -f "$t"
done
for f in $(grep -o '\(board\|tools\|include\)/[A-Za-z0-9_./-]*[A-Za-z0-9_]' "$guide" | grep -v '<' | sort -u); do
    check "named file $f exists" test -e "$f"
done
for b in $(grep -o 'build/parry[a-z-]*' "$guide" | grep -v '^build/parry-[a-z]*/' | sort -u); do
    check "named binary $b is built" test -x "$b"
done
# The commands it gives, in each tool's own usage text.
"$build/parry-calib" >"$work/calib.txt" 2>&1 || true
"$build/parry-sim" camera --board chessboard:7x6:0.04 --help >"$work/board.txt" 2>&1 || true
"$build/parryctl" >"$work/ctl.txt" 2>&1 || true
check "parry-calib takes handeye --images --poses --board" grep -q 'parry-calib handeye --images DIR --poses FILE --board SPEC' "$work/calib.txt"
check "parry-calib takes hsv --recording --truth" grep -q 'parry-calib hsv --recording FILE --truth CSV' "$work/calib.txt"
check "parry-calib takes hsv --recording --roi" grep -q 'parry-calib hsv --recording FILE --roi FILE' "$work/calib.txt"
check "parry-calib takes frames --recording --out" grep -q 'parry-calib frames --recording FILE --out DIR' "$work/calib.txt"
"$build/parryd" >"$work/parryd.txt" 2>&1 || true
check "parryd takes --record-frames" grep -q -- '--record-frames DIR' "$work/parryd.txt"
check "parry-sim camera takes --board --poses --out" grep -q 'usage: parry-sim camera --board SPEC --poses FILE --out DIR' "$work/board.txt"
check "parryctl takes status, stats and pose" grep -q 'status|stats|clear-fault|pose \[IMAGE\]' "$work/ctl.txt"
check "check-rt.sh takes --seconds, --stress and --cell" \
    sh -c "sh board/check-rt.sh 2>&1 | grep -q -- '--seconds S\] .*--stress N\] (MAX_US | --cell CELL.toml)'"
echo "$pass checks passed"
