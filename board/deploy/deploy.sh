#!/bin/sh
# Installs parry on the controller box: into a local staging root (DESTDIR) or onto a box over ssh.
#
#   deploy.sh [--dry-run] [--build DIR] --cell CELL.toml --table FILE (--destdir DIR | --host HOST)
#
# What goes where (the cell and slot paths are read from the unit's ExecStart, so the unit and the
# installed files cannot disagree):
#   BUILD/parryd, BUILD/parryctl (if built), BUILD/parry-flash   -> /usr/local/bin/          0755
#   CELL.toml                                   -> /etc/parry/cell.toml (the unit's --cell)  0644
#   the cell's URDF                             -> /etc/parry/robots/NAME.urdf                0644
#       (the installed cell.toml's `urdf =` is rewritten to "robots/NAME.urdf": relative paths
#        are relative to the cell file's folder, so the installed cell loads where it lands)
#   the files the cell names in calibration =, hand_eye =, public_key =
#                                               -> /etc/parry/NAME (keys rewritten to NAME)   0644
#   board/deploy/parryd.service, parry-rt-tune.service -> /etc/systemd/system/              0644
#   rt-tune.sh, can-up.sh, board/check-rt.sh    -> /usr/local/lib/parry/                      0755
#   FILE (and FILE.sig), through parry-flash    -> /var/lib/parry/slots (the unit's --slots):
#       A/B slots, the table in use stays as the fallback; with public_key = in the cell,
#       parry-flash --public-key refuses a table whose signature does not verify
#
# --destdir DIR: everything under DIR, owned by whoever runs this (no root needed). The system
#   user "parry" is NOT created (only a note is printed) and systemctl is not run.
# --host HOST: the same files are staged into a local temp dir by this script (--destdir mode),
#   packed into one tarball, copied with scp, and installed on HOST by a small script run with
#   `sudo` (install -o root -g root; useradd --system parry if missing; the slots folder is owned
#   by the ssh login user so parry-flash can write it without root; systemctl daemon-reload).
#   Then parry-flash flashes the table with --to HOST:SLOTS. parryd is not (re)started: the
#   script prints the systemctl command for that.
# --dry-run: prints every step and changes nothing (builds nothing, copies nothing).
#
# Idempotent: a second run installs the same files again (same bytes, same modes); only the table
# flash differs, on purpose: it goes to the other slot and keeps the previous table as fallback.
#
# PARRY_DEPLOY_REMOTE_ROOT (tests only): with --host, a directory prefixed to every path on the
# "remote" side, so the ssh path can be exercised with stand-in ssh/scp/sudo on PATH. In that mode
# the remote script creates no user and runs no systemctl; it prints what it would do.
set -eu

me=deploy
say() { echo "$me: $*"; }
die() { echo "$me: error: $*" >&2; exit 1; }
usage() {
    echo "usage: deploy.sh [--dry-run] [--build DIR] --cell CELL.toml --table FILE (--destdir DIR | --host HOST)" >&2
    exit 2
}

dry_run=0
build=build
cell=""
table=""
destdir=""
host=""
no_flash=0
check_inputs=0
while [ $# -gt 0 ]; do
    case "$1" in
        --dry-run) dry_run=1 ;;
        --build) [ $# -ge 2 ] || usage; build=$2; shift ;;
        --cell) [ $# -ge 2 ] || usage; cell=$2; shift ;;
        --table) [ $# -ge 2 ] || usage; table=$2; shift ;;
        --destdir) [ $# -ge 2 ] || usage; destdir=$2; shift ;;
        --host) [ $# -ge 2 ] || usage; host=$2; shift ;;
        --no-flash) no_flash=1 ;;  # internal: the staging step of --host
        --check-inputs) check_inputs=1 ;;  # make deploy, before it builds the table: the cell's files only
        -h|--help) usage ;;
        *) echo "$me: unknown argument '$1'" >&2; usage ;;
    esac
    shift
done
[ -n "$cell" ] || { echo "$me: --cell is required" >&2; usage; }
[ -n "$table" ] || [ "$no_flash" -eq 1 ] || [ "$check_inputs" -eq 1 ] || { echo "$me: --table is required" >&2; usage; }
if [ -n "$destdir" ] && [ -n "$host" ]; then die "give --destdir or --host, not both"; fi
if [ -z "$destdir" ] && [ -z "$host" ] && [ "$check_inputs" -eq 0 ]; then
    die "give --destdir DIR (a local staging root) or --host HOST (over ssh); refusing to install into / of this machine"
