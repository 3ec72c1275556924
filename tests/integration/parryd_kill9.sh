#!/bin/sh
# Nothing lost: parryd killed with SIGKILL at a random point of a throw, again and
# again (KILL9_ROUNDS, default 50), against the EGM test robot, one record directory for all.
# After every kill (`parryctl records DIR`):
#   * no record is corrupt, at most one new partial record per kill (the one being written);
#   * every record that was complete before is still there, byte for byte (its checksum);
#   * the restarted parryd numbers its records after the ones already there (none overwritten).
# The kill points are seeded (KILL9_SEED) and spread over the whole throw: before the intercept
# starts, while it streams, in HOLD and RETURNING, and after the record is closed.
# Usage: tests/integration/parryd_kill9.sh BUILD_DIR
build=${1:-build}
. tests/integration/lib/parryd_env.sh
rounds=${KILL9_ROUNDS:-50}
seed=${KILL9_SEED:-7}
tiny_cell
mkdir "$work/rec"
throw="path 0 8 0 0.55 -6 0 6"
records() { "$build/parryctl" records "$work/rec"; }
summary() { records | tail -n 1; }
: >"$work/complete.sums"
kills=0
partials=0
i=1
while [ "$i" -le "$rounds" ]; do
    rm -f "$work/obs"
    mkfifo "$work/obs"
    start_parryd --observations "$work/obs" --record "$work/rec" --dev
    # A fresh robot at home each time: one killed mid-trajectory stands where parryd left it.
    start_robot run:2500
    check "kill $i: parryd up, IDLE" wait_for 5 state_is IDLE
    echo "$throw" >"$work/obs"
    # s after the throw: 0..1.3 (the intercept streams ~0.36 s, holds 0.5 s, returns ~0.36 s).
    delay=$(awk -v s="$seed" -v i="$i" 'BEGIN { srand(s * 1000 + i); printf "%.3f", int(rand() * 1300) / 1000 }')
    sleep "$delay"
    kill -9 "$parryd_pid"
    wait "$parryd_pid" 2>/dev/null || true
    kills=$((kills + 1))
    stop "$robot_pid"
    records >"$work/records.txt" || true
    corrupt=$(awk '$1 == "records" { print $8 }' "$work/records.txt")
    partial=$(awk '$1 == "records" { print $6 }' "$work/records.txt")
    check "kill $i (after ${delay} s): no corrupt record ($(tail -n 1 "$work/records.txt"))" test "$corrupt" = 0
    check "kill $i: at most one new partial record" test "$partial" -le $((partials + 1))
    partials=$partial
    # Every record complete before this kill is still complete and unchanged.
    check "kill $i: the records complete before are intact" sh -c "cd '$work/rec' && { test ! -s '$work/complete.sums' || cksum \$(awk '{ print \$3 }' '$work/complete.sums') | cmp -s - '$work/complete.sums'; }"
    names=$(awk '$2 == "complete" { print $1 }' "$work/records.txt")
    [ -n "$names" ] && (cd "$work/rec" && cksum $names) >"$work/complete.sums"
    i=$((i + 1))
done
complete=$(awk '$1 == "records" { print $4 }' "$work/records.txt")
total=$(awk '$1 == "records" { print $2 }' "$work/records.txt")
echo "kill -9 loop: $kills kills, $total records: $complete complete, $partials partial, 0 corrupt"
check "the loop produced complete and partial records (kill points cover both)" test "$complete" -gt 0 -a "$partials" -gt 0
check "records numbered without reuse: as many files as intercepts started" test "$total" -eq "$(ls "$work/rec" | wc -l)"
# A partial record is told apart from a damaged one: truncate a complete record in the middle of
# a line, and flip one byte of another.
first=$(awk '$2 == "complete" { print $1; exit }' "$work/records.txt")
second=$(awk '$2 == "complete" { n++; if (n == 2) { print $1; exit } }' "$work/records.txt")
head -c 700 "$work/rec/$first" >"$work/rec/intercept-cut.txt"
check "a record cut mid-line reads as partial" sh -c "'$build/parryctl' records '$work/rec' | grep -q '^intercept-cut.txt partial .*the last line is cut'"
size=$(wc -c <"$work/rec/$second")
printf 'Z' | dd of="$work/rec/$second" bs=1 seek=$((size / 2)) conv=notrunc 2>/dev/null
check "a flipped byte reads as corrupt, and parryctl records fails" sh -c "'$build/parryctl' records '$work/rec' | grep -q '^$second corrupt .*CRC-32C' && ! '$build/parryctl' records '$work/rec' >/dev/null"
echo "$pass checks passed"
