#!/bin/sh
# parry-table as a user runs it, on a small real cell: build, determinism, shards + merge,
# inspect with heat-map, query, and clear errors for corrupt tables and broken configs.
# Usage: tests/integration/table_cli.sh BUILD_DIR
. tests/integration/lib/check.sh
build=${1:-build}
tool="$build/parry-table"
cell=tests/cells/tiny.toml

"$tool" build "$cell" -o "$work/full.parry" >"$work/build.log"
cat "$work/build.log"
check "build reports feasible tunnels" grep -q "feasible" "$work/build.log"

for k in 0 1 2; do "$tool" build "$cell" -o "$work/part$k.parry" --shard "$k/3" >/dev/null; done
# One shard again on one thread: a third of the work shows a thread-count dependence as well as
# the whole table would.
"$tool" build "$cell" -o "$work/part0-serial.parry" --shard 0/3 --jobs 1 >/dev/null
check "same inputs give a byte-identical table (2 threads vs 1, shard 0/3)" cmp -s "$work/part0.parry" "$work/part0-serial.parry"
"$tool" merge -o "$work/merged.parry" "$work/part2.parry" "$work/part0.parry" "$work/part1.parry" >/dev/null
check "merged shards are byte-identical to the unsharded build" cmp -s "$work/full.parry" "$work/merged.parry"
check "merging an incomplete set of shards is refused" sh -c "! '$tool' merge -o '$work/x.parry' '$work/part0.parry' '$work/part1.parry' 2>/dev/null"

"$tool" inspect "$work/full.parry" --png "$work/heat.png" --cell "$cell" >"$work/inspect.log"
check "inspect says valid and matches the cell" grep -q "valid (cell hash matches" "$work/inspect.log"
check "inspect writes a PNG" sh -c "head -c 8 '$work/heat.png' | od -An -tx1 | grep -q '89 50 4e 47 0d 0a 1a 0a'"

# A ball thrown from 8 m in front straight at the middle of D_i's front face.
"$tool" query "$work/full.parry" --frame world --p0 8.1,0,1.2 --v0 -16,0,1.4 >"$work/query.log"
cat "$work/query.log"
check "a throw at the front face finds its tunnel" grep -q "^tunnel: outer cell" "$work/query.log"
"$tool" query "$work/full.parry" --frame=world --p0=8.1,0,1.2 --v0=-16,0,1.4 >"$work/query-gnu.log"
check "the GNU --opt=value form, a negative value included, gives the same answer" cmp -s "$work/query.log" "$work/query-gnu.log"
"$tool" query "$work/full.parry" --frame world --p0 8,5,1 --v0 -10,0,2 >"$work/miss.log"
check "a throw that misses the domes says so" grep -q "no tunnel" "$work/miss.log"

cp "$work/full.parry" "$work/corrupt.parry"
printf '\377' | dd of="$work/corrupt.parry" bs=1 seek=300 conv=notrunc 2>/dev/null
check "a corrupted table is reported invalid, naming the check" sh -c "! '$tool' inspect '$work/corrupt.parry' >'$work/corrupt.log'; grep -q 'INVALID.*CRC' '$work/corrupt.log'"
head -c 100 "$work/full.parry" >"$work/short.parry"
check "a truncated table is reported invalid" sh -c "! '$tool' inspect '$work/short.parry' >/dev/null"

sed 's/^cell_size = 0.25/cell_size = 0.5/' "$cell" >"$work/bad.toml"
sed -i 's|"../../board/robots|"'"$PWD"'/board/robots|' "$work/bad.toml"
check "a bad config value names the file and the key" sh -c "! '$tool' build '$work/bad.toml' -o '$work/bad.parry' 2>'$work/bad.log'; grep -q 'bad.toml.*domes.cell_size' '$work/bad.log'"
check "a failed build leaves no output file" test ! -e "$work/bad.parry"

echo "$pass checks passed"
