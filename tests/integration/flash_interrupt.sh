#!/bin/sh
# Tables, nothing lost: a flash interrupted at every step, and at random moments
# from outside, leaves a slot directory parryd boots from (the old table or the new one, never
# neither); a table built for another robot or cell is refused although its checksums are valid.
#   * every step of tools/flash/slot_install.hpp (each write, fsync and rename): the test hook
#     PARRY_FLASH_CRASH_AFTER=N SIGKILLs parry-flash right after it;
#   * kill -9 from outside after a random delay (FLASH_KILLS, default 10, seeded);
#   * after each: `parryd --check --slots DIR` accepts the slot directory, its table is the old or
#     the new one byte for byte, and the next flash completes.
# Usage: tests/integration/flash_interrupt.sh BUILD_DIR
. tests/integration/lib/check.sh
fail_log="$work/boot.log"
build=${1:-build}
cell=tests/cells/tiny.toml
"$build/parry-table" build "$cell" -o "$work/old.parry" --insat off >/dev/null
# The "new" table: the old one with another tool_version in its header (header CRC re-sealed,
# tables/FORMAT.md), so the two differ byte for byte and the slot parryd boots tells which it is.
python3 - "$work/old.parry" "$work/new.parry" <<'PY'
import struct, sys
def crc32c(data):
    crc = 0xFFFFFFFF
    for b in data:
        crc ^= b
        for _ in range(8):
            crc = (crc >> 1) ^ (0x82F63B78 if crc & 1 else 0)
    return crc ^ 0xFFFFFFFF
table = bytearray(open(sys.argv[1], "rb").read())
assert crc32c(table[:36] + b"\0\0\0\0" + table[40:176]) == struct.unpack_from("<I", table, 36)[0], "header CRC"
table[40:72] = b"parry-table new".ljust(32, b"\0")
struct.pack_into("<I", table, 36, crc32c(table[:36] + b"\0\0\0\0" + table[40:176]))
open(sys.argv[2], "wb").write(table)
PY
check "the new table differs from the old and is valid" sh -c "! cmp -s '$work/old.parry' '$work/new.parry' && '$build/parryd' --cell '$cell' --table '$work/new.parry' --check >/dev/null 2>&1"
# Which table the slot directory boots: old, new, or none (parryd refuses it, or its slot is neither).
booted() {
    "$build/parryd" --cell "$cell" --slots "$1" --check >"$work/boot.log" 2>&1 || { echo none; return; }
    slot=$(sed -n 's/.*table ok (slot \([ab]\)).*/\1/p' "$work/boot.log" | head -n 1)
    if [ -n "$slot" ] && cmp -s "$1/slot-$slot.parry" "$work/old.parry"; then echo old
    elif [ -n "$slot" ] && cmp -s "$1/slot-$slot.parry" "$work/new.parry"; then echo new
    else echo none; fi
}
boots_old_or_new() { b=$(booted "$1"); [ "$b" = old ] || [ "$b" = new ]; }
fresh_box() {
    rm -rf "$1"
    "$build/parry-flash" "$work/old.parry" --to "$1" >/dev/null
}

step=1
while [ "$step" -le 10 ]; do
    fresh_box "$work/box"
    rc=0
    PARRY_FLASH_CRASH_AFTER=$step "$build/parry-flash" "$work/new.parry" --to "$work/box" >/dev/null 2>&1 || rc=$?
    check "step $step: parry-flash was killed there (status $rc)" test "$rc" -eq 137
    # The flip is the rename of `active` (step 9): the old table until then, the new one after.
    want=old
    [ "$step" -ge 9 ] && want=new
    got=$(booted "$work/box")
    check "step $step: parryd boots the $want table ($got)" test "$got" = "$want"
    check "step $step: the next flash completes and boots" sh -c "'$build/parry-flash' '$work/new.parry' --to '$work/box' >/dev/null && '$build/parryd' --cell '$cell' --slots '$work/box' --check >/dev/null 2>&1"
    step=$((step + 1))
done

kills=${FLASH_KILLS:-10}
i=1
killed=0
while [ "$i" -le "$kills" ]; do
    fresh_box "$work/box"
    "$build/parry-flash" "$work/new.parry" --to "$work/box" >/dev/null 2>&1 &
    pid=$!
    sleep "$(awk -v i="$i" 'BEGIN { srand(i); printf "%.4f", rand() * 0.03 }')"
    kill -9 "$pid" 2>/dev/null && killed=$((killed + 1)) || true
    wait "$pid" 2>/dev/null || true
    got=$(booted "$work/box")
    check "kill $i: parryd boots the old or the new table ($got)" boots_old_or_new "$work/box"
    eval "count_$got=\$(( \${count_$got:-0} + 1 ))"
    i=$((i + 1))
done
echo "flash: $kills outside kills, $killed of them landed before parry-flash finished; booted old ${count_old:-0}, new ${count_new:-0}"

# Another robot: the same cell on a URDF with one joint limit changed (a different arm variant).
sed 's|^urdf = .*|urdf = "'"$work"'/other.urdf"|' "$cell" >"$work/other-robot.toml"
sed '0,/velocity="[0-9.]*"/s//velocity="9.99"/' board/robots/irb1600_6_12.urdf >"$work/other.urdf"
check "the other robot's URDF differs" sh -c "! cmp -s board/robots/irb1600_6_12.urdf '$work/other.urdf'"
"$build/parry-table" build "$work/other-robot.toml" -o "$work/other-robot.parry" --insat off >/dev/null
check "the other robot's table is valid on its own" sh -c "'$build/parryd' --cell '$work/other-robot.toml' --table '$work/other-robot.parry' --check >/dev/null 2>&1"
check "a table for another robot is refused (cell mismatch)" sh -c "! '$build/parryd' --cell '$cell' --table '$work/other-robot.parry' --check 2>'$work/boot.log'; grep -q 'cell mismatch' '$work/boot.log'"
check "a table for another cell is refused (cell mismatch)" sh -c "! '$build/parryd' --cell board/sim/cell.toml --table '$work/old.parry' --check 2>'$work/boot.log'; grep -q 'cell mismatch' '$work/boot.log'"
echo "$pass checks passed"
