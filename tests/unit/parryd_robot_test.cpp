// Two things in one binary (tests/ builds binaries only from tests/unit/*_test.cpp):
//   * gtest cases for parryd's shared pieces (timing statistics, the ctl protocol layout);
//   * a hidden mode, `parryd_robot --robot ...`, the EGM test robot PROCESS that
//     tests/integration/parryd_intercept.sh runs against a real parryd:
//
//   build/tests/parryd_robot --robot --port P --home Q1,...,Q6 --schedule run:N,silence:MS,...
//                            --out REPLIES.txt [--source-port P] [--latency LATENCY.txt]
//
//     sends one EgmRobot every 4 ms (motors on, MCI running, RAPID running) whose feedback
//     joints are the previous reply's planned joints (a robot that follows perfectly; home
//     before the first reply), takes the replies, and writes one line per reply:
//       reply ROBOT_SEQNO SENSOR_SEQNO J1 ... J6      (planned joints, degrees)
//     At the end it prints `sent N replies R missing M unmatched U latency-us ...`: replies
//     matched in time, messages without a reply in their window, replies that came too late
//     (the peer is not a real controller: on a loaded VM it, or parryd, may be descheduled).
//     --source-port binds that port (a cell's [egm] robot_port); --latency writes one line per
//     matched reply: `MS_SINCE_START LATENCY_US`. Exits 0 if any reply came. The reply file carries parryd's reply
//     seqnos, from which the caller checks exactly one reply per message independently of timing.
#include <gtest/gtest.h>
#include <time.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <numbers>
#include <string>
#include <vector>

#include "../support/egm_test_robot.hpp"
#include "../support/schedule.hpp"
#include "daemon/shared.hpp"
#include "parry/ctl_protocol.hpp"

namespace {

int robot_main(int argc, char** argv) {
    int port = 0;
    double home[6] = {};
    std::string schedule = "run:250";
    const char* out_path = nullptr;
    const char* latency_path = nullptr;
    int source_port = 0;
    for (int i = 2; i < argc; ++i) {
        const bool v = i + 1 < argc;
        if (std::strcmp(argv[i], "--port") == 0 && v) {
            port = std::atoi(argv[++i]);
        } else if (std::strcmp(argv[i], "--home") == 0 && v) {
            const char* p = argv[++i];
            for (double& h : home) {
                char* end = nullptr;
                h = std::strtod(p, &end);
                p = *end == ',' ? end + 1 : end;
            }
        } else if (std::strcmp(argv[i], "--schedule") == 0 && v) {
            schedule = argv[++i];
        } else if (std::strcmp(argv[i], "--out") == 0 && v) {
            out_path = argv[++i];
        } else if (std::strcmp(argv[i], "--latency") == 0 && v) {
            latency_path = argv[++i];
        } else if (std::strcmp(argv[i], "--source-port") == 0 && v) {
            source_port = std::atoi(argv[++i]);
        } else {
            std::fprintf(stderr, "parryd_robot: bad argument %s\n", argv[i]);
            return 2;
        }
    }
    if (port <= 0 || out_path == nullptr) {
        std::fprintf(stderr, "parryd_robot: --port and --out are required\n");
        return 2;
    }
    FILE* out = std::fopen(out_path, "w");
    if (out == nullptr) return 2;
    FILE* latency_out = latency_path != nullptr ? std::fopen(latency_path, "w") : nullptr;
    if (latency_path != nullptr && latency_out == nullptr) return 2;
    std::size_t latency_written = 0;
    const auto started = std::chrono::steady_clock::now();
    parry::test::EgmTestRobot robot("127.0.0.1", static_cast<std::uint16_t>(source_port));
    if (!robot.ok()) {
        std::fprintf(stderr, "parryd_robot: %s\n", robot.error().c_str());
        return 2;
    }
    robot.set_target("127.0.0.1", static_cast<std::uint16_t>(port));
    parry::test::TestRobotMessage message;
    for (int j = 0; j < 6; ++j) message.joints_deg[j] = home[j] * 180.0 / std::numbers::pi;

    timespec next{};
    ::clock_gettime(CLOCK_MONOTONIC, &next);
    auto advance = [&](long ns) {
        next.tv_nsec += ns;
        while (next.tv_nsec >= 1000000000L) {
            next.tv_nsec -= 1000000000L;
            ++next.tv_sec;
        }
    };
    std::size_t written = 0;
    for (const auto& [kind, value] : parry::test::parse_schedule(schedule)) {
        if (kind == "silence") {
            advance(value * 1000000L);
            ::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
            continue;
        }
        for (long c = 0; c < value; ++c) {
            robot.send_message(message);
            advance(4000000L);
            // Like the controller: the reply may come until just before the next send. This
            // process is not a real controller: when it woke up late, it still gives the reply
            // 3 ms (a late peer must not count parryd's timely reply as missing).
            timespec now{};
            ::clock_gettime(CLOCK_MONOTONIC, &now);
            const long left_ms = ((next.tv_sec - now.tv_sec) * 1000000000L + (next.tv_nsec - now.tv_nsec)) / 1000000L;
            robot.receive_replies(left_ms > 3 ? static_cast<int>(left_ms) : 3, 1);
            robot.finish();
            const auto& replies = robot.replies();
            for (; written < replies.size(); ++written) {
                const parry::test::TestSensorReply& r = replies[written];
                std::fprintf(out, "reply %u %u", robot.matched_seqnos()[written], r.seqno);
                for (double q : r.planned_joints) std::fprintf(out, " %.6f", q);
                std::fprintf(out, "\n");
                if (r.planned_joints.size() == 6) {
                    for (int j = 0; j < 6; ++j) message.joints_deg[j] = r.planned_joints[j];
                }
            }
            if (latency_out != nullptr) {
                const auto& latency = robot.stats().latency_ns;
                const auto ms =
                    std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - started)
                        .count();
                for (; latency_written < latency.size(); ++latency_written) {
                    std::fprintf(latency_out, "%lld %.1f\n", static_cast<long long>(ms),
                                 static_cast<double>(latency[latency_written]) / 1e3);
                }
            }
            ::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
        }
    }
    if (latency_out != nullptr) std::fclose(latency_out);
    robot.receive_replies(20, 0);
    robot.finish();
    std::fclose(out);
    const auto& s = robot.stats();
    const parry::test::LatencySummary l = parry::test::summarize_latency(s.latency_ns);
    std::printf("sent %llu replies %llu missing %llu unmatched %llu latency-us median %.1f p99 %.1f max %.1f\n",
                static_cast<unsigned long long>(s.sent), static_cast<unsigned long long>(s.replies),
                static_cast<unsigned long long>(s.missing), static_cast<unsigned long long>(s.unmatched),
                static_cast<double>(l.median) / 1e3, static_cast<double>(l.p99) / 1e3,
                static_cast<double>(l.max) / 1e3);
    // Timing only: a reply that came after the window counts as `missing` for its message and
    // `unmatched` itself. Whether each message got exactly one reply is decided from parryd's
    // own reply seqnos in the reply file (timing-independent), by the caller.
    return s.replies + s.unmatched >= 1 ? 0 : 1;
}

}  // namespace

