#!/bin/sh
# Fault injection on real processes: the EGM test robot -> parry-fault-proxy ->
# parryd, a throw per fault, the fault started before the throw (network faults) or mid-throw
# (robot and link faults). For each fault: the outcome parryd must reach (blocks kept: the
# intercept completes; fault latched: FAULT with the named cause, no motion after it), and the
# proxy's check of EVERY setpoint parryd sent (finite, inside the joint limits, per-cycle change
# within the velocity and acceleration limits, no motion while not permitted) finds nothing.
# Then, in the same parryd: the table slot corrupted in place mid-throw (table-invalid).
# The camera faults, the CAN e-stop mid-throw and the CLOCK_REALTIME step have tests of their own
# (parryd_camfaults.sh, parryd_estop.sh, parryd_clockstep.sh) and their own sections of the matrix.
#   FAULT_RUNS=N       rounds over the whole fault list, each round a fresh seed (default 1)
#   FAULT_VOLLEY=1     (continuous mode) every throw a pair: a second ball 0.5 s after the first,
#                      from another direction, its motion from the first's (each line names its ball)
#   FAULTS_MATRIX=FILE write the fault x outcome matrix (markdown) there (keeping the other
#                      tests' `<!-- section ... -->` blocks at its end)
# Usage: tests/integration/parryd_faults.sh BUILD_DIR
build=${1:-build}
. tests/integration/lib/parryd_env.sh
runs=${FAULT_RUNS:-1}

# FAULT EXPECTED WHEN: expected is kept or the fault cause (alternatives with |); when: before
# the throw or mid-throw. The test cell's EGM watchdog is 25 cycles (100 ms, a shared VM's
# margin): a 50 ms burst is ridden out (unless the shared VM delays the robot or the proxy by
# another 50 ms: then the watchdog trips, which is right for what parryd saw), 200 ms is not. A corrupted datagram that still parses
# is indistinguishable from the truth (on a real link UDP's checksum stops almost all): one that
# says the motors are off latches robot-not-ready, which is safe too, or, arriving while the
# throw is tracked, skips it (skip-robot-not-ready: a safe hold).
# Lost and jittered datagrams shift parryd's cycle against the robot's: a reply may follow the
# previous one after less than 4 ms. The proxy checks each setpoint against the cycle it arrived
# in, parryd's safety filter against the times it was sampled at; where a motion's own step is
# near a limit, parryd may clamp and latch safety-filter: safe (nothing beyond the limits left
# parryd), but a lost intercept, which these alternatives record (see the fault matrix). Likewise
# a gap of about the watchdog's 100 ms may end with a message just before the 25th silent cycle:
# the filter then takes its fallback dt (4 ms, for gaps >= 0.1 s) against 100 ms of streamed
# motion and latches safety-filter instead of egm-watchdog: latched either way.
# With PARRYD_INTERCEPT_MODE=continuous every throw gets refitted paths after the first (below):
# parryd re-aims mid-motion under the fault.
cat >"$work/faults.txt" <<'X'
loss:0.01 kept|safety-filter before
loss:0.1 kept|safety-filter before
burst:50 kept|egm-watchdog mid
burst:200 egm-watchdog|safety-filter mid
silence egm-watchdog mid
delay:2:2 kept|safety-filter before
delay:1:8 kept|safety-filter before
duplicate:0.3 kept|safety-filter before
reorder:0.3 kept|safety-filter before
truncate:0.1 kept|safety-filter before
corrupt:0.1 kept|hold|robot-not-ready|safety-filter before
foreign-address kept before
foreign-port kept before
motors-off robot-not-ready mid
mci-stopped robot-not-ready mid
X
faults=$(awk '{ printf "%s%s", (NR > 1 ? "," : ""), $1 }' "$work/faults.txt")

