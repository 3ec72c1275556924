#include "egm/egm_link.hpp"

#include <arpa/inet.h>
#include <poll.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <new>

namespace parry {

namespace {

[[nodiscard]] bool is_complete_robot_message(const EgmRobot& m) {
    return m.has_header && m.header.has_seqno && m.has_feedback && m.feedback.has_joints &&
           m.feedback.joints.count == 6 && m.has_motor_state && m.has_mci_state && m.has_rapid_exec_state;
}

[[nodiscard]] std::int64_t monotonic_ms() {
    timespec now{};
    ::clock_gettime(CLOCK_MONOTONIC, &now);
    return static_cast<std::int64_t>(now.tv_sec) * 1000 + now.tv_nsec / 1000000;
}

}  // namespace

EgmLink::~EgmLink() { close(); }

void EgmLink::close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
    delete[] receive_buffer_;
    receive_buffer_ = nullptr;
    receive_capacity_ = 0;
    has_peer_ = false;
    reply_due_ = false;
    local_port_ = 0;
}

EgmLinkError EgmLink::init(const EgmConfig& config) {
    if (fd_ >= 0) return EgmLinkError::kAlreadyOpen;
    counters_ = ctl::EgmCounters{};
    last_errno_ = 0;
    last_decode_status_ = EgmDecodeStatus::kOk;

    in_addr listen{};
    in_addr robot{};
    if (::inet_pton(AF_INET, config.listen_address, &listen) != 1 ||
        ::inet_pton(AF_INET, config.robot_address, &robot) != 1 || config.port < 0 || config.port > 65535 ||
        config.receive_buffer_bytes < kEgmMinReceiveBufferBytes ||
        config.receive_buffer_bytes > kEgmMaxReceiveBufferBytes || config.robot_port < 0 || config.robot_port > 65535) {
        return EgmLinkError::kBadConfig;
    }
    robot_address_ = robot.s_addr;
    robot_port_ = htons(static_cast<std::uint16_t>(config.robot_port));
    has_seqno_ = false;

    receive_capacity_ = static_cast<std::size_t>(config.receive_buffer_bytes);
    receive_buffer_ = new (std::nothrow) unsigned char[receive_capacity_];
    if (receive_buffer_ == nullptr) {
        receive_capacity_ = 0;
        return EgmLinkError::kNoMemory;
    }

    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd_ < 0) {
        last_errno_ = errno;
        close();
        return EgmLinkError::kSocket;
    }
    const int one = 1;
    if (::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) != 0) {
        last_errno_ = errno;
        close();
        return EgmLinkError::kSocketOption;
    }
    sockaddr_in local{};
    local.sin_family = AF_INET;
    local.sin_addr = listen;
    local.sin_port = htons(static_cast<std::uint16_t>(config.port));
    if (::bind(fd_, reinterpret_cast<const sockaddr*>(&local), sizeof local) != 0) {
        last_errno_ = errno;
        close();
        return EgmLinkError::kBind;
    }
    socklen_t length = sizeof local;
    if (::getsockname(fd_, reinterpret_cast<sockaddr*>(&local), &length) == 0) local_port_ = ntohs(local.sin_port);
    // With the robot's port known, the kernel itself filters: a datagram from any other endpoint
    // is dropped before it takes room in the receive queue, so a flood from elsewhere cannot
    // crowd the robot's messages out of it (the address check below stays as a second gate).
    if (robot_port_ != 0) {
        sockaddr_in robot_endpoint{};
        robot_endpoint.sin_family = AF_INET;
        robot_endpoint.sin_addr = robot;
        robot_endpoint.sin_port = robot_port_;
        if (::connect(fd_, reinterpret_cast<const sockaddr*>(&robot_endpoint), sizeof robot_endpoint) != 0) {
            last_errno_ = errno;
            close();
            return EgmLinkError::kBind;
        }
    }
    return EgmLinkError::kOk;
}

