#!/bin/sh
# The deployment files of board/deploy/ and board/check-rt.sh: the systemd unit verifies, every
# script parses, rt-tune.sh's dry run changes nothing and its real run is idempotent (on a fake
# /proc + /sys tree), can-up.sh fails clearly without CAN, check-rt.sh measures and decides.
# Usage: tests/integration/deploy_files.sh BUILD_DIR
. tests/integration/lib/check.sh
build=${1:-build}
repo=$(pwd)
skip() { echo "skip $*"; }

unit=board/deploy/parryd.service

# ---- the unit ------------------------------------------------------------------------------
for key in 'Type=notify' 'NotifyAccess=main' 'Restart=on-failure' 'WatchdogSec=' 'LimitRTPRIO=' \
    'LimitMEMLOCK=infinity' 'CPUAffinity=' 'ExecStart=/usr/local/bin/parryd --cell '; do
    check "unit sets $key" grep -q "^$key" "$unit"
done
check "unit's ExecStart passes --cell and --slots" grep -Eq '^ExecStart=.* --cell [^ ]+ --slots [^ ]+' "$unit"

if command -v systemd-analyze >/dev/null 2>&1; then
    # The installed paths do not exist on a build machine: verify a copy whose ExecStart runs the
    # freshly built parryd (its start-up check, the only mode it has today) and whose
    # ExecStartPre runs the repository's can-up.sh. Any warning counts as a failure, since
    # systemd-analyze exits 0 on unknown keys and unparsable values.
    mkdir -p "$work/unit" "$work/slots"
    sed -e "s#^ExecStart=/usr/local/bin/parryd --cell [^ ]* --slots [^ ]*#ExecStart=$repo/$build/parryd --cell $repo/tests/cells/tiny.toml --slots $work/slots --check#" \
        -e "s#/usr/local/lib/parry/can-up.sh#$repo/board/deploy/can-up.sh#" "$unit" >"$work/unit/parryd.service"
    check "the copy's ExecStart points at $build/parryd" grep -q "^ExecStart=$repo/$build/parryd " "$work/unit/parryd.service"
    verify_copy() { systemd-analyze verify "$work/unit/parryd.service" >"$work/verify.log" 2>&1 && [ ! -s "$work/verify.log" ]; }
    if ! verify_copy; then sed 's/^/    | /' "$work/verify.log"; fi
    check "systemd-analyze verify: the unit (ExecStart = $build/parryd) is clean" verify_copy
    # The original, as shipped: its only complaint may be the binaries that are not installed here.
    cp "$unit" "$work/parryd.service"
    systemd-analyze verify "$work/parryd.service" >"$work/verify-orig.log" 2>&1 || true
    check "systemd-analyze verify: the shipped unit complains only about the uninstalled binaries" \
        sh -c "! grep -v -e '/usr/local/bin/parryd is not executable' -e '/usr/local/lib/parry/can-up.sh is not executable' '$work/verify-orig.log' | grep -q ."
else
    skip "systemd-analyze verify: systemd-analyze is not installed (command -v systemd-analyze failed)"
fi

# The ExecStart's argument form is the one parryd takes: flash a tiny table and run the copy's
# command line (with --check, parryd's start-up check).
# Any valid table will do here: without INSAT detours it builds in seconds.
"$build/parry-table" build tests/cells/tiny.toml -o "$work/t.parry" --insat off >/dev/null
"$build/parry-flash" "$work/t.parry" --to "$work/slots" >/dev/null
check "parryd accepts the unit's --cell/--slots arguments" \
    sh -c "'$build/parryd' --cell tests/cells/tiny.toml --slots '$work/slots' --check | grep -q 'table ok'"

# ---- every script parses -------------------------------------------------------------------
for s in board/deploy/*.sh board/check-rt.sh tests/integration/deploy_files.sh; do
    check "sh -n $s" sh -n "$s"
done

# ---- rt-tune.sh ----------------------------------------------------------------------------
snapshot() {  # the machine state rt-tune.sh could change
    for f in /proc/irq/default_smp_affinity /proc/irq/*/smp_affinity_list \
        /sys/devices/system/cpu/cpu*/cpufreq/scaling_governor; do
        [ -r "$f" ] && printf '%s %s\n' "$f" "$(cat "$f" 2>/dev/null)"
    done
    if command -v systemctl >/dev/null 2>&1; then systemctl is-active irqbalance 2>/dev/null || true; fi
}
snapshot >"$work/before"
check "rt-tune.sh --dry-run succeeds" sh -c "sh board/deploy/rt-tune.sh --dry-run >'$work/dry.log' 2>&1"
check "rt-tune.sh --dry-run says it changed nothing" grep -q 'dry run done: nothing was changed' "$work/dry.log"
check "rt-tune.sh --dry-run prints the kernel command line guidance or finds it set" \
    grep -Eq 'isolcpus=domain,managed_irq|has isolcpus=' "$work/dry.log"
