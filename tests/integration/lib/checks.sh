# Shared by the integration tests that run no parryd (sourced, not run; parryd_env.sh is the
# one for those that do):
#   work    a temporary directory, removed at exit
#   check   DESC COMMAND...   counts a passing check, or prints FAIL and exits 1
#   mk      make ARGS... of its own, not a part of the `make test` that may be running the test
set -eu
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
pass=0
check() {
    desc=$1
    shift
    if "$@"; then pass=$((pass + 1)); echo "ok   $desc"; else echo "FAIL $desc"; exit 1; fi
}
mk() { env -u MAKEFLAGS -u MAKELEVEL -u MFLAGS make --no-print-directory "$@"; }
