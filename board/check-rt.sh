#!/bin/sh
# Measures the box's scheduling latency with cyclictest and compares the worst case with a
# threshold.
#
#   check-rt.sh [--loops N] [--interval US] [--cpu N] [--priority P] MAX_US
#
# Defaults: 10000 loops (10 s) at a 1000 us interval, SCHED_FIFO priority 80, memory locked,
# one measuring thread per CPU (-S), or a single thread pinned to --cpu (the isolated RT CPU).
# parryd's EGM cycle is 4 ms; waking up late by MAX_US eats into it, so a sensible threshold on
# an RT kernel is 100 us or less. (On this project's non-RT 2-core VM the idle worst case was
# 25-430 us.) Run it while the box is loaded the way it is in use (camera, perception).
#
# Prints one line per measuring thread and a verdict. Exit: 0 PASS, 1 FAIL, 2 usage or cyclictest
# missing or unable to run (needs root, or LimitRTPRIO / RLIMIT_MEMLOCK large enough).
set -eu

loops=10000
interval=1000
cpu=""
priority=80
usage() {
    echo "usage: check-rt.sh [--loops N] [--interval US] [--cpu N] [--priority P] MAX_US" >&2
    exit 2
}
number() { case "$1" in ''|*[!0-9]*) echo "check-rt: '$1' is not a number" >&2; exit 2 ;; esac; }
while [ $# -gt 1 ]; do
    case "$1" in
        --loops) loops=$2; number "$loops" ;;
        --interval) interval=$2; number "$interval" ;;
        --cpu) cpu=$2; number "$cpu" ;;
        --priority) priority=$2; number "$priority" ;;
        *) usage ;;
    esac
    shift 2
done
[ $# -eq 1 ] || usage
max_us=$1
number "$max_us"
[ "$loops" -gt 0 ] || usage

if ! command -v cyclictest >/dev/null 2>&1; then
    echo "check-rt: cyclictest not found: install the Debian package rt-tests (make deps does)" >&2
    exit 2
fi

# -m lock memory (no page faults while measuring), -p SCHED_FIFO priority, -i interval, -l loops,
# -q print only the summary; -S one thread per CPU, each pinned; -a/-t1 a single pinned thread.
if [ -n "$cpu" ]; then
    threads="-a $cpu -t 1"
else
    threads="-S"
fi
out=$(mktemp)
trap 'rm -f "$out"' EXIT
# shellcheck disable=SC2086
if ! cyclictest -m -q -p "$priority" -i "$interval" -l "$loops" $threads >"$out" 2>&1; then
    sed 's/^/check-rt: cyclictest: /' "$out" >&2
    echo "check-rt: cyclictest failed (SCHED_FIFO and mlockall need root or LimitRTPRIO/LimitMEMLOCK)" >&2
    exit 2
fi
# Summary lines look like:  T: 0 ( 1234) P:80 I:1000 C:  10000 Min:  7 Act:  10 Avg:  12 Max:  44
grep '^T:' "$out" | sed 's/^/check-rt: /' || true
worst=$(awk '/^T:/ { for (i = 1; i < NF; i++) if ($i == "Max:") { if ($(i + 1) + 0 > m) m = $(i + 1) + 0; n++ } }
             END { if (n) print m; else print "" }' "$out")
if [ -z "$worst" ]; then
    echo "check-rt: could not read a Max: figure from cyclictest's output" >&2
    cat "$out" >&2
    exit 2
fi
if [ "$worst" -le "$max_us" ]; then
    echo "check-rt: PASS: max latency $worst us <= $max_us us ($loops loops, $interval us interval)"
    exit 0
fi
echo "check-rt: FAIL: max latency $worst us > $max_us us ($loops loops, $interval us interval)"
exit 1
