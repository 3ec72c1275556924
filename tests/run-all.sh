#!/bin/sh
# Runs every unit test binary and every integration test once, prints one line per suite and a
# final "N passed, N failed" line; exits non-zero if anything failed.
# Usage: tests/run-all.sh BUILD_DIR
set -u
build=${1:-build}
passed=0
failed=0
failed_names=""
log_dir="$build/test-logs"
mkdir -p "$log_dir"
start=$(date +%s)

run() {  # name, command...
    name=$1
    shift
    t0=$(date +%s)
    mkdir -p "$log_dir/$(dirname "$name")"
    if "$@" >"$log_dir/$name.log" 2>&1; then
        status=ok
        passed=$((passed + 1))
    else
        status=FAILED
        failed=$((failed + 1))
        failed_names="$failed_names $name"
    fi
    printf '%-36s %-6s %4ss\n' "$name" "$status" "$(( $(date +%s) - t0 ))"
    if [ "$status" = FAILED ]; then tail -n 40 "$log_dir/$name.log" | sed 's/^/    | /'; fi
}

for t in "$build"/tests/*; do
    [ -x "$t" ] || continue
    run "unit/$(basename "$t")" "$t" --gtest_brief=1
done
for t in tests/integration/*.sh; do
    [ -f "$t" ] || continue
    run "integration/$(basename "$t" .sh)" sh "$t" "$build"
done

echo "test wall time: $(( $(date +%s) - start ))s; logs in $log_dir/"
[ -n "$failed_names" ] && echo "failed:$failed_names"
echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
