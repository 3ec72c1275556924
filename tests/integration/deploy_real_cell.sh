#!/bin/sh
# The real cell (board/irb1600-zed2i) deployed as shipped: `make deploy` stops before building
# anything, naming the missing camera calibration and the two ways to get one. With a sample
# calibration the test supplies (the simulated ZED's factory file, which has the HD section the
# real cell's 1280x720 mode reads) in a copy of the cell, the same command installs it and
# parryd's start-up check passes on the installed cell and slots.
# Usage: tests/integration/deploy_real_cell.sh BUILD_DIR
build=${1:-build}
. tests/integration/lib/check.sh

cell=board/irb1600-zed2i/cell.toml
if mk deploy BUILD="$build" CELL="$cell" DESTDIR="$work/shipped" >"$work/shipped.log" 2>&1; then
    cat "$work/shipped.log"
    check "the shipped real cell (no calibration file) is refused" false
fi
check "the error names the missing calibration file" grep -q "its calibration file .*/board/irb1600-zed2i/SN00000000.conf does not exist" "$work/shipped.log"
check "... and says how to get the ZED's factory file by serial number" grep -q "calib.stereolabs.com/?SN=<serial>" "$work/shipped.log"
check "... or an OpenCV stereo calibration" grep -q 'stereoCalibrate YAML.*calibration_format = "opencv-yaml"' "$work/shipped.log"
check "nothing was built or installed before the refusal" \
    sh -c "! grep -q 'parry-table build' '$work/shipped.log' && test ! -e '$work/shipped'"

# A copy of the cell beside a copy of the robots folder (its URDF path is ../robots/...), with
# the mtimes kept so the cell's table is built once and reused by later runs.
mkdir -p "$work/board"
cp -rp board/irb1600-zed2i board/robots "$work/board/"
cp board/sim/zed2i-sim.conf "$work/board/irb1600-zed2i/SN00000000.conf"
root=$work/root
mk deploy BUILD="$build" CELL="$work/board/irb1600-zed2i/cell.toml" DESTDIR="$root" >"$work/deploy.log" 2>&1 ||
    { cat "$work/deploy.log"; exit 1; }
check "make deploy of the real cell with a calibration succeeds" grep -q "deploy: done: $root" "$work/deploy.log"
check "the calibration lands next to the installed cell" cmp -s board/sim/zed2i-sim.conf "$root/etc/parry/SN00000000.conf"
check "the installed cell names it" grep -q '^calibration = "SN00000000.conf"' "$root/etc/parry/cell.toml"
"$build/parryd" --cell "$root/etc/parry/cell.toml" --slots "$root/var/lib/parry/slots" --check >"$work/boot.log" 2>&1 || true
check "parryd --check on the installed real cell: table ok (slot a)" grep -q "cell 'irb1600-zed2i'.*table ok (slot a)" "$work/boot.log"
echo "$pass checks passed"
