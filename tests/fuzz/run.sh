#!/bin/sh
# Runs every fuzz target (build/fuzz/<name>) for SECONDS each, JOBS at a time, and prints per
# target: executions, coverage (edges, features), corpus size and crashes. Each target starts from
# its seeds (build/fuzz/seeds/<name>), the corpus earlier runs grew (build/fuzz/corpus/<name>) and
# its regression inputs (tests/fuzz/regressions/<name>, every one replayed first); new crashes land
# in build/fuzz/crashes/<name>/. Exits non-zero on any crash, leak or sanitizer report.
# Usage: tests/fuzz/run.sh BUILD_DIR SECONDS JOBS   (from the repository root)
set -u
build=${1:-build}
seconds=${2:-30}
jobs=${3:-2}
logs=$build/fuzz/logs
mkdir -p "$logs"
start=$(date +%s)

run_one() {  # name: one libFuzzer run, its summary line on stdout
    name=$1
    corpus=$build/fuzz/corpus/$name
    crashes=$build/fuzz/crashes/$name
    mkdir -p "$corpus" "$crashes" "tests/fuzz/regressions/$name"
    dict=""
    [ -f "$build/fuzz/dict/$name.dict" ] && dict="-dict=$build/fuzz/dict/$name.dict"
    # shellcheck disable=SC2086
    ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=1 UBSAN_OPTIONS=print_stacktrace=1 \
        "$build/fuzz/$name" -max_total_time="$seconds" -print_final_stats=1 -timeout=10 -rss_limit_mb=1024 \
        -artifact_prefix="$crashes/" $dict "$corpus" "$build/fuzz/seeds/$name" "tests/fuzz/regressions/$name" \
        >"$logs/$name.log" 2>&1
    rc=$?
    execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$logs/$name.log" | tail -n 1)
    cov=$(grep -o 'cov: [0-9]*' "$logs/$name.log" | tail -n 1 | cut -d' ' -f2)
    ft=$(grep -o 'ft: [0-9]*' "$logs/$name.log" | tail -n 1 | cut -d' ' -f2)
    units=$(find "$corpus" -type f | wc -l)
    found=$(find "$crashes" -type f | wc -l)
    status=ok
    [ "$rc" -ne 0 ] && status=FAILED
    printf '%-20s %-6s %10s execs  cov %5s  ft %6s  corpus %5s  crashes %s\n' "$name" "$status" "${execs:-?}" \
        "${cov:-?}" "${ft:-?}" "$units" "$found"
    if [ "$status" = FAILED ]; then
        grep -E 'ERROR|SUMMARY|runtime error|Test unit written|==[0-9]+==' "$logs/$name.log" | head -n 20 | sed 's/^/    | /'
        return 1
    fi
}

names=""
for b in "$build"/fuzz/*; do
    [ -f "$b" ] && [ -x "$b" ] && [ "$(basename "$b")" != seed-corpus ] && names="$names $(basename "$b")"
done
echo "fuzz: each target ${seconds}s, $jobs at a time; logs in $logs/"
failed=0
set -- $names
while [ $# -gt 0 ]; do
    pids=""
    outs=""
    n=0
    while [ $# -gt 0 ] && [ "$n" -lt "$jobs" ]; do
        out=$logs/$1.summary
        run_one "$1" >"$out" &
        pids="$pids $!"
        outs="$outs $out"
        n=$((n + 1))
        shift
    done
    for p in $pids; do wait "$p" || failed=$((failed + 1)); done
    for o in $outs; do cat "$o"; done
done
echo "fuzz wall time: $(( $(date +%s) - start ))s; $failed target(s) failed"
[ "$failed" -eq 0 ]
