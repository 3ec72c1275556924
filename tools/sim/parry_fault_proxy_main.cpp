// parry-fault-proxy: EGM fault injection between the robot and parryd, and a foreign-address
// flood.
//
//   parry-fault-proxy proxy --listen PORT --parryd PORT --cell CELL.toml --report FILE
//                           [--faults F1,F2,...] [--seed N] [--source-port PORT] [--grace N]
//       The robot sends to 127.0.0.1:--listen; the proxy forwards to parryd on 127.0.0.1:--parryd
//       (from --source-port) and passes parryd's replies back, checking every one against the
//       cell's joint limits (tools/sim/setpoint_invariants.hpp). The fault list is driven by
//       signals: SIGUSR1 starts the next fault, SIGHUP ends it (and the test's motion ban),
//       SIGUSR2 declares motion not permitted (e.g. the test saw an e-stop); SIGTERM ends the run.
//       Each end of a fault, and the run's end, appends one line to the report:
//         segment NAME from-robot N forwarded N dropped N ... replies N checked N violations N
//                 [first: WHAT]
//   parry-fault-proxy hammer --target PORT --from ADDRESS --seconds S
//       Sends valid EgmRobot datagrams to 127.0.0.1:PORT from ADDRESS:any as fast as loopback
//       takes them, then prints `hammer sent N in S s (R per s)`.
#include <arpa/inet.h>
#include <csignal>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "parry/cell_config_toml.hpp"
#include "parry/command_line.hpp"
#include "sim/egm_fault_proxy.hpp"
#include "sim/egm_robot_codec.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0, g_next = 0, g_clear = 0, g_forbid = 0;

void on_signal(int signal) {
    if (signal == SIGUSR1)
        g_next = g_next + 1;
    else if (signal == SIGHUP)
        g_clear = 1;
    else if (signal == SIGUSR2)
        g_forbid = 1;
    else
        g_stop = 1;
}

const char* arg(int argc, char** argv, const char* name, const char* fallback) {
    for (int i = 2; i + 1 < argc; ++i) {
        if (std::strcmp(argv[i], name) == 0) return argv[i + 1];
    }
    return fallback;
}

void report_segment(FILE* out, const std::string& name, const parry::sim::ProxyCounts& c,
                    const parry::sim::ProxyCounts& base, const parry::sim::InvariantCounts& v,
                    const parry::sim::InvariantCounts& vbase, const std::string& first) {
    const auto d = [](std::uint64_t a, std::uint64_t b) { return static_cast<unsigned long long>(a - b); };
    std::fprintf(out,
                 "segment %s from-robot %llu forwarded %llu dropped %llu delayed %llu duplicated %llu reordered %llu "
                 "truncated %llu corrupted %llu rewritten %llu foreign-sent %llu replies %llu checked %llu "
                 "violations %llu not-finite %llu outside-limits %llu too-fast %llu too-hard %llu "
                 "moved-forbidden %llu holds %llu%s%s\n",
                 name.c_str(), d(c.from_robot, base.from_robot), d(c.forwarded, base.forwarded),
                 d(c.dropped, base.dropped), d(c.delayed, base.delayed), d(c.duplicated, base.duplicated),
                 d(c.reordered, base.reordered), d(c.truncated, base.truncated), d(c.corrupted, base.corrupted),
                 d(c.rewritten, base.rewritten), d(c.foreign_sent, base.foreign_sent), d(c.replies, base.replies),
                 d(v.checked, vbase.checked), d(v.violations(), vbase.violations()), d(v.not_finite, vbase.not_finite),
                 d(v.outside_limits, vbase.outside_limits), d(v.too_fast, vbase.too_fast),
                 d(v.too_hard, vbase.too_hard), d(v.moved_forbidden, vbase.moved_forbidden), d(v.holds, vbase.holds),
                 first.empty() ? "" : " first: ", first.c_str());
    std::fflush(out);
}