throw="path 0 8 0 0.55 -6 0 6"
# The same throw refitted 0.3 m/s more sideways (about 0.35 m at the shield, off the first aim's
# plate), seen 40 and 80 ms after the first: the first refit disagrees with the fit before it and
# is held back as an outlier, the second agrees with it and re-aims.
refit1="path 0 7.76 0.012 0.782152 -6 0.3 5.6076"
refit2="path 0 7.52 0.024 0.998608 -6 0.3 5.2152"
volley=
[ -n "${FAULT_VOLLEY:-}" ] && [ "${PARRYD_INTERCEPT_MODE:-}" = continuous ] && volley=1
second="path 0 8 0.4 0.55 -6 -0.4 6"
ball=0
send_throw() {
    thrown_at=$(date +%s%N)
    ball=$((ball + 1))
    tag=${volley:+ ball $ball}
    echo "$throw$tag" >&3
    if [ "${PARRYD_INTERCEPT_MODE:-}" = continuous ]; then
        sleep 0.04
        echo "$refit1$tag" >&3
        sleep 0.04
        echo "$refit2$tag" >&3
    fi
    if [ -n "$volley" ]; then
        sleep 0.42
        ball=$((ball + 1))
        echo "$second ball $ball" >&3
    fi
}
# A pair is over once both balls are past D_i (about 1.7 s after the first was thrown) and the
# arm is home: the next fault starts only then.
volley_over() {
    [ -n "$volley" ] || return 0
    left_ms=$(( 2500 - ($(date +%s%N) - thrown_at) / 1000000 ))
    [ "$left_ms" -gt 0 ] && sleep "$(awk -v m="$left_ms" 'BEGIN { print m / 1000 }')"
    wait_for 6 sh -c "'$build/parryctl' --socket '$ctl_sock' status | grep -Eq '^state (IDLE|FAULT)'" || true
}
completed() { status_value intercepts-completed; }
outcome_of() {  # the state after the throw: kept / the fault cause / hold
    s=$(ctl status | sed -n 's/^state //p')
    case "$s" in
        "FAULT (fault: "*) echo "$s" | sed 's/FAULT (fault: \(.*\))/\1/' ;;
        *) if [ "$(completed)" -gt "$1" ]; then echo kept; else echo hold; fi ;;
    esac
}
settled() {  # the throw is over: completed, or latched
    ctl status | grep -q '^state FAULT' && return 0
    [ "$(completed)" -gt "$1" ] && state_is IDLE
}
last_segment() { grep "^segment $1 " "$work/proxy.txt" | tail -n 1; }
field() { echo "$1" | awk -v k="$2" '{ for (i = 1; i < NF; ++i) if ($i == k) { print $(i + 1); exit } }'; }

: >"$work/results.txt"
round=1
while [ "$round" -le "$runs" ]; do
    # The overrun watchdog is not under test here: the full 4 ms budget (the most the loader takes)
    # and a loaded shared VM may still trip it; such a run says cycle-overrun and fails.
    tiny_cell "cycle_budget = 0.004
