// Two things in one binary (tests/ builds binaries only from tests/unit/*_test.cpp):
//   * gtest cases for parryd's CAN module over the unix: test bus (an AF_UNIX SOCK_SEQPACKET
//     socket carrying struct can_frame: the module's reads and writes are those of a real bus,
//     only the opening differs);
//   * a hidden mode, `parryd_can --peer ...`, the safety-PLC PROCESS that
//     tests/integration/parryd_watchdogs.sh runs against a real parryd:
//
//   build/tests/parryd_can --peer --bus PATH --schedule STEP,... --out FRAMES.txt
//
//     listens on PATH, takes parryd's connection, then plays the schedule, one PARRY_COMMAND
//     every 20 ms: enable:MS (Enable), estop:MS (EStop), disable:MS (Enable clear), reset:MS
//     (Enable + FaultReset), silence:MS (nothing sent), enable-until-usr1:MS (Enable until the
//     test sends SIGUSR1, at most MS: the next step, e.g. an EStop, starts at once). Every frame parryd sends is
//     written to FRAMES.txt: `status STATE FAULTS COUNTER ENABLED` or `result ID OUTCOME REASON MARGIN_MS`
//     (`bad ...` for a frame that fails its checks). Exits 0 once the schedule is done.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "../support/schedule.hpp"
#include "control/state_machine.hpp"
#include "daemon/can_module.hpp"
#include "parry/can_frames.hpp"
#include "parry/can_link.hpp"

