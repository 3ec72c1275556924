#pragma once
// A test-only stand-in for the robot controller's side of EGM (host code, may use std).
//
// Like an IRC5 it is the UDP *client* (egm.md §2.1): it binds a chosen source address (any
// 127.x.y.z works on loopback, so a "foreign" sender is just another 127 address), sends
// EgmRobot datagrams (header seqno/tm/mtype DATA, feedBack joints in degrees + clock, motor,
// MCI and RAPID states) to parryd's address, and receives the EgmSensor replies.
//
// Matching replies to requests: EgmSensor carries parryd's OWN sequence number, not the robot's
// (egm.md §2.4), so replies are matched by order and time, as the controller itself does: a
// reply answers the newest message sent before it arrived that has no reply yet; older messages
// still unanswered at that point count as missing (parryd skipped them, e.g. drained as stale),
// and so does the newest one when no reply came before the next send (run()) or before
// finish(). The latency recorded is receive -> reply as the peer sees it: from just before
// sendto() of the request to just after recvfrom() of its reply (steady clock), so it includes
// both loopback hops and parryd's whole turn-around.
//
// The header fields of each reply are decoded too (a tiny EgmSensor reader below), so tests can
// check what parryd sent.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <deque>
#include <string>
#include <vector>

namespace parry::test {

// ---- a minimal proto2 writer for EgmRobot (the firmware only decodes it, so none exists) ----

class ProtoWriter {
public:
    void varint(std::uint64_t v) {
        while (v >= 0x80) {
            bytes.push_back(static_cast<unsigned char>(v | 0x80));
            v >>= 7;
        }
        bytes.push_back(static_cast<unsigned char>(v));
    }
    void tag(std::uint32_t field, std::uint32_t wire) { varint((static_cast<std::uint64_t>(field) << 3) | wire); }
    void varint_field(std::uint32_t field, std::uint64_t v) {
        tag(field, 0);
        varint(v);
    }
    void double_field(std::uint32_t field, double v) {
        tag(field, 1);
        const auto bits = std::bit_cast<std::uint64_t>(v);
        for (int i = 0; i < 8; ++i) bytes.push_back(static_cast<unsigned char>(bits >> (8 * i)));
    }
    void message_field(std::uint32_t field, const ProtoWriter& inner) {
        tag(field, 2);
        varint(inner.bytes.size());
        bytes.insert(bytes.end(), inner.bytes.begin(), inner.bytes.end());
    }
    std::vector<unsigned char> bytes;
};

struct TestRobotMessage {
    std::uint32_t seqno = 0;
    std::uint32_t tm = 0;                                       // ms
    double joints_deg[6] = {0.0, -5.7, 20.0, 0.0, -14.3, 0.0};  // feedBack.joints, degrees
    std::uint64_t clock_sec = 0;                                // feedBack.time
    std::uint64_t clock_usec = 0;
    int motor_state = 1;  // MOTORS_ON
    int mci_state = 3;    // MCI_RUNNING
    int rapid_state = 2;  // RAPID_RUNNING
    // Extra bytes in an unknown field (number 100, LEN): the decoder skips it; tests use it to
    // make a datagram larger than parryd's receive buffer.
    std::size_t padding = 0;
};

inline std::vector<unsigned char> encode_test_robot_message(const TestRobotMessage& m) {
    ProtoWriter header;
    header.varint_field(1, m.seqno);
    header.varint_field(2, m.tm);
    header.varint_field(3, 2);  // MSGTYPE_DATA
    ProtoWriter joints;
    for (const double j : m.joints_deg) joints.double_field(1, j);
    ProtoWriter clock;
    clock.varint_field(1, m.clock_sec);
    clock.varint_field(2, m.clock_usec);
    ProtoWriter feedback;
    feedback.message_field(1, joints);
    feedback.message_field(4, clock);
    ProtoWriter motor, mci, rapid;
    motor.varint_field(1, static_cast<std::uint64_t>(m.motor_state));
    mci.varint_field(1, static_cast<std::uint64_t>(m.mci_state));
    rapid.varint_field(1, static_cast<std::uint64_t>(m.rapid_state));
    ProtoWriter robot;
    robot.message_field(1, header);
    robot.message_field(2, feedback);
    robot.message_field(4, motor);
    robot.message_field(5, mci);
    robot.message_field(8, rapid);
    if (m.padding > 0) {
        robot.tag(100, 2);
        robot.varint(m.padding);
        robot.bytes.insert(robot.bytes.end(), m.padding, static_cast<unsigned char>(0x5a));
    }
    return robot.bytes;
}

// ---- a minimal EgmSensor reader: header and planned.joints ----

struct TestSensorReply {
    bool valid = false;
    bool has_seqno = false;
    std::uint32_t seqno = 0;
    std::uint32_t tm = 0;
    int mtype = 0;
    std::vector<double> planned_joints;  // degrees
};

namespace detail {
inline bool read_varint(const unsigned char*& p, const unsigned char* end, std::uint64_t& v) {
    v = 0;
    for (int shift = 0; shift < 64 && p < end; shift += 7) {
        const unsigned char b = *p++;
        v |= static_cast<std::uint64_t>(b & 0x7f) << shift;
        if ((b & 0x80) == 0) return true;
    }
    return false;
}
// Calls f(field, wire, payload_begin, payload_end, varint_value) for each field.
template <typename F>
bool for_each_field(const unsigned char* p, const unsigned char* end, F&& f) {
    while (p < end) {
        std::uint64_t key = 0;
        if (!read_varint(p, end, key)) return false;
        const auto field = static_cast<std::uint32_t>(key >> 3);
        const auto wire = static_cast<std::uint32_t>(key & 7);
        std::uint64_t value = 0;
        const unsigned char* begin = p;
        if (wire == 0) {
            if (!read_varint(p, end, value)) return false;
        } else if (wire == 1) {
            if (end - p < 8) return false;
            std::memcpy(&value, p, 8);
            p += 8;
        } else if (wire == 2) {
            if (!read_varint(p, end, value) || value > static_cast<std::uint64_t>(end - p)) return false;
            begin = p;
            p += value;
        } else if (wire == 5) {
            if (end - p < 4) return false;
            p += 4;
        } else {
            return false;
        }
        if (!f(field, wire, begin, p, value)) return false;
    }
    return true;
}
}  // namespace detail

inline TestSensorReply decode_test_sensor_reply(const unsigned char* data, std::size_t size) {
    using detail::for_each_field;
    TestSensorReply r;
    r.valid = for_each_field(
        data, data + size,
        [&](std::uint32_t f, std::uint32_t w, const unsigned char* b, const unsigned char* e, std::uint64_t) {
            if (f == 1 && w == 2) {
                return for_each_field(b, e,
                                      [&](std::uint32_t hf, std::uint32_t hw, const unsigned char*,
                                          const unsigned char*, std::uint64_t v) {
                                          if (hw == 0 && hf == 1) {
                                              r.has_seqno = true;
                                              r.seqno = static_cast<std::uint32_t>(v);
                                          }
                                          if (hw == 0 && hf == 2) r.tm = static_cast<std::uint32_t>(v);
                                          if (hw == 0 && hf == 3) r.mtype = static_cast<int>(v);
                                          return true;
                                      });
            }
            if (f == 2 && w == 2) {  // planned
                return for_each_field(b, e,
                                      [&](std::uint32_t pf, std::uint32_t pw, const unsigned char* pb,
                                          const unsigned char* pe, std::uint64_t) {
                                          if (pf != 1 || pw != 2) return true;
                                          return for_each_field(
                                              pb, pe,
                                              [&](std::uint32_t jf, std::uint32_t jw, const unsigned char*,
                                                  const unsigned char*, std::uint64_t v) {
                                                  if (jf == 1 && jw == 1)
                                                      r.planned_joints.push_back(std::bit_cast<double>(v));
                                                  return true;
                                              });
                                      });
            }
            return true;
        });
    return r;
}

// ---- the peer ----

class EgmTestRobot {
public:
    using Clock = std::chrono::steady_clock;

