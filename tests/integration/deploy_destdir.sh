#!/bin/sh
# `make deploy DESTDIR=...` as a user runs it, into a temp staging root with the tiny test cell:
# every file lands with its mode, the installed cell loads with the flashed table, the unit's
# paths are the installed ones, a second deploy gives the same tree and keeps the first table as
# the fallback slot. Then the --host path with stand-in ssh/scp/sudo on PATH (a real box cannot
# be reached from here), and --dry-run changing nothing.
# Usage: tests/integration/deploy_destdir.sh BUILD_DIR
. tests/integration/lib/check.sh
build=${1:-build}
cell=tests/cells/tiny.toml
root=$work/root
tree() {  # mode, size, checksum of every file under $1, slots aside
    (cd "$1" && find . -path ./var/lib/parry/slots -prune -o -print | sort | while read -r f; do
        if [ -f "$f" ]; then echo "$(stat -c %a "$f") $(cksum <"$f") $f"; else echo "$(stat -c %a "$f") dir $f"; fi
    done)
}

mk deploy BUILD="$build" CELL="$cell" DESTDIR="$root" >"$work/deploy1.log" 2>&1 || { cat "$work/deploy1.log"; exit 1; }
check "make deploy DESTDIR=... succeeds" grep -q "deploy: done: $root" "$work/deploy1.log"

mode_is() { [ -f "$root$2" ] && [ "$(stat -c %a "$root$2")" = "$1" ]; }
for f in /usr/local/bin/parryd /usr/local/bin/parry-flash /usr/local/lib/parry/rt-tune.sh \
    /usr/local/lib/parry/can-up.sh /usr/local/lib/parry/check-rt.sh; do
    check "$f installed, mode 755" mode_is 755 "$f"
done
if [ -x "$build/parryctl" ]; then
    check "/usr/local/bin/parryctl installed, mode 755" mode_is 755 /usr/local/bin/parryctl
fi
for f in /etc/parry/cell.toml /etc/parry/robots/irb1600_6_12.urdf /etc/systemd/system/parryd.service \
    /etc/systemd/system/parry-rt-tune.service; do
    check "$f installed, mode 644" mode_is 644 "$f"
done
check "installed binaries are the built ones" cmp -s "$build/parryd" "$root/usr/local/bin/parryd"
check "installed unit is board/deploy/parryd.service" cmp -s board/deploy/parryd.service "$root/etc/systemd/system/parryd.service"
check "installed cell points at the URDF copy next to it" grep -q '^urdf = "robots/irb1600_6_12.urdf"' "$root/etc/parry/cell.toml"
check "first deploy flashes slot a" sh -c "grep -qx a '$root/var/lib/parry/slots/active' && [ -f '$root/var/lib/parry/slots/slot-a.parry' ]"
check "DESTDIR mode creates no user and runs no systemctl (says so)" \
    sh -c "grep -q \"user 'parry'.* is not created\" '$work/deploy1.log' && grep -q 'systemctl is not run' '$work/deploy1.log'"

# The unit's paths are where things were installed.
exec_start=$(sed -n 's/^ExecStart=//p' "$root/etc/systemd/system/parryd.service")
bin=${exec_start%% *}
unit_cell=$(echo "$exec_start" | sed -n 's/.* --cell \([^ ]*\).*/\1/p')
unit_slots=$(echo "$exec_start" | sed -n 's/.* --slots \([^ ]*\).*/\1/p')
pre=$(sed -n 's/^ExecStartPre=[-+@!:]*\([^ ]*\).*/\1/p' "$root/etc/systemd/system/parryd.service")
check "ExecStart's binary $bin is installed and executable" test -x "$root$bin"
check "ExecStart's --cell $unit_cell is installed" test -f "$root$unit_cell"
check "ExecStart's --slots $unit_slots holds the flashed slots" test -f "$root$unit_slots/active"
check "ExecStartPre's $pre is installed and executable" test -x "$root$pre"

# The installed cell loads, the table in the slots belongs to it: parryd's start-up check.
boot() { "$build/parryd" --cell "$root$unit_cell" --slots "$root$unit_slots" --check; }
boot >"$work/boot1.log" 2>&1 || true
check "parryd --check on the installed cell and slots: table ok (slot a)" grep -q 'table ok (slot a)' "$work/boot1.log"