namespace {

using parry::daemon::CanModule;
using parry::daemon::CounterBoard;
using parry::daemon::Handoffs;
using parry::daemon::ThrowResultRing;

double now_s() { return parry::daemon::monotonic_now(); }

// The listening end of a test bus.
class TestBus {
public:
    explicit TestBus(const std::string& path) : path_(path) {
        ::unlink(path.c_str());
        listen_fd_ = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
        sockaddr_un address{};
        address.sun_family = AF_UNIX;
        std::snprintf(address.sun_path, sizeof address.sun_path, "%s", path.c_str());
        ok_ = listen_fd_ >= 0 && ::bind(listen_fd_, reinterpret_cast<const sockaddr*>(&address), sizeof address) == 0 &&
              ::listen(listen_fd_, 1) == 0;
    }
    ~TestBus() {
        if (fd_ >= 0) ::close(fd_);
        if (listen_fd_ >= 0) ::close(listen_fd_);
        ::unlink(path_.c_str());
    }
    [[nodiscard]] bool ok() const { return ok_; }
    bool accept_peer() {
        fd_ = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
        return fd_ >= 0;
    }
    void send(const parry::can::Command& c) {
        can_frame f{};
        ASSERT_EQ(parry::can::encode(c, f), parry::can::EncodeStatus::kOk);
        send_raw(f);
    }
    void send_raw(const can_frame& f) { ASSERT_TRUE(parry::can::send_frame(fd_, f).ok()); }
    // Every frame that arrives within `ms`.
    std::vector<can_frame> collect(int ms) {
        std::vector<can_frame> frames;
        const double end = now_s() + ms * 1e-3;
        for (;;) {
            const double left = end - now_s();
            if (left <= 0.0) break;
            can_frame f{};
            if (parry::can::receive_frame(fd_, f, static_cast<int>(left * 1e3) + 1).ok()) frames.push_back(f);
        }
        return frames;
    }
    void hang_up() {
        ::close(fd_);
        fd_ = -1;
    }
    [[nodiscard]] int fd() const { return fd_; }

private:
    std::string path_;
    int listen_fd_ = -1;
    int fd_ = -1;
    bool ok_ = false;
};

std::string bus_path(const char* name) {
    return (std::filesystem::temp_directory_path() /
            (std::string("parry-can-") + name + "-" + std::to_string(::getpid())))
        .string();
}

// A module connected to a bus, run for `ms` on this thread.
parry::CanConfig test_bus_config(const char* name) {
    parry::CanConfig config;
    std::snprintf(config.interface, sizeof config.interface, "unix:%s", bus_path(name).c_str());
    return config;
}

struct Rig {
    explicit Rig(const char* name) : config(test_bus_config(name)), bus(bus_path(name)) {}
    void open() {
        ASSERT_TRUE(bus.ok());
        char why[200] = "";
        ASSERT_TRUE(module.open(why, sizeof why).ok()) << why;
        ASSERT_TRUE(bus.accept_peer());
    }
    void run_for(int ms) {
        const double end = now_s() + ms * 1e-3;
        while (now_s() < end) module.Run();
    }
    std::vector<std::string> log_lines() {
        std::vector<std::string> lines;
        parry::daemon::LogRecord r;
        while (module.log().try_pop(r)) lines.emplace_back(r.text);
        return lines;
    }
    parry::CanConfig config;
    TestBus bus;
    Handoffs shared;
    ThrowResultRing results;
    CounterBoard<parry::ctl::ControlCounters> control;
    CounterBoard<parry::ctl::EgmCounters> egm;
    CanModule module{config, shared, results, control, egm};
};

bool contains(const std::vector<std::string>& lines, const char* text) {
    for (const auto& l : lines) {
        if (l.find(text) != std::string::npos) return true;
    }
    return false;
}

TEST(CanModule, HeartbeatAtOneHundredHertzWithStateAndRollingCounter) {
    Rig rig("heartbeat");
    rig.open();
    rig.shared.state.store(static_cast<std::uint8_t>(parry::control::State::kFault));
    rig.shared.fault_cause.store(static_cast<std::uint8_t>(parry::control::Cause::kEgmWatchdog));
    rig.run_for(205);
    const auto frames = rig.bus.collect(20);
    // 10 ms period: 20 or 21 frames in 205 ms (the first goes out at once).
    ASSERT_GE(frames.size(), 19u);
    ASSERT_LE(frames.size(), 22u);
    parry::can::CounterMonitor counter;
    for (const can_frame& f : frames) {
        parry::can::Status s;
        ASSERT_EQ(parry::can::decode(f, s), parry::can::DecodeStatus::kOk);
        EXPECT_EQ(s.state, parry::can::State::kFault);
        EXPECT_EQ(s.faults, parry::can::fault::kEgmTimeout);
        EXPECT_FALSE(s.enabled);
        const auto check = counter.observe(s.counter);
        EXPECT_TRUE(check == parry::can::CounterCheck::kFirst || check == parry::can::CounterCheck::kOk);
    }
}

TEST(CanModule, CommandsPublishEnableEstopAndFaultResetEdges) {
    Rig rig("command");
    rig.open();
    EXPECT_TRUE(rig.shared.can.open.load());
    EXPECT_LT(rig.shared.can.command_time.load(), 0.0);  // nothing yet

    rig.bus.send({.enable = true, .estop = false, .fault_reset = false, .counter = 0});
    rig.run_for(15);
    EXPECT_TRUE(rig.shared.can.enable.load());
    EXPECT_FALSE(rig.shared.can.estop.load());
    const double first = rig.shared.can.command_time.load();
    EXPECT_GT(first, 0.0);

    // A repeated counter (a stuck sender) is counted and does not refresh the command.
    rig.bus.send({.enable = true, .estop = false, .fault_reset = false, .counter = 0});
    rig.run_for(15);
    EXPECT_EQ(rig.module.counters().read().repeated, 1u);
    EXPECT_EQ(rig.shared.can.command_time.load(), first);

    // A corrupted frame is refused and logged.
    can_frame bad{};
    ASSERT_EQ(parry::can::encode(parry::can::Command{.enable = true, .counter = 1}, bad),
              parry::can::EncodeStatus::kOk);
    bad.data[2] ^= 0x5A;
    rig.bus.send_raw(bad);
    rig.run_for(15);
    EXPECT_EQ(rig.module.counters().read().invalid, 1u);
    EXPECT_TRUE(contains(rig.log_lines(), "PARRY_COMMAND refused: bad checksum"));

    // FaultReset: one clear request per 0 -> 1 edge, however long it is held.
    const std::uint32_t before = rig.shared.clear_request.load();
    rig.bus.send({.enable = true, .estop = false, .fault_reset = true, .counter = 1});
    rig.bus.send({.enable = true, .estop = false, .fault_reset = true, .counter = 2});
    rig.run_for(15);
    EXPECT_EQ(rig.shared.clear_request.load(), before + 1);
    EXPECT_TRUE(contains(rig.log_lines(), "FaultReset"));

    // EStop, with a lost frame in between (counter 3 skipped).
    rig.bus.send({.enable = true, .estop = true, .fault_reset = false, .counter = 4});
    rig.run_for(15);
    EXPECT_TRUE(rig.shared.can.estop.load());
    EXPECT_EQ(rig.module.counters().read().lost, 1u);
    EXPECT_TRUE(contains(rig.log_lines(), "PLC asserts EStop"));
}

TEST(CanModule, ThrowResultsGoOutAsTheyAreQueued) {
    Rig rig("result");
    rig.open();
    parry::can::ThrowResult r;
    r.throw_id = 7;
    r.outcome = parry::can::Outcome::kUnreachable;
    r.reason = 4;
    r.tunnel_index = 1234;
    r.time_margin_ms = -42;
    ASSERT_TRUE(rig.results.try_push(r));
    rig.run_for(15);
    bool seen = false;
    for (const can_frame& f : rig.bus.collect(20)) {
        if ((f.can_id & CAN_SFF_MASK) != parry::can::kThrowResultId) continue;
        parry::can::ThrowResult got;
        ASSERT_EQ(parry::can::decode(f, got), parry::can::DecodeStatus::kOk);
        EXPECT_EQ(got, r);
        seen = true;
    }
    EXPECT_TRUE(seen);
}

TEST(CanModule, APeerThatHangsUpIsALostBusNotACrash) {
    Rig rig("hangup");
    rig.open();
    rig.bus.send({.enable = true, .counter = 0});
    rig.run_for(15);
    rig.bus.hang_up();
    rig.run_for(30);
    EXPECT_TRUE(contains(rig.log_lines(), "no more PLC commands"));
    EXPECT_GT(rig.module.counters().read().send_errors, 0u);  // the heartbeat has nowhere to go
}

TEST(CanModule, OpeningFailuresNameTheInterfaceAndTheReason) {
    Handoffs shared;
    ThrowResultRing results;
    CounterBoard<parry::ctl::ControlCounters> control;
    CounterBoard<parry::ctl::EgmCounters> egm;
    parry::CanConfig config;
    std::snprintf(config.interface, sizeof config.interface, "parry-none9");
    CanModule module(config, shared, results, control, egm);
    char why[200] = "";
    const parry::can::LinkResult r = module.open(why, sizeof why);
    EXPECT_FALSE(r.ok());
    // This machine's kernel has no CAN; a kernel with CAN has no such interface.
    EXPECT_TRUE(r.status == parry::can::LinkStatus::kNoCanSupport ||
                r.status == parry::can::LinkStatus::kNoSuchInterface);
    EXPECT_NE(std::string(why).find("parry-none9"), std::string::npos) << why;
    EXPECT_FALSE(shared.can.open.load());

    std::snprintf(config.interface, sizeof config.interface, "unix:/nonexistent/parry-bus");
    CanModule test_bus(config, shared, results, control, egm);
    EXPECT_EQ(test_bus.open(why, sizeof why).status, parry::can::LinkStatus::kConnectError);
    EXPECT_NE(std::string(why).find("cannot connect"), std::string::npos) << why;
}

TEST(CanModule, StatusStateFollowsTheStateMachine) {
    using parry::control::Cause;
    using parry::control::State;
    using parry::daemon::can_state;
    auto s = [](State st) { return static_cast<std::uint8_t>(st); };
    auto c = [](Cause ca) { return static_cast<std::uint8_t>(ca); };
    EXPECT_EQ(can_state(s(State::kBoot), 0, true), parry::can::State::kBoot);
    EXPECT_EQ(can_state(s(State::kIdle), 0, false), parry::can::State::kIdle);
    EXPECT_EQ(can_state(s(State::kIdle), 0, true), parry::can::State::kReady);
    EXPECT_EQ(can_state(s(State::kExecuting), 0, true), parry::can::State::kIntercepting);
    EXPECT_EQ(can_state(s(State::kReturning), 0, true), parry::can::State::kReturning);
    EXPECT_EQ(can_state(s(State::kFault), c(Cause::kEstop), false), parry::can::State::kEStop);
    EXPECT_EQ(can_state(s(State::kFault), c(Cause::kCycleOverrun), true), parry::can::State::kFault);
    EXPECT_EQ(parry::daemon::can_fault_bits(c(Cause::kCycleOverrun)), parry::can::fault::kCycleOverrun);
    EXPECT_EQ(parry::daemon::can_fault_bits(c(Cause::kTableInvalid)), parry::can::fault::kTableInvalid);
}

// ---- the PLC peer process -----------------------------------------------------------------------

volatile std::sig_atomic_t g_usr1 = 0;
void on_usr1(int) { g_usr1 = 1; }

int peer_main(int argc, char** argv) {
    const char* bus_path_arg = nullptr;
    const char* out_path = nullptr;
    std::string schedule = "enable:1000";
    for (int i = 2; i < argc; ++i) {
        const bool v = i + 1 < argc;
        if (std::strcmp(argv[i], "--bus") == 0 && v)
            bus_path_arg = argv[++i];
        else if (std::strcmp(argv[i], "--out") == 0 && v)
            out_path = argv[++i];
        else if (std::strcmp(argv[i], "--schedule") == 0 && v)
            schedule = argv[++i];
        else {
            std::fprintf(stderr, "parryd_can: bad argument %s\n", argv[i]);
            return 2;
        }
    }
    if (bus_path_arg == nullptr || out_path == nullptr) {
        std::fprintf(stderr, "parryd_can: --bus and --out are required\n");
        return 2;
    }
    TestBus bus(bus_path_arg);
    if (!bus.ok()) {
        std::fprintf(stderr, "parryd_can: cannot listen on %s: %s\n", bus_path_arg, std::strerror(errno));
        return 1;
    }
    std::FILE* out = std::fopen(out_path, "w");
    if (out == nullptr) return 1;
    std::printf("listening\n");
    std::fflush(stdout);
    if (!bus.accept_peer()) return 1;

    auto record = [&](const can_frame& f) {
        const canid_t id = f.can_id & CAN_SFF_MASK;
        if (id == parry::can::kStatusId) {
            parry::can::Status s;
            if (parry::can::decode(f, s) != parry::can::DecodeStatus::kOk)
                std::fprintf(out, "bad status\n");
            else
                std::fprintf(out, "status %s %u %u %d\n", parry::can::state_name(s.state), s.faults, s.counter,
                             s.enabled ? 1 : 0);
        } else if (id == parry::can::kThrowResultId) {
            parry::can::ThrowResult r;
            if (parry::can::decode(f, r) != parry::can::DecodeStatus::kOk)
                std::fprintf(out, "bad result\n");
            else
                std::fprintf(out, "result %u %u %u %d\n", r.throw_id, static_cast<unsigned>(r.outcome), r.reason,
                             r.time_margin_ms);
        } else {
            std::fprintf(out, "bad id 0x%x\n", id);
        }
    };
    std::uint8_t counter = 0;
    std::signal(SIGUSR1, on_usr1);
    for (const auto& [kind, value] : parry::test::parse_schedule(schedule)) {
        const bool until_usr1 = kind == "enable-until-usr1";
        if (kind != "enable" && kind != "estop" && kind != "disable" && kind != "reset" && kind != "silence" &&
            !until_usr1) {
            std::fprintf(stderr, "parryd_can: bad schedule step %s\n", kind.c_str());
            return 2;
        }
        const double end = now_s() + static_cast<double>(value) * 1e-3;
        while (now_s() < end && !(until_usr1 && g_usr1 != 0)) {
            if (kind != "silence") {
                parry::can::Command c;
                c.enable = kind == "enable" || kind == "reset" || until_usr1;
                c.estop = kind == "estop";
                c.fault_reset = kind == "reset";
                c.counter = counter;
                counter = static_cast<std::uint8_t>((counter + 1) % parry::can::kCounterModulus);
                can_frame f{};
                if (parry::can::encode(c, f) == parry::can::EncodeStatus::kOk)
                    (void)parry::can::send_frame(bus.fd(), f);
            }
            const double period_end = now_s() + parry::can::kCommandPeriodMs * 1e-3;
            for (;;) {
                const double left = period_end - now_s();
                if (left <= 0.0 || (until_usr1 && g_usr1 != 0)) break;
                can_frame f{};
                if (parry::can::receive_frame(bus.fd(), f, static_cast<int>(left * 1e3) + 1).ok()) record(f);
            }
        }
    }
    std::fclose(out);
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc > 1 && std::strcmp(argv[1], "--peer") == 0) return peer_main(argc, argv);
    testing::InitGoogleTest(&argc, argv);
    return RUN_ALL_TESTS();
}