    struct Stats {
        std::uint64_t sent = 0;                // EgmRobot messages (send_message / run)
        std::uint64_t replies = 0;             // replies received and matched to a message
        std::uint64_t missing = 0;             // messages that got no reply
        std::uint64_t unmatched = 0;           // replies with no unanswered message before them
        std::vector<std::int64_t> latency_ns;  // per matched reply: send -> reply received
    };

    // Binds a UDP socket to source_address:source_port (0 = any free port).
    explicit EgmTestRobot(const char* source_address, std::uint16_t source_port = 0) {
        fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
        if (fd_ < 0) {
            error_ = std::string("socket: ") + std::strerror(errno);
            return;
        }
        sockaddr_in local{};
        local.sin_family = AF_INET;
        local.sin_port = htons(source_port);
        if (::inet_pton(AF_INET, source_address, &local.sin_addr) != 1) {
            error_ = std::string("bad source address ") + source_address;
            return;
        }
        if (::bind(fd_, reinterpret_cast<const sockaddr*>(&local), sizeof local) != 0) {
            error_ = std::string("bind ") + source_address + ": " + std::strerror(errno);
            return;
        }
        socklen_t length = sizeof local;
        ::getsockname(fd_, reinterpret_cast<sockaddr*>(&local), &length);
        local_port_ = ntohs(local.sin_port);
    }
    ~EgmTestRobot() {
        if (fd_ >= 0) ::close(fd_);
    }
    EgmTestRobot(const EgmTestRobot&) = delete;
    EgmTestRobot& operator=(const EgmTestRobot&) = delete;

