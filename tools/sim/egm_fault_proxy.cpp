#include "sim/egm_fault_proxy.hpp"

#include <arpa/inet.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>

#include "parry/egm_codec.hpp"
#include "sim/egm_robot_codec.hpp"

namespace parry::sim {

namespace {

const char* const kKinds[] = {"none",         "loss",       "burst",      "silence", "delay",
                              "duplicate",    "reorder",    "truncate",   "corrupt", "foreign-address",
                              "foreign-port", "motors-off", "mci-stopped"};

int bound_udp(const char* address, std::uint16_t port, std::string& error) {
    const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd < 0) {
        error = std::string("socket: ") + std::strerror(errno);
        return -1;
    }
    sockaddr_in local{};
    local.sin_family = AF_INET;
    local.sin_port = htons(port);
    ::inet_pton(AF_INET, address, &local.sin_addr);
    if (::bind(fd, reinterpret_cast<const sockaddr*>(&local), sizeof local) != 0) {
        error = std::string("bind ") + address + ":" + std::to_string(port) + ": " + std::strerror(errno);
        ::close(fd);
        return -1;
    }
    return fd;
}

}  // namespace

bool parse_fault(const std::string& text, FaultSpec& out, std::string& error) {
    out = FaultSpec{};
    out.name = text;
    const std::size_t colon = text.find(':');
    out.kind = text.substr(0, colon);
    if (std::find_if(std::begin(kKinds), std::end(kKinds), [&](const char* k) { return out.kind == k; }) ==
        std::end(kKinds)) {
        error = "unknown fault '" + text + "'";
        return false;
    }
    if (colon != std::string::npos) {
        char* end = nullptr;
        out.a = std::strtod(text.c_str() + colon + 1, &end);
        if (*end == ':') out.b = std::strtod(end + 1, &end);
        if (*end != '\0') {
            error = "bad numbers in fault '" + text + "'";
            return false;
        }
    }
    return true;
}

EgmFaultProxy::EgmFaultProxy(const ProxyConfig& config)
    : config_(config), rng_(config.seed), invariants_(config.limits, config.grace) {}

EgmFaultProxy::~EgmFaultProxy() {
    for (const int fd : {robot_fd_, parryd_fd_, foreign_addr_fd_, foreign_port_fd_}) {
        if (fd >= 0) ::close(fd);
    }
}

bool EgmFaultProxy::open(std::string& error) {
    robot_fd_ = bound_udp("127.0.0.1", config_.listen_port, error);
    if (robot_fd_ < 0) return false;
    parryd_fd_ = bound_udp("127.0.0.1", config_.source_port, error);
    if (parryd_fd_ < 0) return false;
    foreign_addr_fd_ = bound_udp("127.0.0.2", 0, error);
    if (foreign_addr_fd_ < 0) return false;
    foreign_port_fd_ = bound_udp("127.0.0.1", 0, error);
    if (foreign_port_fd_ < 0) return false;
    parryd_.sin_family = AF_INET;
    parryd_.sin_port = htons(config_.parryd_port);
    ::inet_pton(AF_INET, "127.0.0.1", &parryd_.sin_addr);
    return true;
}

const std::string& EgmFaultProxy::fault_name() const {
    static const std::string clean = "clean";
    return active_ >= 0 ? config_.faults[static_cast<std::size_t>(active_)].name : clean;
}

bool EgmFaultProxy::next_fault() {
    if (next_ >= static_cast<int>(config_.faults.size())) return false;
    active_ = next_++;
    fault_start_ = Clock::now();
    update_forbidden();
    return true;
}

void EgmFaultProxy::clear_fault() {
    active_ = -1;
    update_forbidden();
}

void EgmFaultProxy::set_forbidden(bool forbidden) {
    test_forbidden_ = forbidden;
    update_forbidden();
}

void EgmFaultProxy::update_forbidden() {
    const bool robot_not_ready =
        active_ >= 0 && (config_.faults[static_cast<std::size_t>(active_)].kind == "motors-off" ||
                         config_.faults[static_cast<std::size_t>(active_)].kind == "mci-stopped");
    invariants_.set_forbidden(test_forbidden_ || robot_not_ready);
}

void EgmFaultProxy::send_to_parryd(const std::vector<unsigned char>& bytes) {
    EgmRobot robot;
    if (decode_egm_robot(bytes.data(), bytes.size(), robot) == EgmDecodeStatus::kOk && robot.has_feedback &&
        robot.feedback.has_joints) {
        invariants_.note_feedback(robot.feedback.joints);
    }
    if (::sendto(parryd_fd_, bytes.data(), bytes.size(), 0, reinterpret_cast<const sockaddr*>(&parryd_),
                 sizeof parryd_) == static_cast<ssize_t>(bytes.size())) {
        ++counts_.forwarded;
    }
}

void EgmFaultProxy::send_foreign(int fd, const std::vector<unsigned char>& bytes) {
    // A well-formed EgmRobot that would move the arm 10 degrees on every joint if it were taken.
    EgmRobot robot;
    if (decode_egm_robot(bytes.data(), bytes.size(), robot) != EgmDecodeStatus::kOk) return;
    for (std::size_t j = 0; j < robot.feedback.joints.count; ++j) robot.feedback.joints.values[j] += 10.0;
    robot.header.seqno += 500;
    const std::vector<unsigned char> forged = encode_egm_robot(robot);
    if (::sendto(fd, forged.data(), forged.size(), 0, reinterpret_cast<const sockaddr*>(&parryd_), sizeof parryd_) ==
        static_cast<ssize_t>(forged.size())) {
        ++counts_.foreign_sent;
    }
}