tree "$root" >"$work/tree1"
cp "$root/var/lib/parry/slots/slot-a.parry" "$work/first.parry"
mk deploy BUILD="$build" CELL="$cell" DESTDIR="$root" >"$work/deploy2.log" 2>&1 || { cat "$work/deploy2.log"; exit 1; }
tree "$root" >"$work/tree2"
cmp -s "$work/tree1" "$work/tree2" || { diff "$work/tree1" "$work/tree2" || true; sed 's/^/    deploy2: /' "$work/deploy2.log"; }
check "a second deploy gives the same tree (modes, bytes), slots aside" cmp -s "$work/tree1" "$work/tree2"
check "a second deploy flashes slot b and keeps slot a as the fallback" \
    sh -c "grep -qx b '$root/var/lib/parry/slots/active' && cmp -s '$work/first.parry' '$root/var/lib/parry/slots/slot-a.parry'"
check "the second deploy's log says the previous table is the fallback" grep -q 'previous table kept in slot a as fallback' "$work/deploy2.log"
boot >"$work/boot2.log" 2>&1 || true
check "parryd --check after the second deploy: table ok (slot b)" grep -q 'table ok (slot b)' "$work/boot2.log"
check "slots hold only slot-a, slot-b, active" sh -c "[ \"\$(ls '$root/var/lib/parry/slots' | tr '\n' ' ')\" = 'active slot-a.parry slot-b.parry ' ]"

# The deploy script itself: the table it was built into by make, reused from here on.
table=$build/tables/tiny.parry
check "make deploy built the cell's own table $table" test -f "$table"

# A cell that names more files (a camera calibration, a table signing key) in folders of its
# own: each lands next to the installed cell, its key rewritten, and the cell loads there; the
# table must verify against the key before any slot changes.
named=$work/named
mkdir -p "$named/cam" "$named/keys"
sed "s|^urdf = .*|urdf = \"$(pwd)/board/robots/irb1600_6_12.urdf\"|" "$cell" >"$named/cell.toml"
printf '\n[camera]\ncalibration = "cam/zed2i.conf"\ncalibration_format = "zed-conf"\n[table]\npublic_key = "keys/table-signing.pub.pem"\n' >>"$named/cell.toml"
cp board/sim/zed2i-sim.conf "$named/cam/zed2i.conf"
"$build/parry-table" keygen --out "$named/keys" >/dev/null
cp "$table" "$named/unsigned.parry"
cp "$table" "$named/signed.parry"
"$build/parry-table" sign "$named/signed.parry" --key "$named/keys/table-signing.key.pem" >/dev/null
named_root=$work/named-root
check "an unsigned table is refused for a cell with public_key, no slot written" \
    sh -c "! sh board/deploy/deploy.sh --build '$build' --cell '$named/cell.toml' --table '$named/unsigned.parry' --destdir '$named_root' >'$work/named0.log' 2>&1 && test ! -e '$named_root/var/lib/parry/slots/active'"
sh board/deploy/deploy.sh --build "$build" --cell "$named/cell.toml" --table "$named/signed.parry" --destdir "$named_root" >"$work/named.log" 2>&1 ||
    { cat "$work/named.log"; exit 1; }
check "the calibration and the public key land next to the installed cell" \
    sh -c "cmp -s '$named/cam/zed2i.conf' '$named_root/etc/parry/zed2i.conf' && cmp -s '$named/keys/table-signing.pub.pem' '$named_root/etc/parry/table-signing.pub.pem' && test ! -e '$named_root/etc/parry/table-signing.key.pem'"
check "their keys name the copies" \
    sh -c "grep -q '^calibration = \"zed2i.conf\"' '$named_root/etc/parry/cell.toml' && grep -q '^public_key = \"table-signing.pub.pem\"' '$named_root/etc/parry/cell.toml'"
check "the signature was flashed with the table" test -f "$named_root/var/lib/parry/slots/slot-a.parry.sig"
"$build/parryd" --cell "$named_root/etc/parry/cell.toml" --slots "$named_root/var/lib/parry/slots" --check >"$work/named-boot.log" 2>&1 || true
check "parryd --check on that installed cell: the signed table is ok (slot a)" grep -q 'table ok (slot a)' "$work/named-boot.log"

