#!/bin/sh
# Measures the box's scheduling latency with cyclictest, optionally under load (stress-ng), and
# gives a verdict: against a threshold, or against the cell's cycle budget.
#
#   check-rt.sh [--loops N | --seconds S] [--interval US] [--cpu N] [--priority P] [--stress N] (MAX_US | --cell CELL.toml)
#
# Defaults: 10000 loops (10 s) at a 1000 us interval, SCHED_FIFO priority 80, memory locked,
# one measuring thread per CPU (-S), or a single thread pinned to --cpu (the isolated RT CPU).
# --seconds S: S seconds of loops at the interval. --stress N: the measurement runs under
# stress-ng load (N CPU workers, one I/O and one memory worker) for its whole length, the way the
# box is loaded in use (camera, perception) or worse.
# MAX_US: PASS when the worst wake-up latency is at most MAX_US. --cell CELL.toml: the verdict of
# the cell instead: parryd wakes for each 4 ms EGM cycle and its work may take [realtime]
# cycle_budget, so PASS when the worst latency plus the cycle budget fits in the 4000 us cycle;
# the thread is pinned to the cell's control_cpu (-1: the last CPU) unless --cpu says otherwise.
# (On this project's non-RT 2-core VM the idle worst case was 25-430 us.)
#
# Prints one line per measuring thread and a verdict. Exit: 0 PASS, 1 FAIL, 2 usage, a bad cell,
# or cyclictest/stress-ng missing or unable to run (needs root, or LimitRTPRIO / RLIMIT_MEMLOCK
# large enough).
set -eu

loops=10000
seconds=""
interval=1000
cpu=""
priority=80
stress=0
cell=""
egm_cycle_us=4000
usage() {
    echo "usage: check-rt.sh [--loops N | --seconds S] [--interval US] [--cpu N] [--priority P] [--stress N] (MAX_US | --cell CELL.toml)" >&2
    exit 2
}
number() { case "$1" in ''|*[!0-9]*) echo "check-rt: '$1' is not a number" >&2; exit 2 ;; esac; }
while [ $# -gt 1 ]; do
    case "$1" in
        --loops) loops=$2; number "$loops" ;;
        --seconds) seconds=$2; number "$seconds" ;;
        --interval) interval=$2; number "$interval" ;;
        --cpu) cpu=$2; number "$cpu" ;;
        --priority) priority=$2; number "$priority" ;;
        --stress) stress=$2; number "$stress" ;;
        --cell) cell=$2 ;;
        *) usage ;;
    esac
    shift 2
done
[ "$interval" -gt 0 ] || usage
[ -z "$seconds" ] || loops=$((seconds * 1000000 / interval))
if [ -n "$cell" ]; then
    [ $# -eq 0 ] || usage
    [ -f "$cell" ] || { echo "check-rt: cell $cell not found" >&2; exit 2; }
    # [realtime] cycle_budget (s) and control_cpu, as the cell sets them (parryd's defaults otherwise).
    value() { awk -v key="$1" '/^[[:space:]]*\[/ { section = $0; gsub(/[[:space:]]/, "", section) }
        section == "[realtime]" { line = $0; sub(/#.*/, "", line); split(line, kv, "=")
            k = kv[1]; gsub(/[[:space:]]/, "", k); if (k == key) { v = kv[2]; gsub(/[[:space:]]/, "", v); print v } }' "$cell"; }
    budget=$(value cycle_budget)
    budget=${budget:-0.002}
    budget_us=$(awk -v b="$budget" 'BEGIN { if (b + 0 > 0) printf "%d", b * 1e6 + 0.5; else print "" }')
    [ -n "$budget_us" ] || { echo "check-rt: $cell: [realtime] cycle_budget = '$budget' is not a number of s" >&2; exit 2; }
    [ "$budget_us" -lt "$egm_cycle_us" ] || { echo "check-rt: $cell: cycle_budget $budget_us us leaves nothing of the $egm_cycle_us us EGM cycle" >&2; exit 2; }
    max_us=$((egm_cycle_us - budget_us))
    if [ -z "$cpu" ]; then
        cpu=$(value control_cpu)
        cpu=${cpu:--1}
        if [ "$cpu" = -1 ]; then
            possible=$(cat /sys/devices/system/cpu/possible 2>/dev/null || echo 0)
            cpu=${possible##*-}
            cpu=${cpu##*,}
        fi
        number "$cpu"
    fi
else
    [ $# -eq 1 ] || usage
    max_us=$1
fi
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
stress_pid=""
trap 'rm -f "$out"; [ -z "$stress_pid" ] || kill "$stress_pid" 2>/dev/null || true' EXIT
if [ "$stress" -gt 0 ]; then
    if ! command -v stress-ng >/dev/null 2>&1; then
        echo "check-rt: stress-ng not found: install the Debian package stress-ng (make deps does)" >&2
        exit 2
    fi
    # Longer than the measurement; stopped as soon as cyclictest ends.
    stress-ng --cpu "$stress" --io 1 --vm 1 --vm-bytes 64M --timeout $((loops * interval / 1000000 + 10))s --quiet &
    stress_pid=$!
    echo "check-rt: under load: stress-ng --cpu $stress --io 1 --vm 1 --vm-bytes 64M (pid $stress_pid)"
fi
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
if [ -n "$stress_pid" ]; then
    kill "$stress_pid" 2>/dev/null || true
    wait "$stress_pid" 2>/dev/null || true
    stress_pid=""
fi
what="$loops loops, $interval us interval"
[ "$stress" -eq 0 ] || what="$what, under stress-ng load"
if [ -n "$cell" ]; then
    verdict="max latency $worst us + cycle budget $budget_us us = $((worst + budget_us)) us"
    if [ "$worst" -le "$max_us" ]; then
        echo "check-rt: PASS: $verdict <= the $egm_cycle_us us EGM cycle ($cell, CPU $cpu; $what)"
        exit 0
    fi
    echo "check-rt: FAIL: $verdict > the $egm_cycle_us us EGM cycle ($cell, CPU $cpu; $what)"
    exit 1
fi
if [ "$worst" -le "$max_us" ]; then
    echo "check-rt: PASS: max latency $worst us <= $max_us us ($what)"
    exit 0
fi
echo "check-rt: FAIL: max latency $worst us > $max_us us ($what)"
exit 1