snapshot >"$work/after"
check "rt-tune.sh --dry-run left IRQ affinities and governors as they were" cmp -s "$work/before" "$work/after"

# A fake 2-CPU box: the real run changes what differs, a second run changes nothing.
fake=$work/fake
mkdir -p "$fake/proc/irq/10" "$fake/proc/irq/11" "$fake/proc/sys/kernel" \
    "$fake/sys/devices/system/cpu/cpu0/cpufreq" "$fake/sys/devices/system/cpu/cpu1/cpufreq"
echo "0-1" >"$fake/sys/devices/system/cpu/possible"
echo "quiet" >"$fake/proc/cmdline"
echo "3" >"$fake/proc/irq/default_smp_affinity"
echo "0-1" >"$fake/proc/irq/10/smp_affinity_list"
echo "0" >"$fake/proc/irq/11/smp_affinity_list"
echo "950000" >"$fake/proc/sys/kernel/sched_rt_runtime_us"
echo "powersave" >"$fake/sys/devices/system/cpu/cpu0/cpufreq/scaling_governor"
echo "performance" >"$fake/sys/devices/system/cpu/cpu1/cpufreq/scaling_governor"
RT_TUNE_ROOT=$fake sh board/deploy/rt-tune.sh --dry-run >"$work/fake-dry.log" 2>&1
check "rt-tune.sh --dry-run on a fake box writes nothing" \
    sh -c "grep -qx 3 '$fake/proc/irq/default_smp_affinity' && grep -qx powersave '$fake/sys/devices/system/cpu/cpu0/cpufreq/scaling_governor'"
RT_TUNE_ROOT=$fake sh board/deploy/rt-tune.sh >"$work/fake1.log" 2>&1
check "rt-tune.sh on a fake box: IRQs to CPU 0, governor performance, 3 values changed" \
    sh -c "grep -qx 1 '$fake/proc/irq/default_smp_affinity' && grep -qx 0 '$fake/proc/irq/10/smp_affinity_list' && grep -qx performance '$fake/sys/devices/system/cpu/cpu0/cpufreq/scaling_governor' && grep -q 'done: 3 value(s) changed' '$work/fake1.log'"
check "rt-tune.sh prints the isolcpus line for the RT CPU" \
    grep -q 'isolcpus=domain,managed_irq,1 nohz_full=1 rcu_nocbs=1 irqaffinity=0' "$work/fake1.log"
RT_TUNE_ROOT=$fake sh board/deploy/rt-tune.sh >"$work/fake2.log" 2>&1
check "rt-tune.sh is idempotent: the second run changes nothing" grep -q 'done: 0 value(s) changed' "$work/fake2.log"
check "rt-tune.sh refuses an unknown argument" sh -c "! sh board/deploy/rt-tune.sh --bogus >/dev/null 2>&1"

# ---- can-up.sh -----------------------------------------------------------------------------
if [ ! -d /proc/net/can ]; then
    set +e
    sh board/deploy/can-up.sh can0 500000 >"$work/can.log" 2>&1
    rc=$?
    set -e
    check "can-up.sh without kernel CAN fails (exit 3) and says why" \
        sh -c "[ $rc -eq 3 ] && grep -q 'no CAN support in this kernel' '$work/can.log'"
else
    skip "can-up.sh no-CAN case: this kernel has CAN (/proc/net/can exists)"
fi
check "can-up.sh refuses a bad bitrate" sh -c "sh board/deploy/can-up.sh can0 fast >/dev/null 2>&1; [ \$? -eq 2 ]"

# ---- check-rt.sh ---------------------------------------------------------------------------
if command -v cyclictest >/dev/null 2>&1; then
    check "check-rt.sh with 100 loops and a generous threshold: PASS" \
        sh -c "sh board/check-rt.sh --loops 100 1000000 >'$work/rt.log' 2>&1 && grep -q 'check-rt: PASS: max latency' '$work/rt.log'"
    sed -n 's/^check-rt: PASS: /     measured here: /p' "$work/rt.log"
    check "check-rt.sh with a 0 us threshold: FAIL, exit 1" \
        sh -c "sh board/check-rt.sh --loops 100 --cpu 0 0 >'$work/rt0.log' 2>&1; [ \$? -eq 1 ] && grep -q 'check-rt: FAIL: max latency' '$work/rt0.log'"