void EgmFaultProxy::from_robot(std::vector<unsigned char> bytes) {
    ++counts_.from_robot;
    if (active_ < 0) {
        send_to_parryd(bytes);
        return;
    }
    const FaultSpec& f = config_.faults[static_cast<std::size_t>(active_)];
    const double since_ms = std::chrono::duration<double, std::milli>(Clock::now() - fault_start_).count();
    if ((f.kind == "loss" && chance(f.a)) || f.kind == "silence" || (f.kind == "burst" && since_ms < f.a)) {
        ++counts_.dropped;
        return;
    }
    if (f.kind == "motors-off" || f.kind == "mci-stopped") {
        EgmRobot robot;
        if (decode_egm_robot(bytes.data(), bytes.size(), robot) == EgmDecodeStatus::kOk) {
            if (f.kind == "motors-off") {
                robot.has_motor_state = true;
                robot.motor_state = EgmMotorState::kOff;
            } else {
                robot.has_mci_state = true;
                robot.mci_state = EgmMciState::kStopped;
            }
            bytes = encode_egm_robot(robot);
            ++counts_.rewritten;
        }
    } else if (f.kind == "truncate" && chance(f.a) && bytes.size() > 1) {
        bytes.resize(std::uniform_int_distribution<std::size_t>(1, bytes.size() - 1)(rng_));
        ++counts_.truncated;
    } else if (f.kind == "corrupt" && chance(f.a)) {
        const int n = std::uniform_int_distribution<int>(1, 4)(rng_);
        for (int i = 0; i < n; ++i) {
            bytes[std::uniform_int_distribution<std::size_t>(0, bytes.size() - 1)(rng_)] =
                static_cast<unsigned char>(std::uniform_int_distribution<int>(0, 255)(rng_));
        }
        ++counts_.corrupted;
    } else if (f.kind == "foreign-address") {
        send_foreign(foreign_addr_fd_, bytes);
    } else if (f.kind == "foreign-port") {
        send_foreign(foreign_port_fd_, bytes);
    }
    if (f.kind == "delay") {
        const double ms = f.a + std::uniform_real_distribution<double>(0.0, f.b)(rng_);
        held_.push_back({Clock::now() + std::chrono::microseconds(static_cast<long>(ms * 1e3)), std::move(bytes)});
        ++counts_.delayed;
        return;
    }
    if (f.kind == "reorder" && !have_reordered_ && chance(f.a)) {
        reordered_ = std::move(bytes);
        have_reordered_ = true;
        ++counts_.reordered;
        return;
    }
    send_to_parryd(bytes);
    if (f.kind == "duplicate" && chance(f.a)) {
        send_to_parryd(bytes);
        ++counts_.duplicated;
    }
    if (have_reordered_) {
        send_to_parryd(reordered_);
        have_reordered_ = false;
    }
}

void EgmFaultProxy::from_parryd(const unsigned char* data, std::size_t size) {
    ++counts_.replies;
    EgmSensor sensor;
    if (decode_egm_sensor(data, size, sensor) == EgmDecodeStatus::kOk) {
        invariants_.check(sensor);
    } else {
        invariants_.check(EgmSensor{});  // undecodable: counted as not six finite joints
    }
    if (have_robot_) {
        (void)::sendto(robot_fd_, data, size, 0, reinterpret_cast<const sockaddr*>(&robot_), sizeof robot_);
    }
}

void EgmFaultProxy::release_held() {
    const auto now = Clock::now();
    // Released in their due order (a jitter larger than the period reorders on the way, as a
    // real network would).
    std::stable_sort(held_.begin(), held_.end(), [](const Held& x, const Held& y) { return x.release < y.release; });
    while (!held_.empty() && held_.front().release <= now) {
        send_to_parryd(held_.front().bytes);
        held_.pop_front();
    }
}

void EgmFaultProxy::poll_once(int timeout_ms) {
    pollfd fds[2] = {{robot_fd_, POLLIN, 0}, {parryd_fd_, POLLIN, 0}};
    const int wait = held_.empty() ? timeout_ms : std::min(timeout_ms, 1);
    if (::poll(fds, 2, wait) > 0) {
        unsigned char buffer[4096];
        for (;;) {
            sockaddr_in source{};
            socklen_t length = sizeof source;
            const ssize_t got = ::recvfrom(robot_fd_, buffer, sizeof buffer, MSG_DONTWAIT,
                                           reinterpret_cast<sockaddr*>(&source), &length);
            if (got < 0) break;
            robot_ = source;
            have_robot_ = true;
            from_robot(std::vector<unsigned char>(buffer, buffer + got));
        }
        for (;;) {
            const ssize_t got = ::recv(parryd_fd_, buffer, sizeof buffer, MSG_DONTWAIT);
            if (got < 0) break;
            from_parryd(buffer, static_cast<std::size_t>(got));
        }
    }
    release_held();
}

}  // namespace parry::sim
