#!/bin/sh
# parry-calib hsv as a user runs it, on a simulated cell the band was never tuned on: a green
# ball (the default cell's is orange) among yellow-green clutter of the ball's size and shapes
# ([camera.sim] distractor_rgb; the default cell's clutter is the ball's own colour). The band
# is proposed from three recorded throws and must then detect >= 99 % of the frames with the
# ball in view, with <= 0.1 % of the frames holding a false blob, on four other throws (other
# seeds: other clutter, other paths). The same from the ball marked by hand (--roi): the
# simulator's boxes of the blurred ball, each moved by up to a pixel and grown by up to one, as
# a user's are, in two frames of three (the others unmarked). Then bad input: a recording cut
# short, one of another size, a --recording without its --truth or --roi, ROI lines that are
# malformed, outside the eye, or name a frame the recording lacks.
# Usage: tests/integration/calib_hsv.sh BUILD_DIR
build=${1:-build}
. tests/integration/lib/check.sh
sed -e "s|^urdf = .*|urdf = \"$(pwd)/board/robots/irb1600_6_12.urdf\"|" \
    -e "s|^calibration = .*|calibration = \"$(pwd)/board/sim/zed2i-sim.conf\"|" \
    -e 's|^hsv_lower = .*|hsv_lower = [0.0, 0.0, 0.0]|' -e 's|^hsv_upper = .*|hsv_upper = [180.0, 255.0, 255.0]|' \
    -e 's|^ball_rgb = .*|ball_rgb = [40.0, 170.0, 80.0]|' \
    -e 's|^distractors = .*|distractors = 10\ndistractor_rgb = [150.0, 185.0, 40.0]|' board/sim/cell.toml >"$work/cell.toml"
record() {  # SEED: $work/SEED.rec, its truth $work/SEED.csv and the ball's boxes $work/SEED.boxes
    "$build/parry-sim" camera --cell "$work/cell.toml" --record "$work/$1.rec" --truth "$work/$1.csv" \
        --roi "$work/$1.boxes" --seed "$1" >/dev/null
}
# SEED: the boxes as a hand marks them (seeded): each edge up to a pixel off, one frame in three
# left unmarked, clamped to the 672x376 eye.
hand_marked() {
    awk -F, -v seed="$1" 'BEGIN { srand(seed); OFS = "," }
        /^#/ || NF == 1 { print; next }
        rand() < 1 / 3 { next }
        { out = $1
          for (e = 0; e < 2; e++) {
              x = $(2 + 4 * e) + int(rand() * 3) - 1; y = $(3 + 4 * e) + int(rand() * 3) - 1
              w = $(4 + 4 * e) + int(rand() * 2); h = $(5 + 4 * e) + int(rand() * 2)
              if (x < 0) x = 0; if (y < 0) y = 0; if (x + w > 672) w = 672 - x; if (y + h > 376) h = 376 - y
              out = out "," x "," y "," w "," h
          }
          print out }' "$work/$1.boxes" >"$work/$1.roi"
}
pairs() { for s in "$@"; do printf ' --recording %s/%s.rec --truth %s/%s.csv' "$work" "$s" "$work" "$s"; done; }
for s in 11 12 13; do record $s; done
# shellcheck disable=SC2046
"$build/parry-calib" hsv $(pairs 11 12 13) --cell "$work/cell.toml" --out "$work/band" >"$work/propose.log" 2>&1 ||
    { cat "$work/propose.log"; exit 1; }
sed -n '/^hsv_lower/p; /^hsv_upper/p; /^min_pixels/p; /^expected/p' "$work/propose.log"
check "it proposes hsv_lower, hsv_upper and min_pixels (band.toml)" \
    sh -c "grep -q '^hsv_lower = \[' '$work/band/band.toml' && grep -q '^hsv_upper = \[' '$work/band/band.toml' && grep -q '^min_pixels = [0-9]' '$work/band/band.toml'"
check "it prints the detection and false-blob rates it expects" grep -q '^expected (the other frames, not used for the fit): detection .* false-blob frames' "$work/propose.log"
check "it writes mask PNGs beside their frames" \
    sh -c "[ \$(ls '$work/band' | grep -c -- '-mask.png\$') -ge 2 ] && [ \$(ls '$work/band' | grep -c -- '-frame.png\$') -ge 2 ]"

# The proposal in the cell, judged on throws it has not seen.
grep -v '^hsv_lower\|^hsv_upper\|^min_pixels' "$work/cell.toml" | sed "/^\[camera\]/r $work/band/band.toml" >"$work/tuned.toml"
for s in 31 32 33 34; do record $s; done
# shellcheck disable=SC2046
"$build/parry-calib" hsv $(pairs 31 32 33 34) --cell "$work/tuned.toml" --out "$work/judge" --evaluate >"$work/judge.log" 2>&1 ||
    { cat "$work/judge.log"; exit 1; }