fi
case "$host" in -*|*[\ \'\"\\\;\|\&\$\`]*) die "bad host '$host'" ;; esac

here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
unit=$here/parryd.service
rt_unit=$here/parry-rt-tune.service
[ -f "$unit" ] && [ -f "$rt_unit" ] || die "$unit or $rt_unit not found"

# ---- where things go: read from the unit ---------------------------------------------------
exec_start=$(sed -n 's/^ExecStart=//p' "$unit")
[ -n "$exec_start" ] || die "$unit has no ExecStart="
bin_path=${exec_start%% *}
bin_dir=$(dirname "$bin_path")
cell_dest=$(echo "$exec_start" | sed -n 's/.* --cell \([^ ]*\).*/\1/p')
slots_dest=$(echo "$exec_start" | sed -n 's/.* --slots \([^ ]*\).*/\1/p')
[ -n "$cell_dest" ] && [ -n "$slots_dest" ] || die "$unit: ExecStart lacks --cell PATH or --slots DIR"
can_up_path=$(sed -n 's/^ExecStartPre=[-+@!:]*\([^ ]*can-up\.sh\).*/\1/p' "$unit")
lib_dir=$(dirname "${can_up_path:-/usr/local/lib/parry/can-up.sh}")
etc_dir=$(dirname "$cell_dest")
unit_dir=/etc/systemd/system

# ---- inputs --------------------------------------------------------------------------------
[ -f "$cell" ] || die "cell $cell not found"
cell_dir=$(cd "$(dirname "$cell")" && pwd)
urdf_rel=$(sed -n 's/^[[:space:]]*urdf[[:space:]]*=[[:space:]]*"\([^"]*\)".*/\1/p' "$cell")
[ -n "$urdf_rel" ] || die "$cell: no 'urdf = \"...\"' line"
[ "$(echo "$urdf_rel" | wc -l)" -eq 1 ] || die "$cell: more than one 'urdf =' line"
case "$urdf_rel" in /*) urdf_src=$urdf_rel ;; *) urdf_src=$cell_dir/$urdf_rel ;; esac
[ -f "$urdf_src" ] || die "$cell: its URDF $urdf_src does not exist"
urdf_name=$(basename "$urdf_src")
urdf_dest=$etc_dir/robots/$urdf_name
# The other files a cell names (camera calibration, hand-eye calibration, the table signing
# public key) go next to the installed cell, their keys rewritten to the bare file name.
# What to do about a missing file, by the key that names it.
how_to_get() {  # KEY FILE
    case "$1" in
        calibration)
            echo "the stereo camera's calibration. A ZED: its factory file, by the serial number on the" \
                "camera's label (ZED_Explorer prints it too), from https://calib.stereolabs.com/?SN=<serial>," \
                "saved as SN<serial>.conf next to the cell with calibration = \"SN<serial>.conf\" and" \
                "calibration_format = \"zed-conf\". Any other camera (or a ZED calibrated anew): an OpenCV" \
                "stereoCalibrate YAML (K1 D1 K2 D2 R T, T in metres) with calibration_format = \"opencv-yaml\"" \
                "(board/irb1600-zed2i/COMMISSIONING.md, camera calibration)" ;;
        hand_eye)
            echo "the camera's mount from build/parry-calib handeye --images DIR --poses FILE --out $(basename "$2")" \
                "(board/irb1600-zed2i/COMMISSIONING.md, hand-eye), or drop hand_eye = and give [camera.T_base_camera]" ;;
        public_key)
            echo "the table signing key's public half: build/parry-table keygen --out DIR writes" \
                "DIR/table-signing.pub.pem (board/README.md, signing tables)" ;;
    esac
}
cell_files=""   # "key:source" pairs
flash_key=""
cell_file_names=""
for key in calibration hand_eye public_key; do
    value=$(sed -n "s/^[[:space:]]*$key[[:space:]]*=[[:space:]]*\"\([^\"]*\)\".*/\1/p" "$cell")
    [ -n "$value" ] || continue
    [ "$(echo "$value" | wc -l)" -eq 1 ] || die "$cell: more than one '$key =' line"
    case "$value" in /*) src=$value ;; *) src=$cell_dir/$value ;; esac
    [ -f "$src" ] || die "$cell: its $key file $src does not exist: $(how_to_get "$key" "$src")"
    name=$(basename "$src")
    case " $cell_file_names " in *" $name "*) die "$cell: two files named $name: rename one" ;; esac
    cell_files="$cell_files $key:$src"
    cell_file_names="$cell_file_names $name"
    # A cell that wants signed tables gets none flashed that would not verify on the box.
    if [ "$key" = public_key ]; then flash_key="--public-key $src"; fi
done
if [ "$check_inputs" -eq 1 ]; then
    say "the files $cell names are there: $urdf_rel$cell_file_names"
    exit 0
fi

bins=""
for b in parryd parryctl parry-flash; do
    if [ -x "$build/$b" ]; then
        bins="$bins $b"
    elif [ "$b" = parryctl ]; then
        say "note: $build/parryctl is not built (tools/ctl/ absent?): not installed"
    elif [ "$dry_run" -eq 1 ]; then
        say "warning: $build/$b is missing (dry run: continuing)"
        bins="$bins $b"
    else
        die "$build/$b is missing: run make first (make deploy builds it)"
    fi
done
if [ "$no_flash" -eq 0 ]; then
    [ -f "$table" ] || [ "$dry_run" -eq 1 ] || die "table $table not found: run make table CELL=$cell"
fi
scripts="$here/rt-tune.sh $here/can-up.sh $repo/board/check-rt.sh"

run() {
    if [ "$dry_run" -eq 1 ]; then echo "$me: would run: $*"; else "$@"; fi
}

# ---- --destdir: install into a root we own ---------------------------------------------------
stage_into() {  # ROOT
    root=$1
    say "installing into $root/ (cell $cell, table ${table:-none})"
    run mkdir -p "$root"
    run install -d -m 0755 "$root$bin_dir" "$root$etc_dir" "$root$etc_dir/robots" "$root$unit_dir" \
        "$root$lib_dir" "$root$slots_dest"
    for b in $bins; do
        run install -m 0755 "$build/$b" "$root$bin_dir/$b"
    done
    for s in $scripts; do
        run install -m 0755 "$s" "$root$lib_dir/$(basename "$s")"
    done
    run install -m 0644 "$unit" "$root$unit_dir/parryd.service"
    run install -m 0644 "$rt_unit" "$root$unit_dir/parry-rt-tune.service"
    run install -m 0644 "$urdf_src" "$root$urdf_dest"
    rewrite="s#^\([[:space:]]*urdf[[:space:]]*=[[:space:]]*\)\"[^\"]*\"#\1\"robots/$urdf_name\"#"
    for pair in $cell_files; do
        key=${pair%%:*}
        src=${pair#*:}
        run install -m 0644 "$src" "$root$etc_dir/$(basename "$src")"
        rewrite="$rewrite;s#^\([[:space:]]*$key[[:space:]]*=[[:space:]]*\)\"[^\"]*\"#\1\"$(basename "$src")\"#"
    done
    # The cell with its URDF path pointing at the copy next to it (the hash covers the URDF's
    # bytes, not its path, so the table still belongs to the installed cell), and the same for
    # the other files it names.
    if [ "$dry_run" -eq 1 ]; then
        say "would write $root$cell_dest: $cell with urdf = \"robots/$urdf_name\" (was \"$urdf_rel\")${cell_file_names:+ and$cell_file_names next to it}"
    else
        tmp=$root$cell_dest.tmp.$$
        sed "$rewrite" "$cell" >"$tmp"
        chmod 0644 "$tmp"
        mv -f "$tmp" "$root$cell_dest"
        say "wrote $root$cell_dest (urdf = \"robots/$urdf_name\", was \"$urdf_rel\")"
    fi
}

if [ -n "$destdir" ]; then
    case "$destdir" in /*) ;; *) destdir=$(pwd)/$destdir ;; esac
    destdir=${destdir%/}
    [ -n "$destdir" ] || die "--destdir / is not a staging root; use --host to install a box"
    stage_into "$destdir"
    if [ "$no_flash" -eq 0 ]; then
        say "note: DESTDIR mode: the system user 'parry' (User= in the unit) is not created;" \
            "on the box: useradd --system --user-group --no-create-home --home-dir /var/lib/parry --shell /usr/sbin/nologin parry"
        # The installed cell must load and the table must belong to it, before any slot changes.
        run "$build/parryd" --cell "$destdir$cell_dest" --table "$table" --check
        run "$build/parry-flash" "$table" $flash_key --to "$destdir$slots_dest"
        say "note: DESTDIR mode: systemctl is not run (on the box: systemctl daemon-reload && systemctl enable --now parryd)"
        say "done: $destdir"
    fi
    exit 0
fi

# ---- --host: stage locally, copy one tarball, install remotely with sudo -----------------------
rroot=${PARRY_DEPLOY_REMOTE_ROOT:-}
stage=$(mktemp -d "${TMPDIR:-/tmp}/parry-deploy.XXXXXX")
trap 'rm -rf "$stage"' EXIT
say "staging the files for $host in $stage"
if [ "$dry_run" -eq 1 ]; then
    sh "$0" --dry-run --no-flash --build "$build" --cell "$cell" --destdir "$stage/root"
else
    sh "$0" --no-flash --build "$build" --cell "$cell" --destdir "$stage/root" >"$stage/stage.log" ||
        { cat "$stage/stage.log" >&2; die "staging failed"; }
fi

# The staged cell must load and the table must belong to it, before anything leaves this machine.
run "$build/parryd" --cell "$stage/root$cell_dest" --table "$table" --check

# The remote half: ROOT (empty on a real box) and the login user who will own the slots folder.
cat >"$stage/remote-install.sh" <<EOF
#!/bin/sh
# parry remote install (written by board/deploy/deploy.sh); run as root through sudo.
set -eu
here=\$(cd "\$(dirname "\$0")" && pwd)
root=\$1
login=\$2
say() { echo "deploy@\$(hostname): \$*"; }
if [ "\$(id -u)" -eq 0 ]; then own="-o root -g root"; else own=""; say "not root: files keep their owner (test mode)"; fi
install_all() {  # MODE DIR FILE...
    mode=\$1; dir=\$2; shift 2
    install -d -m 0755 \$own "\$root\$dir"
    for f in "\$@"; do install -m "\$mode" \$own "\$here/root\$dir/\$f" "\$root\$dir/\$f"; say "installed \$root\$dir/\$f (\$mode)"; done
}
install_all 0755 $bin_dir $bins
install_all 0755 $lib_dir $(for s in $scripts; do basename "$s"; done | tr '\n' ' ')
install_all 0644 $unit_dir parryd.service parry-rt-tune.service
install_all 0644 $etc_dir/robots $urdf_name
install_all 0644 $etc_dir $(basename "$cell_dest")$cell_file_names
if [ -n "\$root" ]; then
    say "test root \$root: would run: useradd --system --user-group --no-create-home --home-dir /var/lib/parry --shell /usr/sbin/nologin parry (if missing)"
elif id parry >/dev/null 2>&1; then
    say "user parry exists"
else
    useradd --system --user-group --no-create-home --home-dir /var/lib/parry --shell /usr/sbin/nologin parry
    say "created system user parry"
fi
# parry-flash writes the slots as the ssh login user; parryd (user parry) only reads them.
install -d -m 0755 "\$root$(dirname "$slots_dest")"
install -d -m 0755 "\$root$slots_dest"
if [ "\$(id -u)" -eq 0 ]; then chown "\$login" "\$root$slots_dest"; fi
say "slots folder \$root$slots_dest (owner \$login)"
if [ -n "\$root" ]; then
    say "test root \$root: would run: systemctl daemon-reload"
else
    systemctl daemon-reload
    say "ran systemctl daemon-reload"
fi
EOF

tarball=$stage/parry-deploy.tar
if [ "$dry_run" -eq 0 ]; then
    tar -C "$stage" -cf "$tarball" root remote-install.sh
fi
ssh_opts="-o BatchMode=yes"
# The remote temp dir is named by this run: one mkdir, one scp, one sudo run, one cleanup.
rtmp=/tmp/parry-deploy.$$.$(date +%s)
run ssh $ssh_opts "$host" "mkdir -m 0700 $rtmp"
run scp -q -B "$tarball" "$host:$rtmp/parry-deploy.tar"
# -t: sudo may need to ask for a password on the box's terminal.
run ssh -t $ssh_opts "$host" "cd $rtmp && tar -xf parry-deploy.tar && sudo sh $rtmp/remote-install.sh '$rroot' \"\$(id -un)\"; rc=\$?; rm -rf $rtmp; exit \$rc"
run "$build/parry-flash" "$table" $flash_key --to "$host:$rroot$slots_dest"
say "done: $host. parryd was not (re)started; to start it now: ssh -t $host sudo systemctl enable --now parryd" \
    "(or: sudo systemctl restart parryd if it was running)"