bool EgmLink::drain(EgmRobot& out, bool& failed) {
    bool kept = false;
    for (;;) {
        sockaddr_in source{};
        socklen_t source_length = sizeof source;
        const ssize_t got = ::recvfrom(fd_, receive_buffer_, receive_capacity_, MSG_DONTWAIT | MSG_TRUNC,
                                       reinterpret_cast<sockaddr*>(&source), &source_length);
        if (got < 0) {
            if (errno == EINTR) continue;
            if (errno == EAGAIN || errno == EWOULDBLOCK) break;
            // ICMP errors from an earlier send surface here on some stacks; nothing is lost
            // from the queue, so count it and stop this drain.
            last_errno_ = errno;
            ++counters_.receive_errors;
            failed = !kept;
            break;
        }
        if (source.sin_family != AF_INET || source.sin_addr.s_addr != robot_address_ ||
            (robot_port_ != 0 && source.sin_port != robot_port_)) {
            ++counters_.dropped_foreign;
            continue;
        }
        const auto size = static_cast<std::size_t>(got);
        if (size > receive_capacity_) {  // MSG_TRUNC: `got` is the datagram's real length
            ++counters_.dropped_truncated;
            continue;
        }
        EgmDecodeStatus status = decode_egm_robot(receive_buffer_, size, scratch_);
        // A datagram cut at a field boundary still parses; one without the fields every
        // controller message carries (header seqno, the six measured joints, motor, MCI and RAPID
        // states) is not a message to act on: its missing states would read as "robot stopped".
        if (status == EgmDecodeStatus::kOk && !is_complete_robot_message(scratch_))
            status = EgmDecodeStatus::kMissingRequiredField;
        if (status != EgmDecodeStatus::kOk) {
            last_decode_status_ = status;
            ++counters_.dropped_malformed;
            continue;
        }
        if (scratch_.has_header && scratch_.header.has_seqno) {
            const std::uint32_t seqno = scratch_.header.seqno;
            const auto ahead = static_cast<std::int32_t>(seqno - last_seqno_);
            // Another source port is another controller socket (a restart): a count of its own.
            if (has_seqno_ && source.sin_port == seqno_port_ && ahead <= 0 && ahead > -kReorderWindow) {
                ++counters_.dropped_old;
                continue;
            }
            last_seqno_ = seqno;
            seqno_port_ = source.sin_port;
            has_seqno_ = true;
        }
        ++counters_.received;
        if (kept) ++counters_.stale_drained;
        out = scratch_;
        peer_ = source;
        kept = true;
    }
    return kept;
}

EgmWaitStatus EgmLink::wait_newest(int timeout_ms, EgmRobot& out) {
    if (fd_ < 0) return EgmWaitStatus::kError;
    if (timeout_ms < 0) timeout_ms = 0;
    const std::int64_t deadline = monotonic_ms() + timeout_ms;
    int wait_ms = timeout_ms;
    for (;;) {
        pollfd p{};
        p.fd = fd_;
        p.events = POLLIN;
        const int ready = ::poll(&p, 1, wait_ms);
        if (ready < 0 && errno != EINTR) {
            last_errno_ = errno;
            ++counters_.receive_errors;
            return EgmWaitStatus::kError;
        }
        if (ready > 0) {
            bool failed = false;
            if (drain(out, failed)) {
                has_peer_ = true;
                reply_due_ = true;
                return EgmWaitStatus::kMessage;
            }
            if (failed) return EgmWaitStatus::kError;
        }
        const std::int64_t left = deadline - monotonic_ms();
        if (left <= 0) return EgmWaitStatus::kTimeout;
        wait_ms = static_cast<int>(left);
    }
}

EgmLinkError EgmLink::reply(const EgmSensor& sensor) {
    if (fd_ < 0) return EgmLinkError::kNotOpen;
    if (!reply_due_) return EgmLinkError::kNothingToAnswer;
    std::size_t size = 0;
    if (encode_egm_sensor(sensor, send_buffer_, sizeof send_buffer_, size) != EgmEncodeStatus::kOk) {
        return EgmLinkError::kEncode;
    }
    reply_due_ = false;  // one attempt per message, whatever happens below
    const ssize_t sent =
        ::sendto(fd_, send_buffer_, size, MSG_DONTWAIT, reinterpret_cast<const sockaddr*>(&peer_), sizeof peer_);
    if (sent < 0 || static_cast<std::size_t>(sent) != size) {
        last_errno_ = sent < 0 ? errno : EMSGSIZE;
        ++counters_.send_errors;
        return EgmLinkError::kSend;
    }
    ++counters_.replied;
    return EgmLinkError::kOk;
}

}  // namespace parry
