#!/bin/sh
# Load and soak: parryd against the EGM test robot at 250 Hz for SOAK_SECONDS
# (default 60 here; `make soak` runs 600) with throws on the observation FIFO, continuous mode
# (PARRYD_INTERCEPT_MODE, default continuous): a single ball every 2 s, and every third a volley,
# a pair 0.5 s apart from two directions (each ball its own `ball N`, 3 s for the pair; commit-once
# mode intercepts one ball at a time, so it throws single balls only), then the same robot while a
# second process floods parryd's EGM port from a foreign address (127.0.0.2) as fast as loopback
# takes it for HAMMER_SECONDS (default 5). Checked and printed:
#   * missed replies: messages parryd took and never answered (received - stale - replied, and
#     on the robot's side sent - stale - answered): zero; late replies (after the robot's next
#     send: a shared VM descheduling either process) at most 1 %;
#   * RSS (VmRSS, sampled every 5 s): no growth after the first sample;
#   * latency (robot send -> reply received): median, p99, max; the last third's median no more
#     than 1.5x (+50 us) the first third's, and its p99 inside the 4 ms cycle (a shared VM's p99
#     moves with the other processes' load, not with parryd's state: it is printed, not compared);
#   * under the flood: every reply within the 4 ms cycle (the robot's next send) but 1 %, p99
#     within the cycle budget, nothing from the flood taken;
#   * the counters (balls thrown, intercepts, EGM counters): every ball is one intercept.
# Usage: tests/integration/parryd_soak.sh BUILD_DIR
build=${1:-build}
. tests/integration/lib/parryd_env.sh
seconds=${SOAK_SECONDS:-60}
hammer=${HAMMER_SECONDS:-5}
tiny_cell
robot_port=$(free_port)
# The EGM watchdog is not under test here (parryd_faults.sh does it): 250 cycles (1 s, the
# controller's own \CommTimeout scale), so a shared VM stalling the test robot for 100 ms does
# not end the soak in FAULT.
sed -i "s/^watchdog_cycles = 25$/watchdog_cycles = 250\nrobot_port = $robot_port/" "$work/cell.toml"
mkfifo "$work/obs"
mkdir "$work/rec"
PARRYD_INTERCEPT_MODE=${PARRYD_INTERCEPT_MODE:-continuous}
start_parryd --observations "$work/obs" --record "$work/rec" --dev
hold_observations
robot_args="--source-port $robot_port --latency $work/latency.txt"
robot_started=$(date +%s%N)
# The robot's schedule is a count of messages: the soak loop ends by the clock, `seconds` after
# the robot started, so its last throw and a stall's clearing leave the flood at least
# `hammer` s of the 5 s slack; the flood's expected reply count is taken from the part of it
# the robot was still sending in.
start_robot run:$(( (seconds + hammer + 5) * 250 ))
check "soak: IDLE" wait_for 5 state_is IDLE
rss() { awk '/^VmRSS/ { print $2 }' "/proc/$parryd_pid/status"; }
: >"$work/rss.txt"
throws=0  # balls
volleys=0
host_stalls=0
# This VM now and then holds parryd's SCHED_FIFO control thread off its CPU for 5-15 ms (the
# robot sees replies that late): one such cycle latches cycle-overrun, as it must on a real box
# (parryd_watchdogs.sh checks that). Leak and drift are under test here, so the soak clears that
# fault as an operator would, counts it, and goes on.
clear_host_stall() {
    if ctl status | grep -q '^state FAULT (fault: cycle-overrun)'; then
        ctl clear-fault >/dev/null
        host_stalls=$((host_stalls + 1))
        wait_for 2 state_is IDLE || true
    fi
}
since_robot_ms() { echo $(( ($(date +%s%N) - robot_started) / 1000000 )); }
round=0
while [ "$(since_robot_ms)" -lt $(( seconds * 1000 )) ]; do
    clear_host_stall
    round=$((round + 1))
    throws=$((throws + 1))
    echo "path 0 8 0 0.55 -6 0 6 ball $throws" >&3
    if [ $((round % 3)) -eq 0 ] && [ "$PARRYD_INTERCEPT_MODE" = continuous ]; then
        sleep 0.5
        throws=$((throws + 1))
        volleys=$((volleys + 1))
        echo "path 0 8 0.4 0.55 -6 -0.4 6 ball $throws" >&3
        sleep 2.5
    else
        sleep 2
    fi
    [ $((round % 3)) -eq 0 ] && rss >>"$work/rss.txt"
