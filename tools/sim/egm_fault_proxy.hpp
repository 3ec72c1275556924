#pragma once
// A UDP proxy between the robot controller (parry-sim, or the EGM test robot) and parryd that
// injects EGM faults by a seeded schedule, and checks every setpoint parryd sends
// back (SetpointInvariants) before passing it on to the robot.
//
//   robot ──EgmRobot──► proxy :listen ──(faults)──► parryd :port      (from 127.0.0.1:source_port)
//   robot ◄─EgmSensor── proxy ◄───────(checked)──── parryd
//
// The faults are a list; the proxy starts clean, next_fault() activates the next one and
// clear_fault() ends it (the test drives both, e.g. by signals, so a fault can start mid-throw):
//   loss:P             each robot datagram dropped with probability P
//   burst:MS           every datagram dropped for MS ms, then clean again
//   silence            every datagram dropped until cleared
//   delay:MS:JITTER    each datagram held MS ms plus a uniform 0..JITTER ms
//   duplicate:P        sent twice with probability P
//   reorder:P          held back and sent after the next one with probability P
//   truncate:P         cut to a random shorter length with probability P
//   corrupt:P          1..4 random bytes replaced with probability P
//   foreign-address    with each datagram, a valid EgmRobot (other joints) from 127.0.0.2
//   foreign-port       the same from 127.0.0.1 on another port (needs [egm] robot_port)
//   motors-off         the robot's messages say MOTORS_OFF (motion not permitted)
//   mci-stopped        the robot's messages say MCI_STOPPED (motion not permitted)
//   none               nothing
// Host code (std allowed).
#include <netinet/in.h>

#include <chrono>
#include <cstdint>
#include <deque>
#include <random>
#include <string>
#include <vector>

#include "parry/joints.hpp"
#include "sim/setpoint_invariants.hpp"

namespace parry::sim {

struct FaultSpec {
    std::string name;  // as given, e.g. "loss:0.1"
    std::string kind;  // loss, burst, ...
    double a = 0.0;    // P, MS, ...
    double b = 0.0;    // JITTER
};

// Parses "kind[:a[:b]]"; false with `error` naming the bad spec.
[[nodiscard]] bool parse_fault(const std::string& text, FaultSpec& out, std::string& error);

struct ProxyCounts {
    std::uint64_t from_robot = 0, forwarded = 0, dropped = 0, delayed = 0, duplicated = 0, reordered = 0;
    std::uint64_t truncated = 0, corrupted = 0, rewritten = 0, foreign_sent = 0, replies = 0;
};

struct ProxyConfig {
    std::uint16_t listen_port = 0;  // where the robot sends (127.0.0.1)
    std::uint16_t parryd_port = 0;  // where parryd listens (127.0.0.1)
    std::uint16_t source_port = 0;  // the proxy's source port towards parryd (0: any)
    std::uint64_t seed = 1;
    JointLimits limits;
    std::vector<FaultSpec> faults;
    int grace = 3;  // replies still allowed to move after motion is declared forbidden (SIGUSR2)
};

class EgmFaultProxy {
public:
    explicit EgmFaultProxy(const ProxyConfig& config);
    ~EgmFaultProxy();
    EgmFaultProxy(const EgmFaultProxy&) = delete;
    EgmFaultProxy& operator=(const EgmFaultProxy&) = delete;

    [[nodiscard]] bool open(std::string& error);
    // Moves datagrams for up to `timeout_ms`.
    void poll_once(int timeout_ms);

    // The next fault of the list (false when there is none left), or back to clean.
    bool next_fault();
    void clear_fault();
    // The test's declaration that motion is not permitted (e.g. after an e-stop) or is again.
    void set_forbidden(bool forbidden);
    [[nodiscard]] const std::string& fault_name() const;

    [[nodiscard]] const ProxyCounts& counts() const { return counts_; }
    [[nodiscard]] const SetpointInvariants& invariants() const { return invariants_; }

private:
    using Clock = std::chrono::steady_clock;
    struct Held {
        Clock::time_point release;
        std::vector<unsigned char> bytes;
    };

    void from_robot(std::vector<unsigned char> bytes);
    void from_parryd(const unsigned char* data, std::size_t size);
    void send_to_parryd(const std::vector<unsigned char>& bytes);
    void send_foreign(int fd, const std::vector<unsigned char>& bytes);
    void release_held();
    void update_forbidden();
    bool chance(double p) { return std::uniform_real_distribution<double>(0.0, 1.0)(rng_) < p; }

    ProxyConfig config_;
    int robot_fd_ = -1;         // bound to listen_port; replies go back to the robot from here
    int parryd_fd_ = -1;        // bound to source_port; talks to parryd
    int foreign_addr_fd_ = -1;  // 127.0.0.2
    int foreign_port_fd_ = -1;  // 127.0.0.1, another port
    sockaddr_in robot_{};
    bool have_robot_ = false;
    sockaddr_in parryd_{};
    std::mt19937_64 rng_;
    int active_ = -1;  // index into config_.faults, -1: clean
    int next_ = 0;
    Clock::time_point fault_start_{};
    bool test_forbidden_ = false;
    std::deque<Held> held_;
    std::vector<unsigned char> reordered_;
    bool have_reordered_ = false;
    ProxyCounts counts_;
    SetpointInvariants invariants_;
};

}  // namespace parry::sim
