#!/bin/sh
# Runs every unit test binary and every integration test once, prints one line per suite and a
# final "N passed, N failed" line; exits non-zero if anything failed.
# Usage: tests/run-all.sh BUILD_DIR [UNITS [INTEGRATION]]
#   UNITS        all (default): every BUILD_DIR/tests/* binary; none: no unit test
#   INTEGRATION  a shell pattern of tests/integration/*.sh names (default *)
# For a sanitizer tree (build/asan, build/tsan) every report of the sanitizers, in whichever
# process of a test it happens (parryd, a test robot), goes to BUILD_DIR/sanitizer-logs/ and
# fails that test. Each test gets TEST_TIMEOUT seconds (600); a test still running then fails.
set -u
build=${1:-build}
units=${2:-all}
integration=${3:-*}
san_logs="$build/sanitizer-logs"
rm -rf "$san_logs"
mkdir -p "$san_logs"
san_logs=$(cd "$san_logs" && pwd)
# verify_asan_link_order=0: parryd_clockstep preloads libfaketime ahead of the ASan runtime.
export ASAN_OPTIONS="detect_leaks=1:verify_asan_link_order=0:log_path=$san_logs/asan"
export LSAN_OPTIONS="suppressions=$(pwd)/tests/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:log_path=$san_logs/ubsan"
export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:log_path=$san_logs/tsan"
passed=0
failed=0
failed_names=""
test_timeout=${TEST_TIMEOUT:-600}
log_dir="$build/test-logs"
mkdir -p "$log_dir"
start=$(date +%s)

run() {  # name, command...
    name=$1
    shift
    t0=$(date +%s)
    mkdir -p "$log_dir/$(dirname "$name")"
    reports_before=$(ls "$san_logs" | wc -l)
    # A test that hangs (a FIFO nobody opens, a process that never exits) fails instead of
    # stalling the whole run.
    if timeout -k 10 "$test_timeout" "$@" >"$log_dir/$name.log" 2>&1 &&
        [ "$(ls "$san_logs" | wc -l)" -eq "$reports_before" ]; then
        status=ok
        passed=$((passed + 1))
    else
        status=FAILED
        failed=$((failed + 1))
        failed_names="$failed_names $name"
    fi
    printf '%-36s %-6s %4ss\n' "$name" "$status" "$(( $(date +%s) - t0 ))"
    if [ "$status" = FAILED ]; then
        tail -n 40 "$log_dir/$name.log" | sed 's/^/    | /'
        for r in $(ls -t "$san_logs" | head -n 2); do head -n 30 "$san_logs/$r" | sed 's/^/    | /'; done
    fi
}

for t in "$build"/tests/*; do
    [ "$units" = all ] && [ -x "$t" ] || continue
    run "unit/$(basename "$t")" "$t" --gtest_brief=1
done
for t in tests/integration/$integration.sh; do
    [ -f "$t" ] || continue
    run "integration/$(basename "$t" .sh)" sh "$t" "$build"
done

echo "test wall time: $(( $(date +%s) - start ))s; logs in $log_dir/"
[ -n "$failed_names" ] && echo "failed:$failed_names"
echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