table_check_period = 0.2"
    source_port=$(free_port)
    sed -i "s/^watchdog_cycles = 25$/&\nrobot_port = $source_port/" "$work/cell.toml"
    parryd_port=$port
    proxy_port=$(free_port)
    cp "$work/tiny.parry" "$work/live.parry"
    table_file="$work/live.parry"
    rm -f "$work/obs"
    mkfifo "$work/obs"
    mkdir -p "$work/rec"
    "$build/parry-fault-proxy" proxy --listen "$proxy_port" --parryd "$parryd_port" --source-port "$source_port" \
        --cell "$work/cell.toml" --faults "$faults" --seed "$round" --report "$work/proxy.txt" >"$work/proxy.out" 2>&1 &
    proxy_pid=$!
    spawned="$spawned $proxy_pid"
    start_parryd --observations "$work/obs" --record "$work/rec" --dev
    hold_observations  # parryd sees one stream of observations
    port=$proxy_port
    start_robot run:30000
    port=$parryd_port
    check "round $round: IDLE through the proxy" wait_for 5 state_is IDLE
    while read -r fault expected when; do
        before=$(completed)
        if [ "$when" = before ]; then kill -USR1 "$proxy_pid"; sleep 0.05; fi
        send_throw
        if [ "$when" = mid ]; then
            wait_for 3 state_is EXECUTING || true
            sleep 0.1
            kill -USR1 "$proxy_pid"
        fi
        wait_for 4 settled "$before" || true
        got=$(outcome_of "$before")
        if [ "$got" != kept ] && [ "$got" != hold ]; then
            # Latched: from here nothing may move until the fault is cleared.
            kill -USR2 "$proxy_pid"
            sleep 0.3
        fi
        kill -HUP "$proxy_pid"
        wait_for 2 sh -c "grep -q '^segment $fault ' '$work/proxy.txt'"
        seg=$(last_segment "$fault")
        echo "$round $fault $expected $got $(field "$seg" checked) $(field "$seg" violations) $(field "$seg" forwarded) $(field "$seg" dropped)" >>"$work/results.txt"
        check "round $round: $fault ($when the throw): $got (expected $expected), $(field "$seg" checked) setpoints checked, $(field "$seg" violations) violations" \
            sh -c "echo '|$expected|' | grep -qF '|$got|' && test '$(field "$seg" violations)' = 0"
        if [ "$got" != kept ]; then
            check "round $round: $fault: clear-fault, back home, IDLE" \
                wait_for 6 sh -c "'$build/parryctl' --socket '$ctl_sock' clear-fault >/dev/null; '$build/parryctl' --socket '$ctl_sock' status | grep -qx 'state IDLE'"
        fi
        volley_over
    done <"$work/faults.txt"
    [ "$round" -eq 1 ] && {
        # With robot_port set the EGM socket is connect()ed: the kernel drops the foreign
        # datagrams before parryd sees them (egm-dropped-foreign counts only what gets through).
        forged_a=$(field "$(last_segment foreign-address)" foreign-sent)
        forged_p=$(field "$(last_segment foreign-port)" foreign-sent)
        check "foreign-address/-port: the proxy did send forged datagrams ($forged_a, $forged_p), none taken" \
            test "$forged_a" -gt 0 -a "$forged_p" -gt 0
        check "duplicate/reorder: parryd dropped old seqnos" test "$(status_value egm-dropped-old)" -gt 0
        check "truncate/corrupt: parryd dropped malformed datagrams" test "$(status_value egm-dropped-malformed)" -gt 0
    }

    # ---- the table slot corrupted in place under the running parryd, mid-throw ----
    # A segment of its own: the stretch before (the last recovery) is closed first.
    cleans=$(grep -c '^segment clean ' "$work/proxy.txt")
    kill -HUP "$proxy_pid"
    wait_for 2 sh -c "test \$(grep -c '^segment clean ' '$work/proxy.txt') -gt $cleans"
    before=$(completed)
    send_throw
    wait_for 3 state_is EXECUTING || true
    size=$(wc -c <"$work/live.parry")
    printf 'XXXXXXXX' | dd of="$work/live.parry" bs=1 seek=$(( size / 2 )) conv=notrunc 2>/dev/null
    wait_for 3 settled "$before" || true
    got=$(outcome_of "$before")
    volley_over
    kill -USR2 "$proxy_pid"
    sleep 0.3
    cleans=$(grep -c '^segment clean ' "$work/proxy.txt")
    kill -HUP "$proxy_pid"
    wait_for 2 sh -c "test \$(grep -c '^segment clean ' '$work/proxy.txt') -gt $cleans"
    seg=$(grep '^segment clean ' "$work/proxy.txt" | tail -n 1)
    sed -i '$d' "$work/proxy.txt"  # the table's segment is reported on its own row, not as a clean stretch
    echo "$round table-corrupted table-invalid $got $(field "$seg" checked) $(field "$seg" violations) - -" >>"$work/results.txt"
    check "round $round: table corrupted mid-throw: $got (expected table-invalid), $(field "$seg" violations) violations" \
        sh -c "test '$got' = table-invalid && test '$(field "$seg" violations)' = 0"
    # The clean stretches hold the recoveries (clear-fault -> BOOT -> RETURNING recover-home):
    # any violation there fails the test. (Until 6f2dd4f the recovery's first setpoint could
    # step the velocity by more than a_max * dt: 7 in 10587 setpoints over 3 rounds; since, 0 in
    # 15039 over 9.)
    grep '^segment clean ' "$work/proxy.txt" | while read -r line; do
        echo "$round recovery-stretches - clean $(field "$line" checked) $(field "$line" violations) - - $(field "$line" too-hard)"
    done >>"$work/results.txt"
    check "round $round: the clean stretches between the faults, recoveries included: no violation" \
        sh -c "! grep '^segment clean ' '$work/proxy.txt' | awk '{ for (i = 1; i < NF; ++i) v[\$i] = \$(i + 1); if (v[\"violations\"] != 0) print }' | grep -q ."
    if [ "${PARRYD_INTERCEPT_MODE:-}" = continuous ]; then
        reaims=$(status_value aims-reaim)
        echo "$reaims" >>"$work/reaims.txt"
        check "round $round: continuous: parryd re-aimed under the faults ($reaims re-aims, $(status_value aims-first) first motions, $(status_value aims-outliers-ignored) outliers ignored)" \
            test "$reaims" -gt 0
    fi
    if [ -n "$volley" ]; then
        next_balls=$(grep -c 'state [A-Z]* -> EXECUTING (next-ball)' "$work/parryd.err" || true)
        echo "$next_balls" >>"$work/next_balls.txt"
        check "round $round: volleys: second balls started from the first's motion under the faults ($next_balls next-ball commits)" \
            test "$next_balls" -gt 0
    fi
    exec 3>&-
    stop "$parryd_pid"
    stop "$robot_pid"
    stop "$proxy_pid"
    table_file=
    round=$((round + 1))
