#!/bin/sh
# parry-calib limits as a user runs it, on real files: the tiny cell (development mode), one
# joint at one pose against the physical simulated arm:
#   * exit 0; DIR/limits.toml loads as TOML with 6 accelerations and jerks (jerk = 20 x a for the
#     joint identified) and an [egm] lookahead; DIR/report.md lists the excursions; a plot per joint
#     when gnuplot is there;
#   * a production-mode cell is refused (exit 1, says why), nothing written;
#   * --robot with no controller on the cell's [egm] link: exit 1, "does not answer", nothing moved;
#   * a bad --joints is a usage error (exit 2).
# Usage: tests/integration/calib_limits.sh BUILD_DIR
build=${1:-build}
. tests/integration/lib/parryd_env.sh

tiny_cell "mode = \"development\""
rc=0
"$build/parry-calib" limits --cell "$work/cell.toml" --out "$work/out" --joints 1 --poses mid >"$work/out.txt" 2>"$work/err.txt" || rc=$?
cat "$work/out.txt" "$work/err.txt" | tail -5
check "parry-calib limits exits 0 (got $rc)" test "$rc" -eq 0
check "limits.toml has 6 accelerations" awk -F'[][]' '/^acceleration = / { n = split($2, a, ","); exit n == 6 ? 0 : 1 }' "$work/out/limits.toml"
check "  and 6 jerks, 20 x the first acceleration" awk -F'[][]' '/^acceleration = / { split($2, a, ",") }
    /^jerk = / { split($2, j, ","); exit (j[1] / a[1] > 19.9 && j[1] / a[1] < 20.1) ? 0 : 1 }' "$work/out/limits.toml"
check "  and an [egm] lookahead" grep -q '^lookahead = 0\.0[0-9]' "$work/out/limits.toml"
check "report.md lists the excursions" grep -q '^| J1 | mid | 5 |' "$work/out/report.md"
if command -v gnuplot >/dev/null 2>&1; then check "a plot of J1" test -s "$work/out/joint1.png"; fi

sed 's/^mode = "development"/mode = "production"/' "$work/cell.toml" >"$work/production.toml"
grep -q '^mode = "production"' "$work/production.toml" || printf '\n[realtime]\nmode = "production"\n' >>"$work/production.toml"
rc=0
"$build/parry-calib" limits --cell "$work/production.toml" --out "$work/refused" --joints 1 --poses mid >/dev/null 2>"$work/err.txt" || rc=$?
check "a production-mode cell is refused (exit $rc)" test "$rc" -eq 1
check "  and says why" grep -q 'development mode only' "$work/err.txt"
check "  nothing written" test ! -e "$work/refused/limits.toml"
rc=0
"$build/parry-calib" limits --robot --cell "$work/cell.toml" --out "$work/silent" --joints 1 --poses mid >/dev/null 2>"$work/err.txt" || rc=$?
check "--robot with no controller there exits 1 (got $rc)" test "$rc" -eq 1
check "  and says the controller does not answer" grep -q 'does not answer.*nothing moved' "$work/err.txt"
rc=0
"$build/parry-calib" limits --cell "$work/cell.toml" --out "$work/out" --joints 7 >/dev/null 2>"$work/err.txt" || rc=$?
check "--joints 7 is a usage error (exit $rc)" test "$rc" -eq 2
echo "calib_limits: $pass checks passed"