sed -n 's/^on all frames/unseen throws/p' "$work/judge.log"
rates() {  # the detection at least $1 %, the false-blob frames at most $2 %
    awk -v d="$1" -v f="$2" '/^on all frames/ { det = $5 + 0; fal = $(NF - 4) + 0; found = 1 }
        END { exit !(found && det >= d && fal <= f) }' "$work/judge.log"
}
check "on unseen throws: >= 99 % of the ball-in-view frames detected, <= 0.1 % frames with a false blob" rates 99 0.1

# The band from the ball marked by hand, judged on the same unseen throws. The frames to mark
# it in, as a user gets them:
"$build/parry-calib" frames --recording "$work/11.rec" --out "$work/frames-11" >"$work/frames.log"
check "parry-calib frames writes every frame as SEQUENCE.png" sh -c \
    "[ \$(ls '$work/frames-11' | grep -c '^[0-9]*\.png\$') -eq \$(( \$(wc -l <'$work/11.csv') - 1 )) ] && grep -q 'eyes of 672x376 side by side' '$work/frames.log'"
for s in 11 12 13; do hand_marked $s; done
rois() { for s in "$@"; do printf ' --recording %s/%s.rec --roi %s/%s.roi' "$work" "$s" "$work" "$s"; done; }
check "the hand-marked boxes cover most frames of the throws" sh -c "[ \$(cat '$work/11.roi' '$work/12.roi' '$work/13.roi' | grep -vc '^#') -ge 60 ]"
# shellcheck disable=SC2046
"$build/parry-calib" hsv $(rois 11 12 13) --cell "$work/cell.toml" --out "$work/band-roi" >"$work/propose-roi.log" 2>&1 ||
    { cat "$work/propose-roi.log"; exit 1; }
sed -n '/^hsv_lower/p; /^hsv_upper/p; /^min_pixels/p; /^expected/p' "$work/propose-roi.log" | sed 's/^/roi: /'
grep -v '^hsv_lower\|^hsv_upper\|^min_pixels' "$work/cell.toml" | sed "/^\[camera\]/r $work/band-roi/band.toml" >"$work/tuned-roi.toml"
# shellcheck disable=SC2046
"$build/parry-calib" hsv $(pairs 31 32 33 34) --cell "$work/tuned-roi.toml" --out "$work/judge-roi" --evaluate >"$work/judge.log" 2>&1 ||
    { cat "$work/judge.log"; exit 1; }
sed -n 's/^on all frames/unseen throws, band from hand-marked boxes/p' "$work/judge.log"
check "from hand-marked boxes, on unseen throws: >= 99 % detected, <= 0.1 % frames with a false blob" rates 99 0.1

# Bad input.
head -c 1000000 "$work/31.rec" >"$work/cut.rec"
! "$build/parry-calib" hsv --recording "$work/cut.rec" --truth "$work/31.csv" --cell "$work/cell.toml" --out "$work/x" >"$work/cut.log" 2>&1
check "a recording cut short: refused, naming the frame" grep -q 'cut.rec: frame 1: cut short inside its pixels' "$work/cut.log"
sed -e 's/^width = 672 /width = 1280 /' -e 's/^height = 376/height = 720/' "$work/cell.toml" >"$work/hd.toml"
! "$build/parry-calib" hsv --recording "$work/31.rec" --truth "$work/31.csv" --cell "$work/hd.toml" --out "$work/x" >"$work/size.log" 2>&1
check "a recording of another size than the cell's camera: refused with both sizes" grep -q 'frames of 1344x376, .* gives 2560x720' "$work/size.log"
! "$build/parry-calib" hsv --recording "$work/31.rec" --cell "$work/cell.toml" --out "$work/x" >"$work/pair.log" 2>&1
check "a --recording without its --truth or --roi: refused" grep -q 'every --recording FILE needs its --truth CSV or --roi FILE' "$work/pair.log"
bad_roi() {  # LINE: the ROI file holding it, refused; the message in $work/roi.log
    printf '# a comment\n%s\n' "$1" >"$work/bad.roi"
    ! "$build/parry-calib" hsv --recording "$work/31.rec" --roi "$work/bad.roi" --cell "$work/cell.toml" --out "$work/x" >"$work/roi.log" 2>&1
}
bad_roi "5,100,100,8"
check "an ROI line with 4 numbers: refused, naming the line" grep -q 'bad.roi:2: expected SEQUENCE or SEQUENCE,X,Y,W,H,X,Y,W,H' "$work/roi.log"
bad_roi "5,100,100,8,8,668,100,8,8"
check "a box reaching outside the eye: refused, with the eye's size" grep -q "bad.roi:2: the right eye's box .* is not inside its 672x376 image" "$work/roi.log"
bad_roi "9999,100,100,8,8,90,100,8,8"
check "a frame the recording lacks: refused" grep -q 'bad.roi:2: frame 9999 is not in the recording' "$work/roi.log"
echo "$pass checks passed"
