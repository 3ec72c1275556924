#!/bin/sh
# A table's way onto the controller box as a user runs it: build it, flash it into the A/B slots,
# and let parryd's start-up verify it; a corrupted active slot falls back to the previous table,
# and a table built for another cell is refused.
# Usage: tests/integration/flash_boot.sh BUILD_DIR
. tests/integration/lib/check.sh
build=${1:-build}
cell=tests/cells/tiny.toml

# Any valid table will do here: without INSAT detours it builds in seconds.
"$build/parry-table" build "$cell" -o "$work/t1.parry" --insat off >/dev/null
"$build/parry-flash" "$work/t1.parry" --to "$work/box" >"$work/flash1.log"
check "first flash fills slot a" grep -qx a "$work/box/active"
check "parryd boots the flashed table" sh -c "'$build/parryd' --cell '$cell' --slots '$work/box' --check | grep -q 'table ok (slot a)'"
"$build/parry-flash" "$work/t1.parry" --to "$work/box" >"$work/flash2.log"
check "second flash goes to slot b and keeps slot a" sh -c "grep -qx b '$work/box/active' && cmp -s '$work/box/slot-a.parry' '$work/t1.parry'"

printf 'garbage' | dd of="$work/box/slot-b.parry" bs=1 seek=4096 conv=notrunc 2>/dev/null
"$build/parryd" --cell "$cell" --slots "$work/box" --check >"$work/boot.log" 2>&1
check "a corrupted active slot falls back to the other, with a warning" sh -c "grep -q 'table ok (slot a)' '$work/boot.log' && grep -q 'warning' '$work/boot.log'"

check "a table for another cell is refused by name" sh -c "! '$build/parryd' --cell board/sim/cell.toml --table '$work/t1.parry' --check 2>'$work/mismatch.log'; grep -q 't1.parry: cell mismatch' '$work/mismatch.log'"
check "flashing a corrupted file is refused and leaves the slots alone" sh -c "cp '$work/box/active' '$work/active.before'; ! '$build/parry-flash' '$work/box/slot-b.parry' --to '$work/box' >/dev/null 2>&1; cmp -s '$work/active.before' '$work/box/active'"
echo "$pass checks passed"
