// EGM round trip on loopback: the test robot (tests/support/egm_test_robot.hpp) sends an
// EgmRobot every 4 ms like an IRC5; parryd's EgmLink runs an echo loop in its own thread
// (wait_newest -> an EgmSensor with 6 joints -> reply). Reports the receive -> reply latency as
// the robot sees it (min / median / p99 / max) and the replies that never came.
//
//   build/bench/egm_latency                       # PARRY_EGM_CYCLES cycles, default 100000 (400 s)
//   PARRY_EGM_CYCLES=5000 build/bench/egm_latency
//
// A custom main, not a Google Benchmark: the cycle is paced by the robot, not by the bench.
// --benchmark_* flags (make bench passes --benchmark_min_time) are accepted and ignored.
// Issue target: median <= 50 us on the development VM.
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <thread>

#include "../support/egm_test_robot.hpp"
#include "egm/egm_link.hpp"

namespace {

constexpr long kDefaultCycles = 100000;
constexpr double kTargetMedianUs = 50.0;

long cycles_from_env() {
    const char* text = std::getenv("PARRY_EGM_CYCLES");
    if (text == nullptr || text[0] == '\0') return kDefaultCycles;
    char* end = nullptr;
    const long value = std::strtol(text, &end, 10);
    if (end == text || *end != '\0' || value <= 0) {
        std::fprintf(stderr, "egm_latency: PARRY_EGM_CYCLES=%s is not a positive integer\n", text);
        std::exit(2);
    }
    return value;
}

double us(std::int64_t ns) { return static_cast<double>(ns) / 1000.0; }

}  // namespace

int main(int argc, char** argv) {
    for (int i = 1; i < argc; ++i) {
        if (std::strncmp(argv[i], "--benchmark_", 12) == 0) continue;
        std::fprintf(stderr, "egm_latency: unknown argument %s (set PARRY_EGM_CYCLES for the cycle count)\n", argv[i]);
        return 2;
    }
    const long cycles = cycles_from_env();

    parry::EgmConfig config;
    std::snprintf(config.listen_address, sizeof config.listen_address, "%s", "127.0.0.1");
    std::snprintf(config.robot_address, sizeof config.robot_address, "%s", "127.0.0.1");
    config.port = 0;
    parry::EgmLink link;
    if (const parry::EgmLinkError e = link.init(config); e != parry::EgmLinkError::kOk) {
        std::fprintf(stderr, "egm_latency: EgmLink::init: %s (%s)\n", parry::egm_link_error_name(e),
                     std::strerror(link.last_errno()));
        return 1;
    }
    parry::test::EgmTestRobot robot("127.0.0.1");
    if (!robot.ok()) {
        std::fprintf(stderr, "egm_latency: test robot: %s\n", robot.error().c_str());
        return 1;
    }
    robot.set_target("127.0.0.1", link.local_port());

    std::atomic<bool> stop{false};
    std::atomic<std::uint64_t> wait_errors{0};
    std::atomic<std::uint64_t> reply_errors{0};
    std::thread echo([&] {
        parry::EgmRobot in;
        parry::EgmSensor out;
        out.has_header = true;
        out.header.has_seqno = true;
        out.header.has_tm = true;
        out.header.has_mtype = true;
        out.header.mtype = parry::EgmMessageType::kCorrection;
        out.has_planned = true;
        out.planned.has_joints = true;
        std::uint32_t seqno = 0;
        while (!stop.load(std::memory_order_relaxed)) {
            const parry::EgmWaitStatus status = link.wait_newest(50, in);
            if (status == parry::EgmWaitStatus::kError) {
                wait_errors.fetch_add(1, std::memory_order_relaxed);
                continue;
            }
            if (status != parry::EgmWaitStatus::kMessage) continue;
            out.header.seqno = ++seqno;
            out.header.tm = in.header.tm;
            out.planned.joints.count = 0;
            for (int j = 0; j < 6; ++j) {
                const double value =
                    j < static_cast<int>(in.feedback.joints.count) ? in.feedback.joints.values[j] : 0.0;
                (void)out.planned.joints.push(value + 0.01);
            }
            if (link.reply(out) != parry::EgmLinkError::kOk) reply_errors.fetch_add(1, std::memory_order_relaxed);
        }
    });

    std::printf("egm_latency: %ld cycles of 4 ms on loopback (%.0f s)...\n", cycles,
                static_cast<double>(cycles) * 0.004);
    std::fflush(stdout);
    robot.run(std::chrono::milliseconds(4), static_cast<std::uint64_t>(cycles));
    robot.finish();
    stop = true;
    echo.join();

    const auto& stats = robot.stats();
    const parry::test::LatencySummary s = parry::test::summarize_latency(stats.latency_ns);
    const parry::ctl::EgmCounters& c = link.counters();
    std::printf("receive->reply latency at the robot (us): min %.1f  median %.1f  p99 %.1f  max %.1f  (n = %zu)\n",
                us(s.min), us(s.median), us(s.p99), us(s.max), s.count);
    std::printf("robot: sent %llu, replies %llu, missing %llu, unmatched %llu\n",
                static_cast<unsigned long long>(stats.sent), static_cast<unsigned long long>(stats.replies),
                static_cast<unsigned long long>(stats.missing), static_cast<unsigned long long>(stats.unmatched));
    std::printf(
        "link: received %llu, replied %llu, stale %llu, foreign %llu, truncated %llu, malformed %llu, "
        "send errors %llu, wait errors %llu, reply errors %llu\n",
        static_cast<unsigned long long>(c.received), static_cast<unsigned long long>(c.replied),
        static_cast<unsigned long long>(c.stale_drained), static_cast<unsigned long long>(c.dropped_foreign),
        static_cast<unsigned long long>(c.dropped_truncated), static_cast<unsigned long long>(c.dropped_malformed),
        static_cast<unsigned long long>(c.send_errors), static_cast<unsigned long long>(wait_errors.load()),
        static_cast<unsigned long long>(reply_errors.load()));
    std::printf("target median <= %.0f us: %s\n", kTargetMedianUs,
                s.count > 0 && us(s.median) <= kTargetMedianUs ? "met" : "NOT met");
    return stats.replies > 0 ? 0 : 1;
}
