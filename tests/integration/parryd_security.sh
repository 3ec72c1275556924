#!/bin/sh
# Only the right people in, on a real parryd:
#   * the ctl socket is 0660: its owner and its group may command parryd (status, clear-fault),
#     any other user cannot even read the status (checked with setpriv as other users when the
#     test runs as root; skipped otherwise);
#   * no command from the network: parryd's only internet socket is the EGM UDP port (no TCP
#     listener, nothing else bound), and a valid EgmRobot from another address, or from the
#     robot's address on another port than [egm] robot_port, is dropped — the arm is not moved
#     (parryd keeps commanding home, see parryd_faults.sh for the same under a throw);
#   * the systemd unit asks for no capability and keeps the real-time limits it needs.
# Usage: tests/integration/parryd_security.sh BUILD_DIR
build=${1:-build}
. tests/integration/lib/parryd_env.sh
tiny_cell
robot_port=$(free_port)
sed -i "s/^watchdog_cycles = 25$/&\nrobot_port = $robot_port/" "$work/cell.toml"
chmod 755 "$work"
chmod 644 "$work/cell.toml" "$work/tiny.parry"
if [ "$(id -u)" = 0 ] && command -v setpriv >/dev/null 2>&1; then
    # parryd as an unprivileged user nobody, group nogroup (what User=/Group= do in the unit),
    # its socket in a directory of its own (RuntimeDirectory= in the unit).
    mkdir "$work/run"
    chown 65534:65534 "$work/run"
    ctl_sock="$work/run/ctl.sock"
    setpriv --reuid=65534 --regid=65534 --clear-groups "$build/parryd" --cell "$work/cell.toml" --table "$work/tiny.parry" \
        --socket "$ctl_sock" --dev >/dev/null 2>"$work/parryd.err" &
    parryd_pid=$!
    spawned="$spawned $parryd_pid"
    as() { setpriv "$@" "$build/parryctl" --socket "$ctl_sock" --timeout 500 status >/dev/null 2>"$work/as.err"; }
    check "ctl: parryd (as nobody) serves its socket" wait_for 5 as --reuid=65534 --regid=65534 --clear-groups
    check "ctl: the socket is mode 0660" test "$(stat -c %a "$ctl_sock")" = 660
    check "ctl: another user in parryd's group may command" as --reuid=12345 --regid=12345 --groups=65534
    denied() { ! as --reuid=12345 --regid=12345 --clear-groups && grep -q 'Permission denied' "$work/as.err"; }
    check "ctl: another user outside the group cannot even read the status" denied
    stop "$parryd_pid"
    ctl_sock="$work/ctl.sock"
else
    echo "skip ctl permissions: needs root and setpriv to act as other users"
fi

start_parryd --dev
robot_args="--source-port $robot_port"
start_robot run:750
check "IDLE with the robot on its configured port" wait_for 5 state_is IDLE
sockets=$(ss -H -a -n -p -t -u 2>/dev/null | grep "pid=$parryd_pid," || true)
echo "$sockets" | sed 's/^/    | /'
check "network: parryd's only internet socket is the EGM UDP port $port" sh -c "test \$(echo '$sockets' | grep -c .) -eq 1 && echo '$sockets' | grep -q '^udp .*127.0.0.1:$port '"
check "network: no TCP listener" sh -c "! echo '$sockets' | grep -q '^tcp'"
"$build/parry-fault-proxy" hammer --target "$port" --from 127.0.0.2 --seconds 0.3 >/dev/null
python3 - "$port" <<'PY'
import socket, sys
# A valid-looking EgmRobot (header seqno 99999, motors on) from the robot's address, another port.
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
s.bind(("127.0.0.1", 0))
for _ in range(200):
    s.sendto(bytes([0x0a, 0x04, 0x08, 0x9f, 0x8d, 0x06, 0x22, 0x02, 0x08, 0x01]), ("127.0.0.1", int(sys.argv[1])))
PY
sleep 0.2
check "network: after the foreign datagrams parryd is still IDLE" state_is IDLE
# The counters are compared in one snapshot taken after the robot's schedule has ended: read
# while it still sends, a message can arrive between two reads.
wait "$robot_pid"
ctl status >"$work/status.txt"
counter() { awk -v k="$1" '$1 == k { print $2 }' "$work/status.txt"; }
check "network: the robot's own messages still all answered" test $(( $(counter egm-received) - $(counter egm-stale-drained) )) -eq "$(counter egm-replied)"
check "network: the home setpoints never moved" awk 'NR == 1 { for (i = 4; i <= 9; ++i) h[i] = $i } { for (i = 4; i <= 9; ++i) if ($i != h[i]) bad = 1 } END { exit bad ? 1 : 0 }' "$work/replies.txt"
stop "$parryd_pid"

unit=board/deploy/parryd.service
for key in 'NoNewPrivileges=yes' 'CapabilityBoundingSet=$' 'ProtectSystem=strict' 'ReadWritePaths=/var/lib/parry/records' \
    'ReadOnlyPaths=/etc/parry /var/lib/parry/slots' 'RestrictAddressFamilies=' 'LimitRTPRIO=90' 'LimitMEMLOCK=infinity'; do
    check "unit: $key" grep -q "^$key" "$unit"
done
check "unit: RestrictRealtime is not set (parryd needs SCHED_FIFO)" sh -c "! grep -q '^RestrictRealtime=yes' '$unit'"
echo "$pass checks passed"