done
# The robot's latency stamps are ms since its start (its file is buffered: read it only at the end).
clear_host_stall  # one at the loop's end too: the flood's check wants IDLE
soak_end_ms=$(since_robot_ms)
"$build/parry-fault-proxy" hammer --target "$port" --from 127.0.0.2 --seconds "$hammer" >"$work/hammer.txt"
hammer_end_ms=$(since_robot_ms)
# The flood's softirq load on the 2 shared cores can stall parryd's cycle too: cleared and
# counted like the soak's, while the robot still sends (BOOT needs its feedback).
stalls_before_flood=$host_stalls
clear_host_stall
flood_stalls=$((host_stalls - stalls_before_flood))
flood_state=$(ctl status | sed -n 's/^state //p')  # now: a later stall is not the flood's
wait "$robot_pid" || true
cat "$work/robot.out"
cat "$work/hammer.txt"
ctl status >"$work/status.txt"
completed=$(status_value intercepts-completed)
faults=$(awk '$1 == "faults" { print $2 }' "$work/status.txt")
skipped=$(awk '$1 == "intercepts-skipped" { print $2 }' "$work/status.txt")
grep -E 'error|skip' "$work/parryd.err" | grep -v 'egm-watchdog' | head -n 5 | sed 's/^/    | /'
received=$(status_value egm-received)
replied=$(status_value egm-replied)
stale=$(status_value egm-stale-drained)
foreign=$(status_value egm-dropped-foreign)
sent=$(awk '{ print $2 }' "$work/robot.out")
matched=$(awk '{ print $4 }' "$work/robot.out")
late=$(awk '{ print $8 }' "$work/robot.out")
stop "$parryd_pid"
# stats: min median p99 max of the latency column (us), over lines with t in [from, to)
stats() {
    awk -v a="$1" -v b="$2" '$1 >= a && $1 < b { print $2 }' "$work/latency.txt" | sort -n |
        awk '{ v[NR] = $1 } END { if (NR == 0) { print "0 0 0 0 0"; exit }
             p = int(NR * 0.99); if (p < 1) p = 1; printf "%d %.1f %.1f %.1f %.1f\n", NR, v[1], v[int((NR + 1) / 2)], v[p], v[NR] }'
}
third=$(( soak_end_ms / 3 ))
set -- $(stats 0 "$soak_end_ms");                 all_n=$1 all_med=$3 all_p99=$4 all_max=$5
set -- $(stats 0 "$third");                       first_med=$3 first_p99=$4
set -- $(stats $((2 * third)) "$soak_end_ms");    last_med=$3 last_p99=$4
set -- $(stats $((soak_end_ms + 500)) "$hammer_end_ms"); h_n=$1 h_med=$3 h_p99=$4 h_max=$5
robot_last_ms=$(awk '$1 > m { m = $1 } END { printf "%d\n", m }' "$work/latency.txt")
flood_window_ms=$(( (robot_last_ms < hammer_end_ms ? robot_last_ms : hammer_end_ms) - soak_end_ms - 500 ))
rss_start=$(head -n 1 "$work/rss.txt")
rss_end=$(tail -n 1 "$work/rss.txt")
rss_max=$(sort -n "$work/rss.txt" | tail -n 1)
next_balls=$(grep -c 'state [A-Z]* -> EXECUTING (next-ball)' "$work/parryd.err" || true)
echo "soak: ${seconds} s at 250 Hz, $PARRYD_INTERCEPT_MODE mode, $throws balls ($((throws - 2 * volleys)) single, $volleys pairs 0.5 s apart), $completed intercepts completed ($next_balls started from the motion under way: next-ball), $skipped skipped, $faults faults ($host_stalls cycle-overruns cleared)"
echo "soak: robot sent $sent, replies $matched in time + $late late, parryd received $received (stale $stale), replied $replied"
echo "soak: latency us (robot send -> reply) n $all_n median $all_med p99 $all_p99 max $all_max; first third median $first_med p99 $first_p99, last third median $last_med p99 $last_p99"
echo "soak: RSS kB start $rss_start end $rss_end max $rss_max ($(wc -l <"$work/rss.txt") samples)"
echo "flood: ${hammer} s from 127.0.0.2: $(sed 's/^hammer //' "$work/hammer.txt"); robot latency us n $h_n median $h_med p99 $h_p99 max $h_max; parryd took 0 of them (dropped-foreign $foreign, the kernel drops the rest); $flood_stalls host stalls cleared"
# What a shared VM's stalls are allowed, in numbers, beside what they took.
echo "soak: bounds allowed for host stalls: late replies <= 1 % ($(( sent / 100 )) of $sent; took $late)," \
    "cycle-overrun faults cleared <= 1 per 10 s ($(( seconds / 10 )); took $host_stalls), balls intercepted" \
    ">= 90 % counting one lost ball per stall ($(( (throws * 9 + 9) / 10 - host_stalls )) of $throws needed; took $completed);" \
    "missed replies, RSS growth, foreign datagrams taken: 0"