    [[nodiscard]] bool ok() const { return fd_ >= 0 && error_.empty(); }
    [[nodiscard]] const std::string& error() const { return error_; }
    [[nodiscard]] std::uint16_t local_port() const { return local_port_; }

    // Where parryd listens.
    void set_target(const char* address, std::uint16_t port) {
        target_ = sockaddr_in{};
        target_.sin_family = AF_INET;
        target_.sin_port = htons(port);
        ::inet_pton(AF_INET, address, &target_.sin_addr);
    }

    // Any bytes, not counted as a message (garbage, foreign traffic, ...).
    bool send_raw(const void* data, std::size_t size) {
        return ::sendto(fd_, data, size, 0, reinterpret_cast<const sockaddr*>(&target_), sizeof target_) ==
               static_cast<ssize_t>(size);
    }

    // The next EgmRobot (seqno = previous + 1, tm = ms since construction); `message` supplies
    // the rest (its seqno/tm are overwritten). Returns the seqno sent, 0 on failure.
    std::uint32_t send_message(TestRobotMessage message = {}) {
        message.seqno = ++seqno_;
        const auto now = Clock::now();
        const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now - start_).count();
        message.tm = static_cast<std::uint32_t>(ms);
        message.clock_sec = static_cast<std::uint64_t>(ms / 1000);
        message.clock_usec = static_cast<std::uint64_t>((ms % 1000) * 1000);
        const std::vector<unsigned char> bytes = encode_test_robot_message(message);
        const auto sent_at = Clock::now();
        if (!send_raw(bytes.data(), bytes.size())) return 0;
        pending_.push_back({message.seqno, sent_at});
        ++stats_.sent;
        return message.seqno;
    }

    // Receives replies for up to timeout_ms (returns early after `want` replies; want 0 = wait
    // the whole time). Each is matched and recorded; returns how many arrived.
    int receive_replies(int timeout_ms, int want = 1) {
        const auto deadline = Clock::now() + std::chrono::milliseconds(timeout_ms);
        int got = 0;
        for (;;) {
            const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
            pollfd p{fd_, POLLIN, 0};
            const int ready = ::poll(&p, 1, left > 0 ? static_cast<int>(left) : 0);
            if (ready > 0) {
                while (receive_one()) ++got;
                if (want > 0 && got >= want) return got;
            }
            if (left <= 0) return got;
        }
    }

    // Like the controller: every `period`, send one message, and take the replies that arrive
    // before the next send. A message without a reply by then counts as missing.
    void run(std::chrono::nanoseconds period, std::uint64_t cycles, const TestRobotMessage& message = {}) {
        timespec next{};
        ::clock_gettime(CLOCK_MONOTONIC, &next);
        for (std::uint64_t i = 0; i < cycles; ++i) {
            send_message(message);
            add(next, period.count());
            wait_replies_until(next);
            expire_pending();
        }
    }

