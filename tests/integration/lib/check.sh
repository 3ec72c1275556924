# The start every integration test shares (sourced): set -eu; a work directory, removed at exit
# with the processes listed in $spawned (KEEP_WORK=1 copies it to /tmp/parryd_keep first);
#   check DESC COMMAND...   runs COMMAND: "ok   DESC" and one more in $pass, or "FAIL DESC", the
#                           file $fail_log names (when set), and the script ends with status 1;
#   mk ARGS...              make ARGS of its own, not a part of the `make test` that may be running
#                           the test.
set -eu
work=$(mktemp -d)
spawned=""
cleanup() {
    for p in $spawned; do kill "$p" 2>/dev/null || true; done
    rm -rf "$work"
}
trap cleanup EXIT
[ -n "${KEEP_WORK:-}" ] && trap "cp -r $work /tmp/parryd_keep; cleanup" EXIT
pass=0
fail_log=""
check() {
    desc=$1
    shift
    if "$@"; then
        pass=$((pass + 1))
        echo "ok   $desc"
    else
        echo "FAIL $desc"
        if [ -n "$fail_log" ]; then echo "--- $fail_log"; cat "$fail_log" 2>/dev/null; fi
        exit 1
    fi
}
mk() { env -u MAKEFLAGS -u MAKELEVEL -u MFLAGS make --no-print-directory "$@"; }