int proxy_main(int argc, char** argv) {
    parry::sim::ProxyConfig config;
    config.listen_port = static_cast<std::uint16_t>(std::atoi(arg(argc, argv, "--listen", "0")));
    config.parryd_port = static_cast<std::uint16_t>(std::atoi(arg(argc, argv, "--parryd", "0")));
    config.source_port = static_cast<std::uint16_t>(std::atoi(arg(argc, argv, "--source-port", "0")));
    config.seed = std::strtoull(arg(argc, argv, "--seed", "1"), nullptr, 10);
    config.grace = std::atoi(arg(argc, argv, "--grace", "3"));
    const char* cell_path = arg(argc, argv, "--cell", nullptr);
    const char* report_path = arg(argc, argv, "--report", nullptr);
    if (config.listen_port == 0 || config.parryd_port == 0 || cell_path == nullptr || report_path == nullptr ||
        config.grace < 0) {
        std::fprintf(stderr, "parry-fault-proxy proxy: --listen, --parryd, --cell and --report are required\n");
        return 2;
    }
    static parry::CellConfig cell;
    parry::ErrorText error_text;
    if (parry::load_cell_config(cell_path, cell, error_text) != parry::ConfigStatus::kOk) {
        std::fprintf(stderr, "parry-fault-proxy: %s\n", error_text.c_str());
        return 2;
    }
    config.limits = cell.robot.limits;
    const std::string list = arg(argc, argv, "--faults", "");
    for (std::size_t pos = 0; pos < list.size();) {
        std::size_t comma = list.find(',', pos);
        if (comma == std::string::npos) comma = list.size();
        parry::sim::FaultSpec spec;
        std::string error;
        if (!parry::sim::parse_fault(list.substr(pos, comma - pos), spec, error)) {
            std::fprintf(stderr, "parry-fault-proxy: --faults: %s\n", error.c_str());
            return 2;
        }
        config.faults.push_back(spec);
        pos = comma + 1;
    }
    FILE* report = std::fopen(report_path, "w");
    if (report == nullptr) {
        std::fprintf(stderr, "parry-fault-proxy: cannot write %s: %s\n", report_path, std::strerror(errno));
        return 2;
    }
    parry::sim::EgmFaultProxy proxy(config);
    std::string error;
    if (!proxy.open(error)) {
        std::fprintf(stderr, "parry-fault-proxy: %s\n", error.c_str());
        return 2;
    }
    for (const int s : {SIGUSR1, SIGUSR2, SIGHUP, SIGTERM, SIGINT}) std::signal(s, on_signal);
    std::printf("proxy listening on %u, parryd on %u\n", config.listen_port, config.parryd_port);
    std::fflush(stdout);
    parry::sim::ProxyCounts base = proxy.counts();
    parry::sim::InvariantCounts vbase = proxy.invariants().counts();
    std::string reported_first;
    std::string segment = "clean";
    const auto close_segment = [&] {
        const std::string& first = proxy.invariants().first_violation();
        report_segment(report, segment, proxy.counts(), base, proxy.invariants().counts(), vbase,
                       first != reported_first ? first : std::string());
        reported_first = first;
        base = proxy.counts();
        vbase = proxy.invariants().counts();
    };
    sig_atomic_t seen_next = 0;
    while (g_stop == 0) {
        proxy.poll_once(5);
        if (g_clear != 0) {
            g_clear = 0;
            close_segment();
            proxy.clear_fault();
            proxy.set_forbidden(false);
            segment = "clean";
        }
        if (g_forbid != 0) {
            g_forbid = 0;
            proxy.set_forbidden(true);
        }
        while (seen_next != g_next) {
            ++seen_next;
            close_segment();
            if (proxy.next_fault()) segment = proxy.fault_name();
        }
    }
    close_segment();
    std::fclose(report);
    return 0;
}

int hammer_main(int argc, char** argv) {
    const int port = std::atoi(arg(argc, argv, "--target", "0"));
    const char* from = arg(argc, argv, "--from", "127.0.0.2");
    const double seconds = std::atof(arg(argc, argv, "--seconds", "1"));
    const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_in local{};
    local.sin_family = AF_INET;
    if (port <= 0 || ::inet_pton(AF_INET, from, &local.sin_addr) != 1 ||
        ::bind(fd, reinterpret_cast<const sockaddr*>(&local), sizeof local) != 0) {
        std::fprintf(stderr, "parry-fault-proxy hammer: need --target PORT and a local --from address (%s)\n", from);
        return 2;
    }
    sockaddr_in target{};
    target.sin_family = AF_INET;
    target.sin_port = htons(static_cast<std::uint16_t>(port));
    ::inet_pton(AF_INET, "127.0.0.1", &target.sin_addr);
    parry::EgmRobot robot;
    robot.has_header = true;
    robot.header.has_seqno = true;
    robot.has_feedback = true;
    robot.feedback.has_joints = true;
    robot.feedback.joints.count = 6;
    robot.has_motor_state = true;
    robot.motor_state = parry::EgmMotorState::kOn;
    const auto start = std::chrono::steady_clock::now();
    const auto end = start + std::chrono::duration<double>(seconds);
    unsigned long long sent = 0;
    while (std::chrono::steady_clock::now() < end) {
        for (int i = 0; i < 64; ++i) {
            robot.header.seqno = static_cast<std::uint32_t>(sent + 2);
            const std::vector<unsigned char> bytes = parry::sim::encode_egm_robot(robot);
            if (::sendto(fd, bytes.data(), bytes.size(), 0, reinterpret_cast<const sockaddr*>(&target), sizeof target) >
                0) {
                ++sent;
            }
        }
    }
    const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("hammer sent %llu in %.2f s (%.0f per s)\n", sent, took, static_cast<double>(sent) / took);
    ::close(fd);
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    parry::LongOptions long_options(argc, argv);
    if (!long_options.apply(argc, argv, "parry-fault-proxy")) return 2;
    if (argc >= 2 && std::strcmp(argv[1], "proxy") == 0) return proxy_main(argc, argv);
    if (argc >= 2 && std::strcmp(argv[1], "hammer") == 0) return hammer_main(argc, argv);
    std::fprintf(stderr, "usage: parry-fault-proxy proxy|hammer ... (see tools/sim/parry_fault_proxy_main.cpp)\n");
    return 2;
}
