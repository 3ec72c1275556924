#!/bin/sh
# Brings up the cell's CAN interface for parryd (frames: board/parry.dbc).
#
#   can-up.sh [--dry-run] [IFACE [BITRATE]]      defaults: can0 500000
#
# Classic CAN at BITRATE bit/s, automatic bus-off recovery after 100 ms (restart-ms), and a
# transmit queue long enough for a few status periods. Idempotent: an interface that is already
# up with the same bitrate is left alone. Needs root (ip link set), except with --dry-run.
#
# Exit codes: 0 up, 1 failed, 2 usage, 3 no CAN support in this kernel, 4 no such interface.
set -eu

dry_run=0
if [ "${1:-}" = "--dry-run" ]; then
    dry_run=1
    shift
fi
case "${1:-}" in -h|--help) echo "usage: can-up.sh [--dry-run] [IFACE [BITRATE]]" >&2; exit 2 ;; esac
iface=${1:-can0}
bitrate=${2:-500000}
case "$bitrate" in
    ''|*[!0-9]*) echo "can-up: bitrate must be a number of bit/s, not '$bitrate'" >&2; exit 2 ;;
esac
if [ "$bitrate" -lt 10000 ] || [ "$bitrate" -gt 1000000 ]; then
    echo "can-up: bitrate $bitrate is outside classic CAN's 10000..1000000 bit/s" >&2
    exit 2
fi

run() {
    if [ "$dry_run" -eq 1 ]; then
        echo "can-up: would run: $*"
    else
        "$@"
    fi
}

if ! command -v ip >/dev/null 2>&1; then
    echo "can-up: 'ip' not found (Debian package iproute2)" >&2
    exit 1
fi

# No interface: say whether the kernel has CAN at all. /proc/net/can exists once the CAN core
# (can.ko) is loaded or built in; without it no CAN interface can ever appear.
if [ ! -e "/sys/class/net/$iface" ]; then
    if [ ! -d /proc/net/can ]; then
        echo "can-up: no CAN support in this kernel (no /proc/net/can): cannot bring up $iface." >&2
        echo "can-up: the kernel needs CONFIG_CAN, CONFIG_CAN_RAW and the adapter's driver (e.g. gs_usb, peak_usb, mcp251x)." >&2
        exit 3
    fi
    echo "can-up: no interface '$iface' (is the CAN adapter plugged in and its driver loaded?)" >&2
    exit 4
fi
# ARPHRD_CAN = 280: refuse to reconfigure something that is not a CAN device.
if [ "$(cat "/sys/class/net/$iface/type" 2>/dev/null || echo 0)" != 280 ]; then
    echo "can-up: '$iface' is not a CAN interface" >&2
    exit 1
fi

# Already configured? "ip -details link show" prints "bitrate N" and the UP flag.
details=$(ip -details link show "$iface" 2>/dev/null || true)
case "$details" in
    *"<"*UP*">"*"bitrate $bitrate "*)
        echo "can-up: $iface already up at $bitrate bit/s"
        exit 0
        ;;
esac

[ "$dry_run" -eq 1 ] || [ "$(id -u)" -eq 0 ] || { echo "can-up: needs root" >&2; exit 1; }
run ip link set "$iface" down
run ip link set "$iface" type can bitrate "$bitrate" restart-ms 100
run ip link set "$iface" txqueuelen 64
run ip link set "$iface" up
echo "can-up: $iface up at $bitrate bit/s$( [ "$dry_run" -eq 1 ] && echo ' (dry run)')"
