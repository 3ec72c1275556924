#!/bin/sh
# Real-time tuning of the parry controller box, run once per boot before parryd starts
# (for instance from a oneshot unit ordered Before=parryd.service, or by hand).
#
#   rt-tune.sh [--dry-run] [--rt-cpus LIST] [--housekeeping LIST]
#
# LIST is a kernel CPU list ("1", "2-3", "1,3"). Defaults: the last CPU is the real-time CPU,
# all others are housekeeping CPUs. With --dry-run the script only prints what it would do
# (and needs no root). Without it, it needs root.
#
# Idempotent: every step reads the current value first and writes only when it differs, so
# running it twice changes nothing the second time.
#
# It never edits the boot loader and never reboots: the kernel command line can only be
# changed by the administrator (step 1 prints what to add).
#
# RT_TUNE_ROOT (tests only): a directory prefixed to every /proc and /sys path, so the script
# can be exercised against a fake tree without touching the machine. With it, root is not needed.
set -eu

dry_run=0
rt_cpus=""
hk_cpus=""
root="${RT_TUNE_ROOT:-}"

usage() {
    echo "usage: rt-tune.sh [--dry-run] [--rt-cpus LIST] [--housekeeping LIST]" >&2
    exit 2
}
while [ $# -gt 0 ]; do
    case "$1" in
        --dry-run) dry_run=1 ;;
        --rt-cpus) [ $# -ge 2 ] || usage; rt_cpus=$2; shift ;;
        --housekeeping) [ $# -ge 2 ] || usage; hk_cpus=$2; shift ;;
        -h|--help) usage ;;
        *) echo "rt-tune: unknown argument '$1'" >&2; usage ;;
    esac
    shift
done

if [ "$dry_run" -eq 0 ] && [ -z "$root" ] && [ "$(id -u)" -ne 0 ]; then
    echo "rt-tune: needs root (or use --dry-run to see what it would do)" >&2
    exit 1
fi

changed=0
say() { echo "rt-tune: $*"; }

# set_value FILE VALUE WHAT: write VALUE to FILE unless it already holds it. Dry run: print only.
# A kernel that refuses a value (EINVAL, EIO: e.g. a per-CPU IRQ that cannot move) is reported,
# not fatal: the remaining steps still run.
set_value() {
    file=$1
    value=$2
    what=$3
    if [ ! -e "$file" ]; then
        say "skip   $what: $file does not exist"
        return 0
    fi
    current=$(cat "$file" 2>/dev/null || echo "?")
    if [ "$current" = "$value" ]; then
        say "ok     $what = $value (already)"
        return 0
    fi
    if [ "$dry_run" -eq 1 ]; then
        say "would  $what: $current -> $value  (echo $value > $file)"
        return 0
    fi
    if (echo "$value" >"$file") 2>/dev/null; then
        say "set    $what: $current -> $value"
        changed=$((changed + 1))
    else
        say "refuse $what: the kernel did not accept $value (kept $current)"
    fi
}

# ---- which CPUs ---------------------------------------------------------------------------------
# The CPU count comes from the sysfs "possible" list, e.g. "0-1" on a 2-core box.
possible=$(cat "$root/sys/devices/system/cpu/possible" 2>/dev/null || echo "0")
last_cpu=${possible##*-}
last_cpu=${last_cpu##*,}
[ -n "$rt_cpus" ] || rt_cpus=$last_cpu
[ -n "$hk_cpus" ] || hk_cpus="0-$((last_cpu > 0 ? last_cpu - 1 : 0))"
# Canonical form, as the kernel prints CPU lists ("0,1,2" -> "0-2", "0-0" -> "0"), so that
# comparing with what /proc reads back is exact and a second run finds nothing to change.
canon() {
    echo "$1" | awk -F, '{
        for (i = 1; i <= NF; i++) {
            n = split($i, r, "-"); lo = r[1] + 0; hi = (n > 1 ? r[2] : r[1]) + 0
            for (c = lo; c <= hi; c++) on[c] = 1
            if (hi > max) max = hi
        }
        out = ""; c = 0
        while (c <= max) {
            if (!on[c]) { c++; continue }
            s = c; while (on[c + 1]) c++
            out = out (out == "" ? "" : ",") (s == c ? s : s "-" c); c++
        }
        print out
    }'
}
case "$rt_cpus$hk_cpus" in *[!0-9,-]*) echo "rt-tune: CPU lists take digits, ',' and '-'" >&2; exit 2 ;; esac
rt_cpus=$(canon "$rt_cpus")
hk_cpus=$(canon "$hk_cpus")
for c in $(echo "$rt_cpus,$hk_cpus" | tr ',-' '  '); do
    if [ "$c" -gt "$last_cpu" ]; then
        echo "rt-tune: CPU $c does not exist (possible CPUs: $possible)" >&2
        exit 2
    fi
