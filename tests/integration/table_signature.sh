#!/bin/sh
# Table authenticity on the real tools and parryd: `parry-table keygen` makes a key
# pair, `parry-table sign` signs the tiny test cell's table, and with [table] public_key set
#   * parryd --check and a running parryd accept the signed table; the logger's periodic
#     re-verification keeps running on it and still trips table-invalid on a change in place;
#   * parryd refuses, naming the table and the reason, an unsigned table, a table with a flipped
#     byte, a forged one whose CRCs were recomputed (only the signature catches it), a signature
#     made with another key, and a validly signed table for another cell (the cell hash);
#   * a missing, garbage, private or RSA key file refuses the start as a config error;
#   * parry-flash --public-key installs a signed table with its signature, refuses an unsigned or
#     forged one and leaves the active slot as it was; parryd boots the slots, falling back past
#     an unsigned slot; the same through --to HOST:DIR (stand-ins for ssh and scp).
# Without [table] public_key an unsigned table loads as before.
# Usage: tests/integration/table_signature.sh BUILD_DIR
build=${1:-build}
. tests/integration/lib/parryd_env.sh
tiny_cell "cycle_budget = 0.004
table_check_period = 0.2"
table="$work/tiny.parry"
cp "$work/cell.toml" "$work/unsigned-cell.toml"
printf '\n[table]\npublic_key = "keys/table-signing.pub.pem"\n' >>"$work/cell.toml"

# parryd --check on CELL and TABLE: its exit status in $rc, its output in $work/check.log.
boot() {
    rc=0
    "$build/parryd" --cell "$1" --table "$2" --check >"$work/check.log" 2>&1 || rc=$?
}
refused() {  # TABLE STATUS DETAIL: parryd refuses TABLE with exit status 1, naming STATUS and DETAIL
    boot "$work/cell.toml" "$1"
    [ "$rc" = 1 ] && grep -q "table refused ($2): $1: .*$3" "$work/check.log"
}
log_has() { grep -q "$1" "$work/check.log"; }

"$build/parry-table" keygen --out "$work/keys" >/dev/null
check "keygen: the private key is mode 0600" test "$(stat -c %a "$work/keys/table-signing.key.pem")" = 600
check "keygen: the public key is a PEM public key" grep -q 'BEGIN PUBLIC KEY' "$work/keys/table-signing.pub.pem"
check "keygen: never overwrites a key" sh -c "! '$build/parry-table' keygen --out '$work/keys' 2>/dev/null"

boot "$work/unsigned-cell.toml" "$table"
check "no public_key: an unsigned table loads as before" sh -c "test $rc = 0 && ! grep -q signature '$work/check.log'"
check "unsigned table refused" refused "$table" unsigned "no signature file $table.sig"

"$build/parry-table" sign "$table" --key "$work/keys/table-signing.key.pem" >/dev/null
check "sign: writes TABLE.sig" test -s "$table.sig"
boot "$work/cell.toml" "$table"
check "signed table accepted" test "$rc" = 0
check "signed table: parryd says the signature is ok" log_has "table signature ok (Ed25519, key $work/keys/table-signing.pub.pem)"

# A flipped byte: the CRCs catch it before the signature is looked at.
cp "$table" "$work/flipped.parry"
cp "$table.sig" "$work/flipped.parry.sig"
size=$(wc -c <"$table")
printf 'X' | dd of="$work/flipped.parry" bs=1 seek=$(( size / 3 )) conv=notrunc 2>/dev/null
check "tampered table (flipped byte) refused" refused "$work/flipped.parry" bad-payload-crc "computed"

# A forgery: one tunnel entry changed and both CRCs recomputed; every loader check passes, so
# only the signature can refuse it.
cp "$table" "$work/forged.parry"
cp "$table.sig" "$work/forged.parry.sig"
/usr/bin/python3 - "$work/forged.parry" <<'EOF'
import struct, sys
def crc32c(data, crc=0xFFFFFFFF):
    table = []
    for i in range(256):
        c = i
        for _ in range(8):
            c = (c >> 1) ^ 0x82F63B78 if c & 1 else c >> 1
        table.append(c)
    for b in data:
        crc = table[(crc ^ b) & 0xFF] ^ (crc >> 8)
    return crc ^ 0xFFFFFFFF
