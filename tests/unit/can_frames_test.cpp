// The CAN frames (include/parry/can_frames.hpp) and the frame path (include/parry/can_link.hpp):
// round trips of every frame over every field's range, rejection of malformed frames, the DBC
// file agreeing with the header, and real read()/write() of struct can_frame over AF_UNIX socket
// pairs (this machine's kernel has no CAN; a raw CAN socket uses the same calls).
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include "parry/can_frames.hpp"
#include "parry/can_link.hpp"
#include "../repo_file.hpp"

namespace {

using namespace parry::can;

Status sample_status() {
    Status s;
    s.state = State::kReady;
    s.counter = 7;
    s.faults = fault::kCameraLost | fault::kCanBus;
    s.enabled = true;
    s.table_ok = true;
    s.loop_max_latency_us = 1234;
    s.throws_seen = 42;
    return s;
}

template <class Msg>
Msg round_trip(const Msg& in) {
    can_frame f{};
    EXPECT_EQ(encode(in, f), EncodeStatus::kOk);
    Msg out{};
    EXPECT_EQ(decode(f, out), DecodeStatus::kOk);
    return out;
}

TEST(Crc8, CheckValueAndIdCoverage) {
    const char* check = "123456789";
    EXPECT_EQ(crc8_j1850(reinterpret_cast<const std::uint8_t*>(check), 9), 0x4B);
    const std::uint8_t data[2] = {1, 2};
    EXPECT_NE(frame_checksum(kStatusId, data, 2), frame_checksum(kThrowResultId, data, 2));
}

TEST(StatusFrame, LayoutAndDlc) {
    can_frame f{};
    ASSERT_EQ(encode(sample_status(), f), EncodeStatus::kOk);
    EXPECT_EQ(f.can_id, kStatusId);
    EXPECT_EQ(f.len, 8);
    EXPECT_EQ(f.data[0], 0x72);  // state 2, counter 7
    EXPECT_EQ(f.data[1], 0x08);  // camera lost
    EXPECT_EQ(f.data[2], 0x04);  // CAN bus (bit 10)
    EXPECT_EQ(f.data[3], 0x09);  // enabled, table ok
    EXPECT_EQ(f.data[4], 1234 & 0xFF);
    EXPECT_EQ(f.data[5], 1234 >> 8);
    EXPECT_EQ(f.data[6], 42);
    EXPECT_EQ(f.data[7], frame_checksum(kStatusId, f.data, 7));
}

TEST(StatusFrame, RoundTripEveryFieldRange) {
    for (std::uint8_t st = 0; st < kStateCount; ++st) {
        for (std::uint8_t c = 0; c < kCounterModulus; ++c) {
            Status s = sample_status();
            s.state = static_cast<State>(st);
            s.counter = c;
            EXPECT_EQ(round_trip(s), s);
        }
    }
    for (int b = 0; b < 11; ++b) {
        Status s = sample_status();
        s.faults = static_cast<std::uint16_t>(1u << b);
        EXPECT_EQ(round_trip(s), s) << "fault bit " << b;
    }
    Status all = sample_status();
    all.faults = fault::kDefined;
    EXPECT_EQ(round_trip(all), all);
    for (int flags = 0; flags < 16; ++flags) {
        Status s = sample_status();
        s.enabled = (flags & 1) != 0;
        s.egm_running = (flags & 2) != 0;
        s.camera_ok = (flags & 4) != 0;
        s.table_ok = (flags & 8) != 0;
        EXPECT_EQ(round_trip(s), s);
    }
    for (std::uint32_t us : {0u, 1u, 255u, 256u, 4000u, 65534u, 65535u}) {
        Status s = sample_status();
        s.loop_max_latency_us = static_cast<std::uint16_t>(us);
        EXPECT_EQ(round_trip(s), s);
    }
    for (unsigned n = 0; n < 256; ++n) {
        Status s = sample_status();
        s.throws_seen = static_cast<std::uint8_t>(n);
        EXPECT_EQ(round_trip(s), s);
    }
    EXPECT_EQ(saturate_latency_us(-5), 0);
    EXPECT_EQ(saturate_latency_us(70000), 65535);
    EXPECT_EQ(saturate_latency_us(812), 812);
}

TEST(StatusFrame, EncodeRejectsOutOfRange) {
    can_frame f{};
    f.can_id = 0x7FF;
    Status s = sample_status();
    s.counter = 16;
    EXPECT_EQ(encode(s, f), EncodeStatus::kBadValue);
    s = sample_status();
    s.faults = 1u << 11;
    EXPECT_EQ(encode(s, f), EncodeStatus::kBadValue);
    s = sample_status();
    s.state = static_cast<State>(kStateCount);
    EXPECT_EQ(encode(s, f), EncodeStatus::kBadValue);
    EXPECT_EQ(f.can_id, 0x7FFu) << "a refused encode leaves the frame alone";
}

TEST(CommandFrame, RoundTripEveryFieldRange) {
    for (int bits = 0; bits < 8; ++bits) {
        for (std::uint8_t c = 0; c < kCounterModulus; ++c) {
            Command cmd;
            cmd.enable = (bits & 1) != 0;
            cmd.estop = (bits & 2) != 0;
            cmd.fault_reset = (bits & 4) != 0;
            cmd.counter = c;
            can_frame f{};
            ASSERT_EQ(encode(cmd, f), EncodeStatus::kOk);
            EXPECT_EQ(f.can_id, kCommandId);
            EXPECT_EQ(f.len, 3);
            EXPECT_EQ(f.data[0], bits);
            EXPECT_EQ(f.data[1], c);
            EXPECT_EQ(round_trip(cmd), cmd);
        }
    }
    Command bad;
    bad.counter = 16;
    can_frame f{};
    EXPECT_EQ(encode(bad, f), EncodeStatus::kBadValue);
}

TEST(ThrowResultFrame, RoundTripEveryFieldRange) {
    for (std::uint8_t o = 0; o < kOutcomeCount; ++o) {
        const auto outcome = static_cast<Outcome>(o);
        const std::uint8_t lo = outcome == Outcome::kUnreachable ? 1 : 0;
        const std::uint8_t hi = outcome == Outcome::kUnreachable ? kMaxReason : 0;
        for (std::uint8_t reason = lo; reason <= hi; ++reason) {
            ThrowResult r;
            r.throw_id = static_cast<std::uint8_t>(o * 40 + reason);
            r.outcome = outcome;
            r.reason = reason;
            r.tunnel_index = 0x123456;
            r.time_margin_ms = -17;
            EXPECT_EQ(round_trip(r), r);
        }
    }
    for (std::uint32_t t : {0u, 1u, 0xFFu, 0x100u, 0xFFFFu, 0x10000u, 0xFFFFFEu, kNoTunnelIndex}) {
        ThrowResult r;
        r.outcome = Outcome::kIntercepted;
        r.tunnel_index = t;
        EXPECT_EQ(round_trip(r), r) << t;
    }
    for (int m : {-32768, -32767, -1, 0, 1, 250, 32767}) {
        ThrowResult r;
        r.outcome = Outcome::kTooLate;
        r.time_margin_ms = static_cast<std::int16_t>(m);
        EXPECT_EQ(round_trip(r), r) << m;
    }
    for (unsigned id = 0; id < 256; ++id) {
        ThrowResult r;
        r.throw_id = static_cast<std::uint8_t>(id);
        EXPECT_EQ(round_trip(r), r);
    }
    EXPECT_EQ(saturate_margin_ms(-100000), -32768);
    EXPECT_EQ(saturate_margin_ms(100000), 32767);
    EXPECT_EQ(saturate_margin_ms(-3), -3);
}

TEST(ThrowResultFrame, LayoutAndEncodeChecks) {
    ThrowResult r;
    r.throw_id = 9;
    r.outcome = Outcome::kUnreachable;
    r.reason = 5;
    r.tunnel_index = 0x0A0B0C;
    r.time_margin_ms = -2;  // 0xFFFE
    can_frame f{};
    ASSERT_EQ(encode(r, f), EncodeStatus::kOk);
    EXPECT_EQ(f.can_id, kThrowResultId);
    EXPECT_EQ(f.len, 8);
    const std::uint8_t expect[7] = {9, 0x52, 0x0C, 0x0B, 0x0A, 0xFE, 0xFF};
    EXPECT_EQ(std::memcmp(f.data, expect, 7), 0);
    ThrowResult bad = r;
    bad.reason = 0;  // unreachable needs a reason
    EXPECT_EQ(encode(bad, f), EncodeStatus::kBadValue);
    bad = r;
    bad.outcome = Outcome::kIntercepted;  // ... and only unreachable has one
    EXPECT_EQ(encode(bad, f), EncodeStatus::kBadValue);
    bad = r;
    bad.reason = kMaxReason + 1;
    EXPECT_EQ(encode(bad, f), EncodeStatus::kBadValue);
    bad = r;
    bad.tunnel_index = kNoTunnelIndex + 1;
    EXPECT_EQ(encode(bad, f), EncodeStatus::kBadValue);
    bad = r;
    bad.outcome = static_cast<Outcome>(kOutcomeCount);
    EXPECT_EQ(encode(bad, f), EncodeStatus::kBadValue);
}

// Re-seals a hand-edited frame so the check under test is not the checksum.
void reseal(can_frame& f) { f.data[f.len - 1] = frame_checksum(f.can_id & CAN_SFF_MASK, f.data, f.len - 1u); }

TEST(Malformed, WrongDlcBadChecksumWrongIdRejected) {
    can_frame good{};
    ASSERT_EQ(encode(sample_status(), good), EncodeStatus::kOk);
    Status out = sample_status();
    out.counter = 3;
    const Status untouched = out;

    for (std::uint8_t len = 0; len <= 8; ++len) {
        if (len == kStatusDlc) continue;
        can_frame f = good;
        f.len = len;
        EXPECT_EQ(decode(f, out), DecodeStatus::kWrongDlc) << int(len);
    }
    for (int byte = 0; byte < 8; ++byte) {
        for (int b = 0; b < 8; ++b) {
            can_frame f = good;
            f.data[byte] = static_cast<std::uint8_t>(f.data[byte] ^ (1u << b));
            EXPECT_EQ(decode(f, out), DecodeStatus::kBadChecksum) << "bit flip " << byte << "." << b;
        }
    }
    {
        can_frame f = good;
        f.can_id = kThrowResultId;
        EXPECT_EQ(decode(f, out), DecodeStatus::kWrongId);
        ThrowResult tr;
        EXPECT_EQ(decode(f, tr), DecodeStatus::kBadChecksum) << "id is part of the checksum";
        f.can_id = kStatusId | CAN_EFF_FLAG;
        EXPECT_EQ(decode(f, out), DecodeStatus::kNotStandardData);
        f.can_id = kStatusId | CAN_RTR_FLAG;
        EXPECT_EQ(decode(f, out), DecodeStatus::kNotStandardData);
        f.can_id = kStatusId | CAN_ERR_FLAG;
        EXPECT_EQ(decode(f, out), DecodeStatus::kNotStandardData);
        f.can_id = kStatusId | (1u << 11);  // id bits beyond 11 without the EFF flag
        EXPECT_EQ(decode(f, out), DecodeStatus::kWrongId);
        Command cmd;
        EXPECT_EQ(decode(good, cmd), DecodeStatus::kWrongId);
    }
    {
        can_frame f = good;
        f.data[0] = static_cast<std::uint8_t>((f.data[0] & 0xF0u) | kStateCount);
        reseal(f);
        EXPECT_EQ(decode(f, out), DecodeStatus::kBadValue);
        f = good;
        f.data[2] |= 0x08;  // fault bit 11
        reseal(f);
        EXPECT_EQ(decode(f, out), DecodeStatus::kReservedBitsSet);
        f = good;
        f.data[3] |= 0x10;
        reseal(f);
        EXPECT_EQ(decode(f, out), DecodeStatus::kReservedBitsSet);
    }
    EXPECT_EQ(out, untouched) << "a rejected frame leaves the output alone";

    can_frame c{};
    ASSERT_EQ(encode(Command{true, false, false, 5}, c), EncodeStatus::kOk);
    Command cmd;
    for (int len : {0, 1, 2, 4, 8}) {
        can_frame f = c;
        f.len = static_cast<std::uint8_t>(len);
        EXPECT_EQ(decode(f, cmd), DecodeStatus::kWrongDlc);
    }
    can_frame f = c;
    f.data[2] ^= 1;
    EXPECT_EQ(decode(f, cmd), DecodeStatus::kBadChecksum);
    f = c;
    f.data[0] |= 0x08;
    reseal(f);
    EXPECT_EQ(decode(f, cmd), DecodeStatus::kReservedBitsSet);
    f = c;
    f.data[1] |= 0x10;
    reseal(f);
    EXPECT_EQ(decode(f, cmd), DecodeStatus::kReservedBitsSet);

    can_frame t{};
    ThrowResult r;
    r.outcome = Outcome::kIntercepted;
    r.tunnel_index = 7;
    ASSERT_EQ(encode(r, t), EncodeStatus::kOk);
    f = t;
    f.len = 7;
    EXPECT_EQ(decode(f, r), DecodeStatus::kWrongDlc);
    f = t;
    f.data[5] ^= 0x80;
    EXPECT_EQ(decode(f, r), DecodeStatus::kBadChecksum);
    f = t;
    f.data[1] = 0x0F;  // outcome 15
    reseal(f);
    EXPECT_EQ(decode(f, r), DecodeStatus::kBadValue);
    f = t;
    f.data[1] = 0x30;  // intercepted with a reason
    reseal(f);
    EXPECT_EQ(decode(f, r), DecodeStatus::kBadValue);
    f = t;
    f.data[1] = 0x72;  // unreachable, reason 7
    reseal(f);
    EXPECT_EQ(decode(f, r), DecodeStatus::kBadValue);
    for (std::uint8_t s = 0; s <= static_cast<std::uint8_t>(DecodeStatus::kBadValue); ++s) {
        EXPECT_STRNE(decode_status_name(static_cast<DecodeStatus>(s)), "unknown");
    }
}

TEST(Counter, MonitorClassifiesSequences) {
    CounterMonitor m;
    EXPECT_EQ(m.observe(14), CounterCheck::kFirst);
    EXPECT_EQ(m.observe(15), CounterCheck::kOk);
    EXPECT_EQ(m.observe(0), CounterCheck::kOk) << "wraps at 16";
    EXPECT_EQ(m.observe(0), CounterCheck::kRepeated);
    EXPECT_EQ(m.observe(3), CounterCheck::kSkipped);
    EXPECT_EQ(m.lost(), 2);
    EXPECT_EQ(m.observe(4), CounterCheck::kOk);
    EXPECT_EQ(m.lost(), 0);
    m.reset();
    EXPECT_EQ(m.observe(9), CounterCheck::kFirst);
    CounterMonitor ids(256);  // ThrowId
    EXPECT_EQ(ids.observe(255), CounterCheck::kFirst);
    EXPECT_EQ(ids.observe(0), CounterCheck::kOk);
}

// Every frame and signal of the header is in board/parry.dbc with the same id, DLC and layout.
TEST(Dbc, AgreesWithHeader) {
    std::ifstream in(parry::testing::repo_file("board/parry.dbc"));
    ASSERT_TRUE(in.good());
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string dbc = ss.str();
    auto has = [&](const std::string& s) { return dbc.find(s) != std::string::npos; };
    EXPECT_TRUE(has("BO_ 16 PARRY_COMMAND: 3 CELL_PLC"));
    EXPECT_TRUE(has("BO_ 256 PARRY_STATUS: 8 PARRYD"));
    EXPECT_TRUE(has("BO_ 384 PARRY_THROW_RESULT: 8 PARRYD"));
    for (const char* sg : {" SG_ Enable : 0|1@1+",           " SG_ EStop : 1|1@1+",
                           " SG_ FaultReset : 2|1@1+",       " SG_ CommandCounter : 8|4@1+",
                           " SG_ CommandChecksum : 16|8@1+", " SG_ State : 0|4@1+",
                           " SG_ StatusCounter : 4|4@1+",    " SG_ FaultBits : 8|16@1+",
                           " SG_ Enabled : 24|1@1+",         " SG_ EgmRunning : 25|1@1+",
                           " SG_ CameraOk : 26|1@1+",        " SG_ TableOk : 27|1@1+",
                           " SG_ LoopMaxLatency : 32|16@1+", " SG_ ThrowsSeen : 48|8@1+",
                           " SG_ StatusChecksum : 56|8@1+",  " SG_ ThrowId : 0|8@1+",
                           " SG_ Outcome : 8|4@1+",          " SG_ Reason : 12|4@1+",
                           " SG_ TunnelIndex : 16|24@1+",    " SG_ TimeMargin : 40|16@1-",
                           " SG_ ThrowChecksum : 56|8@1+"}) {
        EXPECT_TRUE(has(sg)) << sg;
    }
    // Every SG_ has a comment.
    std::size_t signals = 0, comments = 0;
    for (std::size_t p = 0; (p = dbc.find("\n SG_ ", p)) != std::string::npos; ++p) ++signals;
    for (std::size_t p = 0; (p = dbc.find("CM_ SG_ ", p)) != std::string::npos; ++p) ++comments;
    EXPECT_EQ(signals, 21u);
    EXPECT_EQ(comments, signals);
}

// ---- the frame path over real sockets ----------------------------------------------------------

struct Pair {
    int fd[2] = {-1, -1};
    explicit Pair(int type) { EXPECT_EQ(::socketpair(AF_UNIX, type | SOCK_CLOEXEC, 0, fd), 0) << std::strerror(errno); }
    ~Pair() {
        for (int f : fd) {
            if (f >= 0) ::close(f);
        }
    }
};

void frames_across(int type) {
    Pair p(type);
    // parryd -> PLC: 20 heartbeats and a throw result; PLC -> parryd: commands.
    CounterMonitor seen;
    for (std::uint8_t i = 0; i < 20; ++i) {
        Status s = sample_status();
        s.counter = i % kCounterModulus;
        can_frame f{};
        ASSERT_EQ(encode(s, f), EncodeStatus::kOk);
        ASSERT_TRUE(send_frame(p.fd[0], f).ok());
        can_frame g{};
        const LinkResult r = receive_frame(p.fd[1], g, 1000);
        ASSERT_TRUE(r.ok()) << link_status_text(r.status);
        Status back;
        ASSERT_EQ(decode(g, back), DecodeStatus::kOk);
        EXPECT_EQ(back, s);
        EXPECT_EQ(seen.observe(back.counter), i == 0 ? CounterCheck::kFirst : CounterCheck::kOk);
    }
    ThrowResult tr;
    tr.throw_id = 3;
    tr.outcome = Outcome::kIntercepted;
    tr.tunnel_index = 4711;
    tr.time_margin_ms = 85;
    Command cmd{true, false, false, 11};
    can_frame a{}, b{};
    ASSERT_EQ(encode(tr, a), EncodeStatus::kOk);
    ASSERT_EQ(encode(cmd, b), EncodeStatus::kOk);
    ASSERT_TRUE(send_frame(p.fd[0], a).ok());
    ASSERT_TRUE(send_frame(p.fd[1], b).ok());
    can_frame g{};
    ASSERT_TRUE(receive_frame(p.fd[1], g, 1000).ok());
    ThrowResult tr_back;
    ASSERT_EQ(decode(g, tr_back), DecodeStatus::kOk);
    EXPECT_EQ(tr_back, tr);
    ASSERT_TRUE(receive_frame(p.fd[0], g, 1000).ok());
    Command cmd_back;
    ASSERT_EQ(decode(g, cmd_back), DecodeStatus::kOk);
    EXPECT_EQ(cmd_back, cmd);

    // Queue order is kept: several frames written before any read come out in order.
    for (std::uint8_t i = 0; i < 5; ++i) {
        Command c{false, i == 4, false, i};
        ASSERT_EQ(encode(c, a), EncodeStatus::kOk);
        ASSERT_TRUE(send_frame(p.fd[1], a).ok());
    }
    for (std::uint8_t i = 0; i < 5; ++i) {
        ASSERT_TRUE(receive_frame(p.fd[0], g, 1000).ok());
        ASSERT_EQ(decode(g, cmd_back), DecodeStatus::kOk);
        EXPECT_EQ(cmd_back.counter, i);
        EXPECT_EQ(cmd_back.estop, i == 4);
    }

    // Nothing queued: a zero timeout returns at once.
    EXPECT_EQ(receive_frame(p.fd[0], g, 0).status, LinkStatus::kTimeout);
    EXPECT_EQ(receive_frame(p.fd[0], g, 5).status, LinkStatus::kTimeout);

    // A datagram that is not one can_frame is refused, not truncated into one.
    const unsigned char shorty[8] = {};
    ASSERT_EQ(::write(p.fd[1], shorty, sizeof shorty), 8);
    EXPECT_EQ(receive_frame(p.fd[0], g, 1000).status, LinkStatus::kBadSize);
    canfd_frame fd_frame{};
    ASSERT_EQ(::write(p.fd[1], &fd_frame, sizeof fd_frame), static_cast<ssize_t>(CANFD_MTU));
    EXPECT_EQ(receive_frame(p.fd[0], g, 1000).status, LinkStatus::kFdFrame);
    unsigned char big[CANFD_MTU + 10] = {};
    ASSERT_EQ(::write(p.fd[1], big, sizeof big), static_cast<ssize_t>(sizeof big));
    EXPECT_EQ(receive_frame(p.fd[0], g, 1000).status, LinkStatus::kBadSize);
    // ... and the next good frame still gets through.
    ASSERT_EQ(encode(cmd, a), EncodeStatus::kOk);
    ASSERT_TRUE(send_frame(p.fd[1], a).ok());
    ASSERT_TRUE(receive_frame(p.fd[0], g, 1000).ok());
    ASSERT_EQ(decode(g, cmd_back), DecodeStatus::kOk);

    // A corrupted frame travels fine but fails decoding.
    a.data[0] ^= 0x01;
    ASSERT_TRUE(send_frame(p.fd[1], a).ok());
    ASSERT_TRUE(receive_frame(p.fd[0], g, 1000).ok());
    EXPECT_EQ(decode(g, cmd_back), DecodeStatus::kBadChecksum);

    // Writing to a closed fd is an I/O error with errno, not a crash.
    const LinkResult w = send_frame(-1, a);
    EXPECT_EQ(w.status, LinkStatus::kIoError);
    EXPECT_EQ(w.error, EBADF);
}

TEST(FramePath, SeqpacketSocketPair) { frames_across(SOCK_SEQPACKET); }
TEST(FramePath, DatagramSocketPair) { frames_across(SOCK_DGRAM); }

TEST(FramePath, SeqpacketPeerCloseIsReported) {
    Pair p(SOCK_SEQPACKET);
    ::close(p.fd[1]);
    p.fd[1] = -1;
    can_frame g{};
    EXPECT_EQ(receive_frame(p.fd[0], g, 1000).status, LinkStatus::kClosed);
}

TEST(CanSocket, OpenReportsMissingKernelSupportClearly) {
    EXPECT_EQ(open_can_raw("").result.status, LinkStatus::kBadName);
    EXPECT_EQ(open_can_raw(nullptr).result.status, LinkStatus::kBadName);
    EXPECT_EQ(open_can_raw("a-name-much-longer-than-ifnamsiz").result.status, LinkStatus::kBadName);

    // Probe the kernel the same way open_can_raw does.
    const int probe = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
    const int probe_errno = errno;
    if (probe >= 0) ::close(probe);

    const OpenResult r = open_can_raw("can0");
    if (probe < 0 && probe_errno == EAFNOSUPPORT) {
        EXPECT_EQ(r.fd, -1);
        EXPECT_EQ(r.result.status, LinkStatus::kNoCanSupport);
        EXPECT_EQ(r.result.error, EAFNOSUPPORT);
        EXPECT_NE(std::string(link_status_text(r.result.status)).find("no CAN support in this kernel"),
                  std::string::npos);
        std::printf("open_can_raw(\"can0\"): %s\n", link_status_text(r.result.status));
    } else if (probe >= 0) {
        // A kernel with CAN (the target box): a name that surely does not exist is reported as such.
        if (r.fd >= 0) ::close(r.fd);
        const OpenResult none = open_can_raw("nocan9");
        EXPECT_EQ(none.result.status, LinkStatus::kNoSuchInterface);
    } else {
        EXPECT_EQ(r.result.status, LinkStatus::kSocketError);
        EXPECT_EQ(r.result.error, probe_errno);
    }
}

}  // namespace