done
say "CPUs $possible: real-time CPU(s) $rt_cpus, housekeeping CPU(s) $hk_cpus$( [ "$dry_run" -eq 1 ] && echo ' (dry run: nothing is changed)')"
if [ "$last_cpu" -eq 0 ]; then
    say "warning: a single CPU: nothing can be isolated; the RT loop shares its CPU with everything"
fi

# ---- 1. kernel command line (print only) -------------------------------------------------------
# isolcpus=domain,managed_irq keeps the scheduler's load balancing and managed device IRQs off the
# RT CPU; nohz_full stops the periodic tick there while one task runs; rcu_nocbs moves RCU
# callbacks away; irqaffinity sets the default IRQ CPUs from boot. These need a reboot, so this
# script only checks and prints; it never edits GRUB and never reboots.
cmdline=$(cat "$root/proc/cmdline" 2>/dev/null || echo "")
wanted="isolcpus=domain,managed_irq,$rt_cpus nohz_full=$rt_cpus rcu_nocbs=$rt_cpus irqaffinity=$hk_cpus"
missing=""
for opt in isolcpus nohz_full rcu_nocbs irqaffinity; do
    case " $cmdline " in
        *" $opt="*) say "ok     kernel command line has $opt=" ;;
        *) missing="$missing $opt" ;;
    esac
done
if [ -n "$missing" ]; then
    say "todo   kernel command line lacks:$missing"
    say "       add to GRUB_CMDLINE_LINUX in /etc/default/grub, run update-grub, reboot when convenient:"
    say "       $wanted"
fi

# ---- 2. IRQ affinity ---------------------------------------------------------------------------
# Device interrupts (NIC, USB camera, CAN) run their handlers on the housekeeping CPUs so they
# never preempt the RT loop. The EGM packets still wake parryd's RT thread on its own CPU.
# irqbalance would move the IRQs back: it is stopped if it runs.
if [ -z "$root" ] && command -v systemctl >/dev/null 2>&1 && systemctl is-active --quiet irqbalance 2>/dev/null; then
    if [ "$dry_run" -eq 1 ]; then
        say "would  stop irqbalance (systemctl stop irqbalance; disable it to make this permanent)"
    else
        systemctl stop irqbalance && say "set    irqbalance stopped" && changed=$((changed + 1))
    fi
else
    say "ok     irqbalance is not running"
fi
# New IRQs: default affinity (a hex mask) = the housekeeping CPUs.
mask=0
old_ifs=$IFS
IFS=,
for part in $hk_cpus; do
    lo=${part%-*}
    hi=${part#*-}
    c=$lo
    while [ "$c" -le "$hi" ]; do
        mask=$((mask | (1 << c)))
        c=$((c + 1))
    done
done
IFS=$old_ifs
mask_hex=$(printf '%x' "$mask")
# The kernel prints the mask zero-padded to its width; compare numerically.
if [ -e "$root/proc/irq/default_smp_affinity" ]; then
    current_mask=$(tr -d ',' <"$root/proc/irq/default_smp_affinity" 2>/dev/null || echo 0)
    if [ $((0x$current_mask)) -eq "$mask" ]; then
        say "ok     default IRQ affinity = $mask_hex (already)"
    else
        set_value "$root/proc/irq/default_smp_affinity" "$mask_hex" "default IRQ affinity"
    fi
fi
# Existing IRQs: each one's affinity list = the housekeeping CPUs. Some (per-CPU timers, IPIs)
# cannot move; the kernel refuses those and the script says so.
for irq_dir in "$root"/proc/irq/[0-9]*; do
    [ -d "$irq_dir" ] || continue
    set_value "$irq_dir/smp_affinity_list" "$hk_cpus" "IRQ ${irq_dir##*/} affinity"
done

# ---- 3. CPU frequency governor -----------------------------------------------------------------
# "performance" keeps every core at its top frequency: no frequency-switch stalls and no slow
# first cycles after idle. (VMs often have no cpufreq at all: then there is nothing to do.)
found_governor=0
for gov in "$root"/sys/devices/system/cpu/cpu[0-9]*/cpufreq/scaling_governor; do
    [ -e "$gov" ] || continue
    found_governor=1
    cpu=${gov%/cpufreq/scaling_governor}
    set_value "$gov" performance "governor ${cpu##*/}"
done
[ "$found_governor" -eq 1 ] || say "skip   governor: no cpufreq on this machine"

# ---- 4. RT throttling (checked, not changed) ---------------------------------------------------
# The kernel lets RT tasks use 95% of each period (sched_rt_runtime_us = 950000 of 1000000);
# the rest keeps a runaway SCHED_FIFO thread from hanging the CPU. parryd's loop sleeps every
# cycle, so it never hits the limit: the safety net stays on.
rt_runtime=$(cat "$root/proc/sys/kernel/sched_rt_runtime_us" 2>/dev/null || echo "?")
say "ok     sched_rt_runtime_us = $rt_runtime (left as it is on purpose)"

if [ "$dry_run" -eq 1 ]; then
    say "dry run done: nothing was changed"
else
    say "done: $changed value(s) changed"
fi