path = sys.argv[1]
data = bytearray(open(path, "rb").read())
tunnels_offset, tunnels_size = struct.unpack_from("<QQ", data, 80 + 24)
first = struct.unpack_from("<I", data, tunnels_offset)[0]
entry = next(struct.unpack_from("<I", data, tunnels_offset + 4 * i)[0] for i in range(tunnels_size // 4)
             if struct.unpack_from("<I", data, tunnels_offset + 4 * i)[0] != first)
struct.pack_into("<I", data, tunnels_offset, entry)  # tunnel 0 now answers with another tunnel's entry
struct.pack_into("<I", data, 32, crc32c(data[176:]))
struct.pack_into("<I", data, 36, 0)
struct.pack_into("<I", data, 36, crc32c(data[:176]))
open(path, "wb").write(data)
EOF
boot "$work/unsigned-cell.toml" "$work/forged.parry"
check "forged table passes every check but the signature" test "$rc" = 0
check "forged table (valid CRCs) refused" refused "$work/forged.parry" bad-signature "does not verify"

cp "$table" "$work/badsig.parry"
awk '{ d = substr($2, 1, 1) == "0" ? "1" : "0"; print $1 " " d substr($2, 2) }' "$table.sig" >"$work/badsig.parry.sig"
check "a changed signature digit is refused" refused "$work/badsig.parry" bad-signature "does not verify"

"$build/parry-table" keygen --out "$work/other-keys" >/dev/null
cp "$table" "$work/other-key.parry"
"$build/parry-table" sign "$work/other-key.parry" --key "$work/other-keys/table-signing.key.pem" >/dev/null
check "a signature from another key is refused" refused "$work/other-key.parry" bad-signature "does not verify"

# Another cell (a hashed value differs), same key: the signed table is refused on the cell hash.
sed 's/^radius = 0.05 /radius = 0.051 /' "$work/cell.toml" >"$work/other-cell.toml"
boot "$work/other-cell.toml" "$table"
check "a validly signed table for another cell is refused" sh -c "test $rc = 1 && grep -q 'table refused (cell-mismatch)' '$work/check.log'"

# Key files that are not an Ed25519 public key: a config error, before any table is opened.
key_refused() {  # KEYFILE PATTERN
    sed "s|^public_key = .*|public_key = \"$1\"|" "$work/cell.toml" >"$work/key-cell.toml"
    boot "$work/key-cell.toml" "$table"
    [ "$rc" = 1 ] && grep -q "config: table.public_key: $1: $2" "$work/check.log"
}
: >"$work/empty.pem"
printf 'garbage\n' >"$work/garbage.pem"
openssl genpkey -algorithm RSA -pkeyopt rsa_keygen_bits:2048 -out "$work/rsa.pem" 2>/dev/null
openssl pkey -in "$work/rsa.pem" -pubout -out "$work/rsa.pub.pem"
check "key: missing file" key_refused "$work/missing.pem" "cannot read"
check "key: empty file" key_refused "$work/empty.pem" "empty"
check "key: garbage" key_refused "$work/garbage.pem" "not a PEM public key"
check "key: the private key given as public" key_refused "$work/keys/table-signing.key.pem" "holds a private key"
check "key: an RSA public key" key_refused "$work/rsa.pub.pem" "key type RSA"

# The running daemon: accepts the signed table, re-verifies it periodically, and a change in
# place still trips table-invalid. Exit status 0 at the end: no allocation on a loop thread.
cp "$table" "$work/live.parry"
cp "$table.sig" "$work/live.parry.sig"
table_file="$work/live.parry"
start_parryd --dev
start_robot run:700
check "parryd: IDLE with the signed table" wait_for 5 state_is IDLE
check "parryd: the table is re-verified while running" wait_for 2 table_checks_at_least 2
printf 'XXXXXXXX' | dd of="$work/live.parry" bs=1 seek=$(( size / 2 )) conv=notrunc 2>/dev/null
check "parryd: a change in place trips table-invalid" wait_for 2 state_is 'FAULT (fault: table-invalid)'
stop "$parryd_pid"
check "parryd: exits cleanly (no allocation after init)" test "$stopped_rc" = 0
stop "$robot_pid"
table_file=

# parry-flash --public-key: a signed table goes in with its signature; a bad one changes nothing.
flash() { "$build/parry-flash" "$1" --to "$work/box" --public-key "$work/keys/table-signing.pub.pem" >"$work/flash.log" 2>&1; }
snapshot() { (cd "$work/box" && ls -l --time-style=+%s.%N && cat active && cksum slot-*) 2>/dev/null; }
slots_boot() {
    "$build/parryd" --cell "$work/cell.toml" --slots "$work/box" --check >"$work/check.log" 2>&1 &&
        grep -q "table ok (slot $1)" "$work/check.log" && grep -q 'table signature ok' "$work/check.log"
}
check "flash: a signed table is installed" flash "$table"
check "flash: its signature is installed with it" cmp -s "$table.sig" "$work/box/slot-a.parry.sig"
check "flash: parryd boots slot a, signature ok" slots_boot a
snapshot >"$work/before.txt"
for bad in "$work/unsigned.parry" "$work/forged.parry" "$work/other-key.parry"; do
    [ -f "$bad" ] || cp "$table" "$bad"
    rc=0
    flash "$bad" || rc=$?
    check "flash: $(basename "$bad") refused (status $rc)" sh -c "test $rc = 1 && grep -q 'refusing to flash: $bad: .*signature' '$work/flash.log'"
    snapshot >"$work/after.txt"
    check "flash: $(basename "$bad") left the slots untouched" cmp -s "$work/before.txt" "$work/after.txt"
done
check "flash: parryd still boots slot a" slots_boot a
check "flash: the signed table again goes to slot b" flash "$table"
check "flash: parryd boots slot b, signature ok" slots_boot b
# Without --public-key parry-flash installs an unsigned table into slot a and removes the
# signature slot a's previous table had; a box that requires signatures falls back past it.
check "flash: slot a has a signature before" test -f "$work/box/slot-a.parry.sig"
"$build/parry-flash" "$work/unsigned.parry" --to "$work/box" >"$work/flash.log"
check "flash: the unsigned table's slot keeps no stale signature" test ! -e "$work/box/slot-a.parry.sig"
check "boot: the unsigned active slot a is refused, slot b is used" slots_boot b
check "boot: the fallback says why" grep -q 'fell back to slot b.*slot-a.parry: unsigned' "$work/check.log"
# --to HOST:DIR, through stand-ins for ssh and scp that run the "remote" side locally: the
# signature travels with the table, and an unsigned table removes the slot's old one.
mkdir "$work/fakebin"
printf '%s\n' '#!/bin/sh' 'while [ $# -gt 0 ]; do case "$1" in -o) shift 2 ;; -*) shift ;; *) break ;; esac; done' \
    'shift' 'exec sh -c "$*"' >"$work/fakebin/ssh"
printf '%s\n' '#!/bin/sh' 'while [ $# -gt 0 ]; do case "$1" in -*) shift ;; *) break ;; esac; done' \
    'exec cp "$1" "${2#*:}"' >"$work/fakebin/scp"
chmod +x "$work/fakebin/ssh" "$work/fakebin/scp"
remote_flash() {  # TABLE [--public-key FILE]
    table_arg=$1
    shift
    PATH="$work/fakebin:$PATH" "$build/parry-flash" "$table_arg" --to "fakehost:$work/rbox" "$@" >"$work/flash.log" 2>&1
}
public="$work/keys/table-signing.pub.pem"
check "remote: a signed table is installed" remote_flash "$table" --public-key "$public"
check "remote: its signature is installed with it" cmp -s "$table.sig" "$work/rbox/slot-a.parry.sig"
check "remote: an unsigned table is refused with --public-key" sh -c "! PATH='$work/fakebin:$PATH' '$build/parry-flash' '$work/unsigned.parry' --to 'fakehost:$work/rbox' --public-key '$public' 2>/dev/null"
check "remote: the signed table again goes to slot b" remote_flash "$table"
check "remote: parryd boots slot b, signature ok" sh -c "'$build/parryd' --cell '$work/cell.toml' --slots '$work/rbox' --check 2>&1 | grep -q 'table ok (slot b)'"
check "remote: an unsigned table goes to slot a" remote_flash "$work/unsigned.parry"
check "remote: and slot a's old signature is gone" test ! -e "$work/rbox/slot-a.parry.sig"
check "remote: nothing else left behind" test "$(ls "$work/rbox" | tr '\n' ' ')" = "active slot-a.parry slot-b.parry slot-b.parry.sig "
echo "$pass checks passed"
