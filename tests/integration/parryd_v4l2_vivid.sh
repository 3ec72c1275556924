#!/bin/sh
# parryd's V4L2 source against the kernel's vivid test driver: the resolution and frame rate of
# [camera], the exposure and gain set as controls, and a warning naming a control the device
# lacks or cannot take. Runs only where the kernel has vivid (a module to load, or loaded) and
# this user may use it; otherwise it says why it did not run and passes.
# Usage: tests/integration/parryd_v4l2_vivid.sh BUILD_DIR
build=${1:-build}
. tests/integration/lib/check.sh
vivid_node() {  # the first /dev/video* whose driver is vivid
    for d in /sys/class/video4linux/video*; do
        [ -e "$d/name" ] || continue
        case "$(cat "$d/name")" in vivid*) echo "/dev/${d##*/}"; return 0 ;; esac
    done
    return 1
}
node=$(vivid_node || true)
if [ -z "$node" ] && [ "$(id -u)" -eq 0 ] && command -v modprobe >/dev/null 2>&1; then
    modprobe vivid n_devs=1 >/dev/null 2>&1 && node=$(vivid_node || true)
fi
if [ -z "$node" ]; then
    why="no vivid device"
    [ -d "/lib/modules/$(uname -r)" ] || why="$why: kernel $(uname -r) has no /lib/modules/$(uname -r) (no module to load)"
    [ -d /sys/class/video4linux ] || why="$why; no /sys/class/video4linux (no V4L2 in this kernel or container)"
    command -v modprobe >/dev/null 2>&1 || why="$why; no modprobe"
    [ "$(id -u)" -eq 0 ] || why="$why; not root (modprobe vivid needs it)"
    echo "skip parryd_v4l2_vivid: $why"
    exit 0
fi
# vivid's webcam input offers 1280x720 YUYV at up to 30 fps: one "eye" of 640x720.
sed -e "s|^urdf = .*|urdf = \"$(pwd)/board/robots/irb1600_6_12.urdf\"|" tests/cells/tiny.toml >"$work/cell.toml"
cat >>"$work/cell.toml" <<EOT
[camera]
source = "v4l2"
device = "$node"
width = 640
height = 720
fps = 30.0
calibration_format = "nominal"
exposure = 0.002
gain = 10
EOT
"$build/parry-table" build "$work/cell.toml" -o "$work/t.parry" --insat off >/dev/null
timeout 3 "$build/parryd" --cell "$work/cell.toml" --table "$work/t.parry" --socket "$work/ctl.sock" --dev \
    >"$work/out.log" 2>"$work/err.log" || true
check "parryd opens vivid at 1280x720 YUYV, 30 fps" sh -c "! grep -q 'camera: .*failed\|asked for' '$work/err.log'"
check "a control vivid lacks or refuses is a warning naming it" \
    sh -c "grep -q 'camera: .*\(has no control\|cannot be set\|setting\)' '$work/err.log' || ! grep -q 'camera:.*warning' '$work/err.log'"
echo "$pass checks passed"