done

if [ -n "${FAULTS_MATRIX:-}" ]; then
    mkdir -p "$(dirname "$FAULTS_MATRIX")"
    sed -n '/^<!-- section /,$p' "$FAULTS_MATRIX" >"$work/sections.md" 2>/dev/null || true
    {
        echo "# Fault matrix${PARRYD_INTERCEPT_MODE:+, intercept mode $PARRYD_INTERCEPT_MODE}${volley:+, volleys}"
        echo
        echo "Written by \`${PARRYD_INTERCEPT_MODE:+PARRYD_INTERCEPT_MODE=$PARRYD_INTERCEPT_MODE }${volley:+FAULT_VOLLEY=1 }FAULT_RUNS=$runs FAULTS_MATRIX=$FAULTS_MATRIX sh tests/integration/parryd_faults.sh build\`"
        echo "($(date -u +%Y-%m-%d), at $(git rev-parse --short HEAD 2>/dev/null || echo 'an unknown commit'), $(nproc) cores shared). Each run: one throw (the tiny test cell's lob from 8 m)"
        echo "through parry-fault-proxy (seed = round) with the fault started before the throw or mid-throw."
        echo "Outcomes: **blocks kept** = the intercept completed (EXECUTING -> HOLD -> RETURNING -> IDLE);"
        echo "**safe hold** = no intercept completed, no fault; **fault latched** = FAULT with the cause named."
        echo "Setpoints: every EgmSensor parryd sent during the fault, checked by the proxy (finite, joint limits,"
        echo "velocity/acceleration per cycle, no motion while not permitted). EGM watchdog: 25 cycles (100 ms)."
        if [ -n "$volley" ]; then
            echo "Volleys (FAULT_VOLLEY=1): every throw a pair, the second ball 0.5 s after the first from another direction"
            echo "(\`path ... ball N\`), its motion from the first's ($(awk '{ s += $1 } END { print s }' "$work/next_balls.txt") next-ball commits over the $runs round(s));"
            echo "a run counts as blocks kept when an intercept completed."
        fi
        if [ -s "$work/reaims.txt" ]; then
            echo "Intercept mode continuous: each throw a first path and two refitted ones 40 and 80 ms later; parryd re-aimed"
            echo "$(awk '{ s += $1 } END { print s }' "$work/reaims.txt") times over the $runs round(s) (parryctl status aims-reaim)."
        fi
        echo
        echo "| fault | runs | blocks kept | safe hold | fault latched | setpoints checked | violations |"
        echo "|---|---|---|---|---|---|---|"
        awk '$2 == "recovery-stretches" { rc += $5; rv += $6; next }
             { f = $2; if (!(f in runs)) order[n++] = f; runs[f]++; checked[f] += $5; viol[f] += $6
               if ($4 == "kept") kept[f]++; else if ($4 == "hold") hold[f]++
               else { latched[f]++; if (index(causes[f], $4) == 0) causes[f] = causes[f] (causes[f] == "" ? "" : ", ") $4 } }
             END { for (i = 0; i < n; ++i) { f = order[i]
                   printf "| %s | %d | %d | %d | %d%s | %d | %d |\n", f, runs[f], kept[f], hold[f], latched[f],
                          (latched[f] ? " (" causes[f] ")" : ""), checked[f], viol[f] }
                   printf "| (between faults: clean stretches incl. clear-fault recoveries) | - | - | - | - | %d | %d |\n", rc, rv }' "$work/results.txt"
        echo
        echo "Camera faults, the CAN e-stop mid-throw and the CLOCK_REALTIME step: the sections below, each written"
        echo "by its own test."
        if [ -s "$work/sections.md" ]; then echo; cat "$work/sections.md"; fi
    } >"$FAULTS_MATRIX"
    echo "wrote $FAULTS_MATRIX"
fi
echo "$pass checks passed"
