#pragma once
// The systemd notification protocol (sd_notify(3)), written out so parryd needs no libsystemd:
// one datagram "KEY=VALUE\n..." to the AF_UNIX socket named by $NOTIFY_SOCKET (a path, or an
// abstract name when it starts with '@'). The unit (board/deploy/parryd.service) is Type=notify
// with WatchdogSec: parryd says READY=1 once its threads run, WATCHDOG=1 at half the interval
// systemd gives in $WATCHDOG_USEC — but only while the control loop is making progress, so a
// stuck control thread gets the daemon restarted — and STOPPING=1 on shutdown.
// Without $NOTIFY_SOCKET (not started by systemd) every call does nothing.
#include <cstddef>
#include <cstdint>

namespace parry::daemon {

class SystemdNotifier {
public:
    SystemdNotifier() = default;
    ~SystemdNotifier();
    SystemdNotifier(const SystemdNotifier&) = delete;
    SystemdNotifier& operator=(const SystemdNotifier&) = delete;

    // Reads $NOTIFY_SOCKET and $WATCHDOG_USEC (init time). False with `why` when the variable is
    // set but unusable; true (and inactive) when it is absent.
    [[nodiscard]] bool init(char* why, std::size_t why_capacity);
    [[nodiscard]] bool active() const { return fd_ >= 0; }
    // s between two WATCHDOG=1, or 0 when systemd asked for none.
    [[nodiscard]] double watchdog_interval() const { return watchdog_interval_; }
    // Sends `message` (e.g. "READY=1"); false if it could not be sent.
    bool notify(const char* message);

private:
    int fd_ = -1;
    char address_[108] = {};
    std::size_t address_length_ = 0;
    double watchdog_interval_ = 0.0;
};

}  // namespace parry::daemon