else
    check "check-rt.sh without cyclictest says so (exit 2)" \
        sh -c "sh board/check-rt.sh --loops 100 1000 2>&1 | grep -q 'cyclictest not found'"
fi
check "check-rt.sh rejects a missing threshold" sh -c "sh board/check-rt.sh --loops 10 >/dev/null 2>&1; [ \$? -eq 2 ]"
# The cell's verdict: worst latency + [realtime] cycle_budget against the 4 ms EGM cycle, its exit
# status the one the printed sum calls for; then one second under stress-ng load.
if command -v cyclictest >/dev/null 2>&1; then
    sed 's/^cycle_budget = .*/cycle_budget = 0.0035/' board/irb1600-zed2i/cell.toml >"$work/rt-cell.toml"
    sh board/check-rt.sh --seconds 1 --cell "$work/rt-cell.toml" >"$work/rtc.log" 2>&1 && rtc=0 || rtc=$?
    sed -n 's/^check-rt: \(PASS\|FAIL\): /     measured here: \1 /p' "$work/rtc.log"
    verdict_matches() {
        awk -v rc="$rtc" '/^check-rt: (PASS|FAIL): max latency/ { sum = $13 + 0; seen = 1; pass = ($2 == "PASS:")
            ok = (pass == (sum <= 4000)) && (rc == (pass ? 0 : 1)) && $10 == 3500 && $5 + $10 == sum }
            END { exit !(seen && ok) }' "$work/rtc.log"
    }
    check "check-rt.sh --cell: latency + the cell's 3500 us budget against 4000 us, exit status to match" verdict_matches
    if command -v stress-ng >/dev/null 2>&1; then
        sh board/check-rt.sh --seconds 1 --stress 1 --cell "$work/rt-cell.toml" >"$work/rts.log" 2>&1 || true
        check "check-rt.sh --stress 1: measured under stress-ng load, with a verdict" \
            sh -c "grep -q '^check-rt: under load: stress-ng' '$work/rts.log' && grep -q '^check-rt: \(PASS\|FAIL\): .*under stress-ng load' '$work/rts.log'"
    else
        skip "check-rt.sh --stress: stress-ng is not installed (make deps installs it)"
    fi
fi
check "check-rt.sh --cell: a missing cell is a usage error" sh -c "sh board/check-rt.sh --cell '$work/none.toml' >/dev/null 2>&1; [ \$? -eq 2 ]"

# ---- the rt-tune oneshot unit ----------------------------------------------------------------
rt_unit=board/deploy/parry-rt-tune.service
for key in 'Type=oneshot' 'RemainAfterExit=yes' 'Before=parryd.service' 'ExecStart=/usr/local/lib/parry/rt-tune.sh'; do
    check "parry-rt-tune.service sets $key" grep -q "^$key" "$rt_unit"
done
check "parryd.service wants parry-rt-tune.service and starts after it" \
    sh -c "grep -q '^Wants=.*parry-rt-tune.service' '$unit' && grep -q '^After=.*parry-rt-tune.service' '$unit'"
check "the rt-tune unit's script is where deploy installs the scripts (can-up.sh's folder)" \
    sh -c "[ \"\$(dirname \$(sed -n 's/^ExecStart=//p' '$rt_unit'))\" = \"\$(dirname \$(sed -n 's/^ExecStartPre=[-+@!:]*\([^ ]*can-up\.sh\).*/\1/p' '$unit'))\" ]"
if command -v systemd-analyze >/dev/null 2>&1; then
    sed "s#^ExecStart=/usr/local/lib/parry/rt-tune.sh#ExecStart=$repo/board/deploy/rt-tune.sh --dry-run#" "$rt_unit" >"$work/unit/parry-rt-tune.service"
    check "systemd-analyze verify: parry-rt-tune.service (ExecStart = the repository's rt-tune.sh) is clean" \
        sh -c "systemd-analyze verify '$work/unit/parry-rt-tune.service' >'$work/verify-rt.log' 2>&1 && [ ! -s '$work/verify-rt.log' ]"
fi

echo "$pass checks passed"