TEST(TimingStat, SummarizesMinMedianMaxAndHistogram) {
    parry::daemon::TimingStat stat("x");
    for (std::uint64_t ns : {1000ull, 1100ull, 1200ull, 5000ull, 1000000ull}) stat.record(ns);
    parry::ctl::TimingSummary s;
    stat.summarize(s);
    EXPECT_STREQ(s.name, "x");
    EXPECT_EQ(s.count, 5u);
    EXPECT_EQ(s.min_ns, 1000u);
    EXPECT_EQ(s.max_ns, 1000000u);
    // The median (3rd of 5) is the 1st of the 2 samples in bin 10, [1024, 2048): interpolated
    // linearly inside the bin, 1024 + 1024 * (2.5 - 1) / 2.
    EXPECT_EQ(s.median_ns, 1792u);
    EXPECT_EQ(s.bins[9], 1u);  // 1000
    EXPECT_EQ(s.bins[10], 2u);
    EXPECT_EQ(s.bins[12], 1u);  // 5000
    EXPECT_EQ(s.bins[19], 1u);  // 1e6
}

TEST(TimingStat, EmptyIsZero) {
    parry::daemon::TimingStat stat("empty");
    parry::ctl::TimingSummary s;
    stat.summarize(s);
    EXPECT_EQ(s.count, 0u);
    EXPECT_EQ(s.min_ns, 0u);
    EXPECT_EQ(s.median_ns, 0u);
}

TEST(CtlProtocol, OneDatagramEachWay) {
    EXPECT_EQ(sizeof(parry::ctl::Request), 16u);
    EXPECT_LT(sizeof(parry::ctl::Response), 8192u);
    parry::ctl::Request r;
    EXPECT_EQ(r.magic, parry::ctl::kMagic);
    EXPECT_STREQ(parry::ctl::result_name(parry::ctl::Result::kClearRefused), "clear-refused");
}

int main(int argc, char** argv) {
    if (argc > 1 && std::strcmp(argv[1], "--robot") == 0) return robot_main(argc, argv);
    testing::InitGoogleTest(&argc, argv);
    return RUN_ALL_TESTS();
}