    // Counts every message still unanswered as missing (call once at the end).
    void finish() { expire_pending(); }

    [[nodiscard]] const Stats& stats() const { return stats_; }
    [[nodiscard]] const std::vector<TestSensorReply>& replies() const { return replies_; }
    // The source endpoint of each reply (to check parryd answered THIS socket).
    [[nodiscard]] const std::vector<sockaddr_in>& reply_sources() const { return reply_sources_; }
    // The seqno of the message each reply was matched to (0 for unmatched replies).
    [[nodiscard]] const std::vector<std::uint32_t>& matched_seqnos() const { return matched_; }

private:
    struct Pending {
        std::uint32_t seqno;
        Clock::time_point sent_at;
    };

    static void add(timespec& t, std::int64_t ns) {
        t.tv_nsec += ns;
        while (t.tv_nsec >= 1000000000) {
            t.tv_nsec -= 1000000000;
            ++t.tv_sec;
        }
    }

    void wait_replies_until(const timespec& until) {
        for (;;) {
            timespec now{};
            ::clock_gettime(CLOCK_MONOTONIC, &now);
            const std::int64_t left_ns = (until.tv_sec - now.tv_sec) * 1000000000LL + (until.tv_nsec - now.tv_nsec);
            if (left_ns <= 0) return;
            const timespec timeout{static_cast<time_t>(left_ns / 1000000000LL),
                                   static_cast<long>(left_ns % 1000000000LL)};
            pollfd p{fd_, POLLIN, 0};
            if (::ppoll(&p, 1, &timeout, nullptr) > 0) {
                while (receive_one()) {
                }
            }
        }
    }

    bool receive_one() {
        unsigned char buffer[2048];
        sockaddr_in source{};
        socklen_t length = sizeof source;
        const ssize_t got =
            ::recvfrom(fd_, buffer, sizeof buffer, MSG_DONTWAIT, reinterpret_cast<sockaddr*>(&source), &length);
        if (got < 0) return false;
        const auto received_at = Clock::now();
        replies_.push_back(decode_test_sensor_reply(buffer, static_cast<std::size_t>(got)));
        reply_sources_.push_back(source);
        if (pending_.empty()) {
            ++stats_.unmatched;
            matched_.push_back(0);
            return true;
        }
        // The newest unanswered message is the one answered; older ones were skipped.
        const Pending answered = pending_.back();
        stats_.missing += pending_.size() - 1;
        pending_.clear();
        ++stats_.replies;
        matched_.push_back(answered.seqno);
        stats_.latency_ns.push_back(
            std::chrono::duration_cast<std::chrono::nanoseconds>(received_at - answered.sent_at).count());
        return true;
    }

    void expire_pending() {
        stats_.missing += pending_.size();
        pending_.clear();
    }

    int fd_ = -1;
    std::string error_;
    std::uint16_t local_port_ = 0;
    sockaddr_in target_{};
    std::uint32_t seqno_ = 0;
    Clock::time_point start_ = Clock::now();
    std::deque<Pending> pending_;
    Stats stats_;
    std::vector<TestSensorReply> replies_;
    std::vector<sockaddr_in> reply_sources_;
    std::vector<std::uint32_t> matched_;
};

// min / median / p99 / max of a latency sample, in ns (sorted copy).
struct LatencySummary {
    std::int64_t min = 0, median = 0, p99 = 0, max = 0;
    std::size_t count = 0;
};
inline LatencySummary summarize_latency(std::vector<std::int64_t> ns) {
    LatencySummary s;
    s.count = ns.size();
    if (ns.empty()) return s;
    std::sort(ns.begin(), ns.end());
    s.min = ns.front();
    s.max = ns.back();
    s.median = ns[ns.size() / 2];
    s.p99 = ns[std::min(ns.size() - 1, (ns.size() * 99) / 100)];
    return s;
}

}  // namespace parry::test
