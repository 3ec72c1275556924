// EgmLink (src/egm/egm_link.hpp) over real UDP on loopback, against the test robot peer
// (tests/support/egm_test_robot.hpp). Every link binds port 0 (a free port), so tests can run
// in parallel with each other and with a parryd on 6510.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <ostream>
#include <thread>
#include <vector>

#include "../support/egm_test_robot.hpp"
#include "egm/egm_link.hpp"

// Counts operator new calls while armed: wait_newest() and reply() must not allocate.
namespace {
std::atomic<bool> g_count_allocations{false};
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
    if (g_count_allocations.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
    void* p = std::malloc(size == 0 ? 1 : size);
    if (p == nullptr) std::abort();
    return p;
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace parry {

void PrintTo(EgmLinkError e, std::ostream* os) { *os << egm_link_error_name(e); }
void PrintTo(EgmWaitStatus s, std::ostream* os) { *os << egm_wait_status_name(s); }

namespace {

using test::EgmTestRobot;
using test::TestRobotMessage;

EgmConfig loopback_config(int receive_buffer_bytes = 2048) {
    EgmConfig c;
    std::snprintf(c.listen_address, sizeof c.listen_address, "%s", "127.0.0.1");
    std::snprintf(c.robot_address, sizeof c.robot_address, "%s", "127.0.0.1");
    c.port = 0;  // any free port
    c.receive_buffer_bytes = receive_buffer_bytes;
    return c;
}

EgmSensor make_sensor(std::uint32_t seqno) {
    EgmSensor s;
    s.has_header = true;
    s.header.has_seqno = true;
    s.header.seqno = seqno;
    s.header.has_tm = true;
    s.header.tm = 0;
    s.header.has_mtype = true;
    s.header.mtype = EgmMessageType::kCorrection;
    s.has_planned = true;
    s.planned.has_joints = true;
    for (int i = 0; i < 6; ++i) (void)s.planned.joints.push(10.0 * i + 0.5);
    return s;
}

struct Fixture {
    explicit Fixture(int receive_buffer_bytes = 2048, const char* robot_source = "127.0.0.1") : robot(robot_source) {
        init_status = link.init(loopback_config(receive_buffer_bytes));
        robot.set_target("127.0.0.1", link.local_port());
    }
    EgmLink link;
    EgmLinkError init_status;
    EgmTestRobot robot;
};

TEST(EgmLink, OpensOnAFreePort) {
    Fixture f;
    ASSERT_EQ(f.init_status, EgmLinkError::kOk) << std::strerror(f.link.last_errno());
    ASSERT_TRUE(f.robot.ok()) << f.robot.error();
    EXPECT_TRUE(f.link.is_open());
    EXPECT_NE(f.link.local_port(), 0);
    EXPECT_EQ(f.link.init(loopback_config()), EgmLinkError::kAlreadyOpen);
}

TEST(EgmLink, ExactlyOneReplyPerMessageToItsSource) {
    Fixture f;
    ASSERT_EQ(f.init_status, EgmLinkError::kOk);
    ASSERT_TRUE(f.robot.ok()) << f.robot.error();
    constexpr int kMessages = 20;
    for (int i = 1; i <= kMessages; ++i) {
        TestRobotMessage m;
        m.joints_deg[2] = 1.0 * i;
        const std::uint32_t seqno = f.robot.send_message(m);
        ASSERT_EQ(seqno, static_cast<std::uint32_t>(i));
        EgmRobot in;
        ASSERT_EQ(f.link.wait_newest(1000, in), EgmWaitStatus::kMessage);
        ASSERT_TRUE(in.has_header);
        EXPECT_EQ(in.header.seqno, seqno);
        EXPECT_EQ(in.header.mtype, EgmMessageType::kData);
        ASSERT_EQ(in.feedback.joints.count, 6u);
        EXPECT_EQ(in.feedback.joints.values[2], 1.0 * i);
        EXPECT_EQ(in.motor_state, EgmMotorState::kOn);
        EXPECT_EQ(in.mci_state, EgmMciState::kRunning);
        EXPECT_EQ(in.rapid_exec_state, EgmRapidExecState::kRunning);
        EXPECT_EQ(ntohs(f.link.peer().sin_port), f.robot.local_port());

        g_allocations = 0;
        g_count_allocations = true;
        const EgmLinkError first = f.link.reply(make_sensor(1000 + i));
        const EgmLinkError second = f.link.reply(make_sensor(2000 + i));  // not a second reply
        g_count_allocations = false;
        EXPECT_EQ(first, EgmLinkError::kOk);
        EXPECT_EQ(second, EgmLinkError::kNothingToAnswer);
        EXPECT_EQ(g_allocations.load(), 0);
        ASSERT_EQ(f.robot.receive_replies(1000, 1), 1);
    }
    EXPECT_EQ(f.robot.receive_replies(50, 0), 0);  // nothing more came
    f.robot.finish();
    EXPECT_EQ(f.robot.stats().sent, static_cast<std::uint64_t>(kMessages));
    EXPECT_EQ(f.robot.stats().replies, static_cast<std::uint64_t>(kMessages));
    EXPECT_EQ(f.robot.stats().missing, 0u);
    EXPECT_EQ(f.robot.stats().unmatched, 0u);
    ASSERT_EQ(f.robot.replies().size(), static_cast<std::size_t>(kMessages));
    for (int i = 0; i < kMessages; ++i) {
        const test::TestSensorReply& r = f.robot.replies()[static_cast<std::size_t>(i)];
        EXPECT_TRUE(r.valid);
        EXPECT_EQ(r.seqno, static_cast<std::uint32_t>(1001 + i));
        EXPECT_EQ(r.mtype, 3);  // CORRECTION
        ASSERT_EQ(r.planned_joints.size(), 6u);
        EXPECT_EQ(r.planned_joints[5], 50.5);
        EXPECT_EQ(f.robot.matched_seqnos()[static_cast<std::size_t>(i)], static_cast<std::uint32_t>(i + 1));
        EXPECT_EQ(ntohs(f.robot.reply_sources()[static_cast<std::size_t>(i)].sin_port), f.link.local_port());
    }
    const ctl::EgmCounters& c = f.link.counters();
    EXPECT_EQ(c.received, static_cast<std::uint64_t>(kMessages));
    EXPECT_EQ(c.replied, static_cast<std::uint64_t>(kMessages));
    EXPECT_EQ(c.stale_drained, 0u);
    EXPECT_EQ(c.dropped_foreign + c.dropped_truncated + c.dropped_malformed + c.send_errors, 0u);
}

TEST(EgmLink, ReplyGoesToTheNewestMessagesSourcePort) {
    // Two sockets on the robot's address (the controller's local port may change, e.g. after a
    // restart): the reply follows the newest message.
    Fixture f;
    ASSERT_EQ(f.init_status, EgmLinkError::kOk);
    EgmTestRobot other("127.0.0.1");
    ASSERT_TRUE(other.ok()) << other.error();
    other.set_target("127.0.0.1", f.link.local_port());
    f.robot.send_message();
    other.send_message();
    EgmRobot in;
    ASSERT_EQ(f.link.wait_newest(1000, in), EgmWaitStatus::kMessage);
    EXPECT_EQ(f.link.counters().stale_drained, 1u);
    ASSERT_EQ(f.link.reply(make_sensor(1)), EgmLinkError::kOk);
    EXPECT_EQ(other.receive_replies(1000, 1), 1);
    EXPECT_EQ(f.robot.receive_replies(50, 0), 0);
}

TEST(EgmLink, NewestOfAQueueWinsTheOthersAreStale) {
    Fixture f;
    ASSERT_EQ(f.init_status, EgmLinkError::kOk);
    constexpr int kQueued = 5;
    for (int i = 0; i < kQueued; ++i) ASSERT_NE(f.robot.send_message(), 0u);
    EgmRobot in;
    g_allocations = 0;
    g_count_allocations = true;
    const EgmWaitStatus status = f.link.wait_newest(1000, in);
    g_count_allocations = false;
    EXPECT_EQ(g_allocations.load(), 0);
    ASSERT_EQ(status, EgmWaitStatus::kMessage);
    EXPECT_EQ(in.header.seqno, static_cast<std::uint32_t>(kQueued));
    EXPECT_EQ(f.link.counters().received, static_cast<std::uint64_t>(kQueued));
    EXPECT_EQ(f.link.counters().stale_drained, static_cast<std::uint64_t>(kQueued - 1));
    ASSERT_EQ(f.link.reply(make_sensor(1)), EgmLinkError::kOk);
    ASSERT_EQ(f.robot.receive_replies(1000, 1), 1);
    EXPECT_EQ(f.robot.receive_replies(50, 0), 0);
    f.robot.finish();
    EXPECT_EQ(f.robot.stats().replies, 1u);
    EXPECT_EQ(f.robot.stats().missing, static_cast<std::uint64_t>(kQueued - 1));
    EXPECT_EQ(f.robot.matched_seqnos().at(0), static_cast<std::uint32_t>(kQueued));
    // The queue is empty now.
    EXPECT_EQ(f.link.wait_newest(0, in), EgmWaitStatus::kTimeout);
}

TEST(EgmLink, ForeignSendersAreDroppedAndCounted) {
    Fixture f;
    ASSERT_EQ(f.init_status, EgmLinkError::kOk);
    EgmTestRobot foreign("127.0.0.2");  // loopback answers every 127.x address
    ASSERT_TRUE(foreign.ok()) << foreign.error();
    foreign.set_target("127.0.0.1", f.link.local_port());
    for (int i = 0; i < 3; ++i) ASSERT_NE(foreign.send_message(), 0u);
    EgmRobot in;
    EXPECT_EQ(f.link.wait_newest(50, in), EgmWaitStatus::kTimeout);
    EXPECT_EQ(f.link.counters().dropped_foreign, 3u);
    EXPECT_EQ(f.link.counters().received, 0u);
    EXPECT_EQ(f.link.reply(make_sensor(1)), EgmLinkError::kNothingToAnswer);

    // Interleaved with the robot's: only the robot's count, and the reply goes to the robot.
    foreign.send_message();
    const std::uint32_t seqno = f.robot.send_message();
    foreign.send_message();
    ASSERT_EQ(f.link.wait_newest(1000, in), EgmWaitStatus::kMessage);
    EXPECT_EQ(in.header.seqno, seqno);
    EXPECT_EQ(f.link.counters().dropped_foreign, 5u);
    EXPECT_EQ(f.link.counters().stale_drained, 0u);
    ASSERT_EQ(f.link.reply(make_sensor(1)), EgmLinkError::kOk);
    EXPECT_EQ(f.robot.receive_replies(1000, 1), 1);
    EXPECT_EQ(foreign.receive_replies(50, 0), 0);
}

TEST(EgmLink, OversizedDatagramIsTruncatedAndDropped) {
    Fixture f(2048);
    ASSERT_EQ(f.init_status, EgmLinkError::kOk);
    TestRobotMessage big;
    big.padding = 3000;  // > 2048 B on the wire
    ASSERT_NE(f.robot.send_message(big), 0u);
    EgmRobot in;
    EXPECT_EQ(f.link.wait_newest(50, in), EgmWaitStatus::kTimeout);
    EXPECT_EQ(f.link.counters().dropped_truncated, 1u);
    EXPECT_EQ(f.link.counters().dropped_malformed, 0u);

    // Just under the buffer is fine (an unknown field the decoder skips).
    TestRobotMessage fits;
    fits.padding = 1800;
    ASSERT_LE(test::encode_test_robot_message(fits).size(), 2048u);
    const std::uint32_t seqno = f.robot.send_message(fits);
    ASSERT_EQ(f.link.wait_newest(1000, in), EgmWaitStatus::kMessage);
    EXPECT_EQ(in.header.seqno, seqno);
    EXPECT_EQ(f.link.counters().dropped_truncated, 1u);

    // Exactly the buffer's size is not truncated either (sent raw: send_message() would stamp
    // tm and the clock, which changes the size).
    TestRobotMessage exact;
    exact.seqno = 4242;
    exact.padding = 1800;
    while (test::encode_test_robot_message(exact).size() < 2048) ++exact.padding;
    const std::vector<unsigned char> bytes = test::encode_test_robot_message(exact);
    ASSERT_EQ(bytes.size(), 2048u);
    ASSERT_TRUE(f.robot.send_raw(bytes.data(), bytes.size()));
    ASSERT_EQ(f.link.wait_newest(1000, in), EgmWaitStatus::kMessage);
    EXPECT_EQ(in.header.seqno, 4242u);
    EXPECT_EQ(f.link.counters().dropped_truncated, 1u);
    // One byte more is truncated.
    exact.padding += 1;
    const std::vector<unsigned char> over = test::encode_test_robot_message(exact);
    ASSERT_EQ(over.size(), 2049u);
    ASSERT_TRUE(f.robot.send_raw(over.data(), over.size()));
    EXPECT_EQ(f.link.wait_newest(50, in), EgmWaitStatus::kTimeout);
    EXPECT_EQ(f.link.counters().dropped_truncated, 2u);

    // A larger buffer takes the big one.
    Fixture g(4096);
    ASSERT_EQ(g.init_status, EgmLinkError::kOk);
    ASSERT_NE(g.robot.send_message(big), 0u);
    ASSERT_EQ(g.link.wait_newest(1000, in), EgmWaitStatus::kMessage)
        << "truncated " << g.link.counters().dropped_truncated << " malformed " << g.link.counters().dropped_malformed
        << " (" << egm_decode_status_name(g.link.last_decode_status()) << ") foreign "
        << g.link.counters().dropped_foreign;
    EXPECT_EQ(g.link.counters().dropped_truncated, 0u);
}

TEST(EgmLink, GarbageIsDroppedAsMalformed) {
    Fixture f;
    ASSERT_EQ(f.init_status, EgmLinkError::kOk);
    const unsigned char garbage[] = {0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff};
    const unsigned char cut[] = {0x0a, 0x20, 0x08, 0x01};  // header claims 32 bytes, has 2
    ASSERT_TRUE(f.robot.send_raw(garbage, sizeof garbage));
    ASSERT_TRUE(f.robot.send_raw(cut, sizeof cut));
    EgmRobot in;
    EXPECT_EQ(f.link.wait_newest(50, in), EgmWaitStatus::kTimeout);
    EXPECT_EQ(f.link.counters().dropped_malformed, 2u);
    EXPECT_NE(f.link.last_decode_status(), EgmDecodeStatus::kOk);

    // A valid message followed by garbage in the same drain: the valid one is kept.
    const std::uint32_t seqno = f.robot.send_message();
    ASSERT_TRUE(f.robot.send_raw(garbage, sizeof garbage));
    ASSERT_EQ(f.link.wait_newest(1000, in), EgmWaitStatus::kMessage);
    EXPECT_EQ(in.header.seqno, seqno);
    EXPECT_EQ(f.link.counters().dropped_malformed, 3u);
    EXPECT_EQ(f.link.counters().received, 1u);
}

TEST(EgmLink, TimeoutWhenSilent) {
    Fixture f;
    ASSERT_EQ(f.init_status, EgmLinkError::kOk);
    EgmRobot in;
    const auto t0 = std::chrono::steady_clock::now();
    EXPECT_EQ(f.link.wait_newest(30, in), EgmWaitStatus::kTimeout);
    const auto waited = std::chrono::steady_clock::now() - t0;
    EXPECT_GE(waited, std::chrono::milliseconds(29));
    EXPECT_LT(waited, std::chrono::milliseconds(500));
    EXPECT_EQ(f.link.wait_newest(0, in), EgmWaitStatus::kTimeout);
    EXPECT_EQ(f.link.wait_newest(-5, in), EgmWaitStatus::kTimeout);

    // Junk does not end the wait early: a timeout is always the whole timeout of silence.
    EgmTestRobot foreign("127.0.0.2");
    ASSERT_TRUE(foreign.ok()) << foreign.error();
    foreign.set_target("127.0.0.1", f.link.local_port());
    foreign.send_message();
    const auto t1 = std::chrono::steady_clock::now();
    EXPECT_EQ(f.link.wait_newest(30, in), EgmWaitStatus::kTimeout);
    EXPECT_GE(std::chrono::steady_clock::now() - t1, std::chrono::milliseconds(29));
    EXPECT_EQ(f.link.counters().dropped_foreign, 1u);
}

TEST(EgmLink, ErrorsAreValuesWithNames) {
    EgmLink closed;
    EgmRobot in;
    EXPECT_EQ(closed.wait_newest(0, in), EgmWaitStatus::kError);
    EXPECT_EQ(closed.reply(make_sensor(1)), EgmLinkError::kNotOpen);

    EgmConfig bad = loopback_config();
    std::snprintf(bad.robot_address, sizeof bad.robot_address, "%s", "robot");
    EXPECT_EQ(closed.init(bad), EgmLinkError::kBadConfig);
    bad = loopback_config(1024);
    EXPECT_EQ(closed.init(bad), EgmLinkError::kBadConfig);
    EXPECT_FALSE(closed.is_open());

    EgmConfig elsewhere = loopback_config();
    std::snprintf(elsewhere.listen_address, sizeof elsewhere.listen_address, "%s", "192.0.2.1");  // TEST-NET
    EXPECT_EQ(closed.init(elsewhere), EgmLinkError::kBind);
    EXPECT_NE(closed.last_errno(), 0);
    EXPECT_FALSE(closed.is_open());

    // A sensor that does not encode is refused, and the message can still be answered.
    Fixture f;
    ASSERT_EQ(f.init_status, EgmLinkError::kOk);
    f.robot.send_message();
    ASSERT_EQ(f.link.wait_newest(1000, in), EgmWaitStatus::kMessage);
    EgmSensor broken = make_sensor(1);
    broken.planned.joints.count = 7;
    EXPECT_EQ(f.link.reply(broken), EgmLinkError::kEncode);
    EXPECT_EQ(f.link.reply(make_sensor(1)), EgmLinkError::kOk);
    f.link.close();
    EXPECT_FALSE(f.link.is_open());
    EXPECT_EQ(f.link.reply(make_sensor(1)), EgmLinkError::kNotOpen);

    for (int e = 0; e <= static_cast<int>(EgmLinkError::kSend); ++e) {
        EXPECT_STRNE(egm_link_error_name(static_cast<EgmLinkError>(e)), "?") << e;
    }
    for (int s = 0; s <= static_cast<int>(EgmWaitStatus::kError); ++s) {
        EXPECT_STRNE(egm_wait_status_name(static_cast<EgmWaitStatus>(s)), "?") << s;
    }
}

TEST(EgmLink, RunAtTheEgmCycleAgainstAnEchoLoop) {
    // A short version of the latency bench: the robot at 4 ms, parryd's loop in its own thread.
    Fixture f;
    ASSERT_EQ(f.init_status, EgmLinkError::kOk);
    std::atomic<bool> stop{false};
    std::thread echo([&] {
        EgmRobot in;
        std::uint32_t seqno = 0;
        while (!stop.load()) {
            if (f.link.wait_newest(20, in) == EgmWaitStatus::kMessage) (void)f.link.reply(make_sensor(++seqno));
        }
    });
    f.robot.run(std::chrono::milliseconds(4), 50);
    f.robot.finish();
    stop = true;
    echo.join();
    EXPECT_EQ(f.robot.stats().sent, 50u);
    // Loopback on a loaded test machine may lose the odd reply deadline; never most of them.
    EXPECT_GE(f.robot.stats().replies, 45u);
    EXPECT_EQ(f.robot.stats().replies + f.robot.stats().missing, 50u);
    EXPECT_EQ(f.link.counters().replied, f.link.counters().received - f.link.counters().stale_drained);
}

}  // namespace
}  // namespace parry
