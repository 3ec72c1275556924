#!/bin/sh
# Hand-eye calibration with a board, end to end in the simulated cell, as a user runs it:
# parry-sim camera --board renders a chessboard on the flange at the 15 robot poses of
# board/sim/handeye-poses.txt (sensor noise, blur, distortion) and writes the poses as EGM
# feedback gives them; parry-calib handeye finds the board, solves T_base_camera and must land
# within 5 mm and 0.5 deg of the cell's own mount (the truth). The file it writes loads as the
# cell's [camera] hand_eye. Bad input: too few poses, degenerate poses (J6 alone turning), a
# board not found, a missing image, a robot pose 30 mm off (left out as an outlier).
# Usage: tests/integration/calib_handeye.sh BUILD_DIR
build=${1:-build}
. tests/integration/lib/check.sh
board=chessboard:7x6:0.04
calibrate() {  # IMAGES POSES OUT LOG [more options]
    images=$1 poses=$2 out=$3 log=$4
    shift 4
    "$build/parry-calib" handeye --images "$images" --poses "$poses" --board "$board" --out "$out" \
        --compare board/sim/cell.toml "$@" >"$log" 2>&1
}
within() {  # LOG MM DEG: the --compare line is within MM and DEG
    awk -v mm="$2" -v deg="$3" '/^differs from/ { found = 1; ok = ($(NF - 4) + 0 <= mm && $(NF - 1) + 0 <= deg) }
        END { exit !(found && ok) }' "$1"
}

"$build/parry-sim" camera --board "$board" --poses board/sim/handeye-poses.txt --out "$work/images" >"$work/render.log"
check "parry-sim renders 15 board images and their poses" \
    sh -c "[ \$(ls '$work/images' | grep -c '^board-.*\.png$') -eq 15 ] && [ \$(grep -vc '^#' '$work/images/poses.txt') -eq 15 ]"
calibrate "$work/images" "$work/images/poses.txt" "$work/hand_eye.toml" "$work/calib.log" || { cat "$work/calib.log"; exit 1; }
sed -n 's/^differs from/hand-eye result differs from/p' "$work/calib.log"
check "the board is found in all 15 images" grep -q '^15 of 15 images usable' "$work/calib.log"
check "T_base_camera within 5 mm and 0.5 deg of the truth" within "$work/calib.log" 5 0.5
check "it prints the cell's [camera.T_base_camera] lines" \
    sh -c "grep -q '^\[camera.T_base_camera\]' '$work/calib.log' && grep -q '^rpy = \[' '$work/calib.log'"
# The file is the cell's [camera] hand_eye: a cell using it holds the same mount (0.000 mm off).
sed "s|^calibration = .*|calibration = \"$(pwd)/board/sim/zed2i-sim.conf\"\nhand_eye = \"$work/hand_eye.toml\"|; s|^urdf = .*|urdf = \"$(pwd)/board/robots/irb1600_6_12.urdf\"|; /^\[camera.T_base_camera\]/,/^rpy/d" \
    board/sim/cell.toml >"$work/cell.toml"
"$build/parry-calib" handeye --images "$work/images" --poses "$work/images/poses.txt" --board "$board" \
    --out "$work/again.toml" --compare "$work/cell.toml" >"$work/again.log" 2>&1 || { cat "$work/again.log"; exit 1; }
check "the written file loads as a cell's [camera] hand_eye and holds the result" within "$work/again.log" 0.0005 0.00001

# A robot pose 30 mm off: left out with the reason, the result still within the goal.
awk '!/^#/ && ++n == 5 { $2 = $2 + 30 } { print }' "$work/images/poses.txt" >"$work/off.txt"
calibrate "$work/images" "$work/off.txt" "$work/off.toml" "$work/off.log" || { cat "$work/off.log"; exit 1; }
check "a pose 30 mm off is left out as an outlier, with its residual" grep -q '^board-05.png .*left out: hand-eye outlier: residual' "$work/off.log"
check "... and the rest still gives T_base_camera within 5 mm and 0.5 deg" within "$work/off.log" 5 0.5

# Too few poses.
grep -v '^#' "$work/images/poses.txt" | head -2 >"$work/two.txt"
! calibrate "$work/images" "$work/two.txt" "$work/two.toml" "$work/two.log"
check "two poses: refused, too few poses" grep -q 'too few poses: 2 image(s) with the board found, .* at least 3' "$work/two.log"
check "... and no file written" test ! -e "$work/two.toml"

# Degenerate: J6 alone turns between the poses (every rotation about the flange's axis).
first=$(grep -v '^#' board/sim/handeye-poses.txt | head -1)
for d in -0.3 -0.15 0 0.15 0.3; do echo "$first" | awk -v d="$d" '{ $6 = $6 + d; print }'; done >"$work/j6.txt"
"$build/parry-sim" camera --board "$board" --poses "$work/j6.txt" --out "$work/j6" >/dev/null
! calibrate "$work/j6" "$work/j6/poses.txt" "$work/j6.toml" "$work/j6.log"
check "rotations about one axis only: refused as degenerate poses" grep -q 'degenerate poses: every rotation between the poses is about one axis' "$work/j6.log"

# Board not found: the wrong board spec for these images; and an image that is not there.
# (Three images: OpenCV's search for a grid that is not there takes about a second each.)
grep -v '^#' "$work/images/poses.txt" | head -3 >"$work/three.txt"
! calibrate "$work/images" "$work/three.txt" "$work/wrong.toml" "$work/wrong.log" --board chessboard:9x6:0.04
check "the wrong board: every image rejected, board not found" \
    sh -c "[ \$(grep -c 'rejected: board not found: no 9x6 grid' '$work/wrong.log') -eq 3 ] && grep -q 'too few poses: 0 image' '$work/wrong.log'"
sed 's/^board-03.png/board-99.png/' "$work/images/poses.txt" >"$work/missing.txt"
calibrate "$work/images" "$work/missing.txt" "$work/missing.toml" "$work/missing.log" || { cat "$work/missing.log"; exit 1; }
check "a missing image is rejected by name, the rest calibrates" \
    sh -c "grep -q 'board-99.png  rejected: .*board-99.png: cannot read the image' '$work/missing.log' && grep -q '^14 of 15 images usable' '$work/missing.log'"
printf 'board-01.png 1 2 3 0.5 0.5 0.5\n' >"$work/bad.txt"
! calibrate "$work/images" "$work/bad.txt" "$work/bad.toml" "$work/bad.log"
check "a malformed poses line is named by file and line" grep -q "bad.txt:1: expected IMAGE X Y Z (mm) QW QX QY QZ" "$work/bad.log"
echo "$pass checks passed"