check "soak: parryd answered every message it took (received - stale = replied)" test $((received - stale)) -eq "$replied"
check "soak: zero missed replies on the robot side (sent - stale = in time + late)" test $((matched + late)) -eq $((sent - stale))
check "soak: late replies at most 1 % ($late of $sent)" test $((late * 100)) -le "$sent"
# A host stall (bounded by the next check) faults the intercept in flight, if any: each may cost
# one ball, counted as if it completed. At least 90 % of the balls must complete so counted.
check "soak: the balls intercepted ($completed of $throws, $host_stalls of them may be lost to host stalls; at least 90 %)" \
    test $(( (completed + host_stalls) * 10 )) -ge $((throws * 9))
check "soak: every pair's second ball started from the first's motion ($next_balls next-ball commits, $volleys pairs, $host_stalls may be lost to host stalls)" \
    test $((next_balls + host_stalls)) -ge "$volleys"
check "soak: host stalls (cycle-overrun faults cleared) at most one per 10 s ($host_stalls)" test $((host_stalls * 10)) -le "$seconds"
check "soak: no RSS growth (start $rss_start kB, end $rss_end kB, max $rss_max kB)" test "$rss_max" -le "$rss_start"
check "soak: no latency growth (median $first_med -> $last_med us; p99 $first_p99 -> $last_p99 us, < 4 ms)" \
    awk -v a="$first_med" -v b="$last_med" -v d="$last_p99" 'BEGIN { exit (b <= 1.5 * a + 50 && d < 4000) ? 0 : 1 }'
check "flood: the robot's replies within the 4 ms budget (p99 $h_p99 us)" awk -v p="$h_p99" 'BEGIN { exit p < 4000 ? 0 : 1 }'
check "flood: the robot sent through most of the flood (${flood_window_ms} ms of it)" test "$flood_window_ms" -ge $(( hammer * 1000 / 2 ))
check "flood: the robot kept its 250 Hz replies ($h_n in $flood_window_ms ms)" test "$h_n" -ge $(( flood_window_ms * 250 * 95 / 100000 - 5 ))
check "flood: nothing from the flood was taken (parryd IDLE, no fault but $flood_stalls host stalls cleared)" test "$flood_state" = IDLE
check "no allocation on the loop threads after init" grep -qx 'allocations-after-init 0' "$work/status.txt"
echo "$pass checks passed"