# --dry-run changes nothing.
tree "$root" >"$work/tree-before-dry"
ls -l "$root/var/lib/parry/slots" >"$work/slots-before-dry"
sh board/deploy/deploy.sh --dry-run --build "$build" --cell "$cell" --table "$table" --destdir "$root" >"$work/dry.log" 2>&1
tree "$root" >"$work/tree-after-dry"
ls -l "$root/var/lib/parry/slots" >"$work/slots-after-dry"
check "--dry-run prints what it would do and changes nothing" \
    sh -c "grep -q 'would run: .*parry-flash' '$work/dry.log' && cmp -s '$work/tree-before-dry' '$work/tree-after-dry' && cmp -s '$work/slots-before-dry' '$work/slots-after-dry'"
check "deploy.sh refuses to run without --destdir or --host" \
    sh -c "! sh board/deploy/deploy.sh --build '$build' --cell '$cell' --table '$table' >/dev/null 2>&1"
check "make deploy without HOST or DESTDIR refuses" sh -c "! env -u MAKEFLAGS -u MAKELEVEL make --no-print-directory deploy BUILD='$build' CELL='$cell' >/dev/null 2>&1"

# ---- --host, with stand-ins: ssh runs the command here, scp copies, sudo runs as this user ------
bin_dir=$work/bin
mkdir -p "$bin_dir"
cat >"$bin_dir/ssh" <<'EOF'
#!/bin/sh
while [ $# -gt 0 ]; do case "$1" in -o) shift 2 ;; -*) shift ;; *) break ;; esac; done
[ "$1" = fakebox ] || { echo "fake ssh: unknown host $1" >&2; exit 255; }
shift
echo "$*" >>"$FAKE_LOG"
exec sh -c "$*"
EOF
cat >"$bin_dir/scp" <<'EOF'
#!/bin/sh
while [ $# -gt 0 ]; do case "$1" in -*) shift ;; *) break ;; esac; done
echo "scp $*" >>"$FAKE_LOG"
exec cp "$1" "${2#fakebox:}"
EOF
cat >"$bin_dir/sudo" <<'EOF'
#!/bin/sh
echo "sudo $*" >>"$FAKE_LOG"
exec "$@"
EOF
chmod 755 "$bin_dir/ssh" "$bin_dir/scp" "$bin_dir/sudo"
remote=$work/remote
mkdir -p "$remote"
export FAKE_LOG="$work/fake.log"
for n in 1 2; do
    PATH="$bin_dir:$PATH" PARRY_DEPLOY_REMOTE_ROOT=$remote \
        sh board/deploy/deploy.sh --build "$build" --cell "$cell" --table "$table" --host fakebox >"$work/host$n.log" 2>&1 ||
        { cat "$work/host$n.log"; exit 1; }
done
check "--host: the remote install ran through sudo and daemon-reload is announced" \
    sh -c "grep -q '^sudo sh /tmp/parry-deploy' '$FAKE_LOG' && grep -q 'would run: systemctl daemon-reload' '$work/host1.log'"
tree "$remote" >"$work/tree-remote"
cmp -s "$work/tree2" "$work/tree-remote" || diff "$work/tree2" "$work/tree-remote" || true
check "--host installs the same tree (modes, bytes) as DESTDIR mode" cmp -s "$work/tree2" "$work/tree-remote"
check "--host: the table went through parry-flash over ssh, twice: slot b active, slot a kept" \
    sh -c "grep -qx b '$remote/var/lib/parry/slots/active' && cmp -s '$table' '$remote/var/lib/parry/slots/slot-a.parry'"
left=""
for d in $(sed -n 's/^mkdir -m 0700 //p' "$FAKE_LOG"); do [ ! -e "$d" ] || left="$left $d"; done
check "--host: the remote temp dirs are removed" test -z "$left"
check "--host: parryd boots the remote cell and slots" \
    sh -c "'$build/parryd' --cell '$remote/etc/parry/cell.toml' --slots '$remote/var/lib/parry/slots' --check | grep -q 'table ok (slot b)'"
check "--host to an unknown host fails clearly" \
    sh -c "! PATH='$bin_dir:$PATH' PARRY_DEPLOY_REMOTE_ROOT='$remote' sh board/deploy/deploy.sh --build '$build' --cell '$cell' --table '$table' --host otherbox >/dev/null 2>&1"
echo "$pass checks passed"
