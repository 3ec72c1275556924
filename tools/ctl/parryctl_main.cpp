// parryctl: talks to a running parryd over its local Unix datagram socket
// (include/parry/ctl_protocol.hpp).
//
//   parryctl [--socket PATH] [--timeout MS] status|stats|clear-fault
//   parryctl [--socket PATH] [--timeout MS] pose [IMAGE]
//                            the flange's pose from parryd's newest EGM feedback, one line of a
//                            hand-eye poses file (tools/calib/flange_pose.hpp): IMAGE (default
//                            "pose") X Y Z mm QW QX QY QZ; the joints and the feedback's age on stderr
//   parryctl records DIR     checks parryd's flight records (tools/ctl/flight_records.hpp): one
//                            line per record (complete / partial / corrupt) and a summary
//
// Exit status: 0 ok, 1 parryd answered with an error (clear-fault refused, ...) or a record is
// corrupt, 2 usage, 3 no answer (parryd not running, wrong socket).
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include <string>
#include <vector>

#include "calib/flange_pose.hpp"
#include "ctl/counter_names.hpp"
#include "ctl/flight_records.hpp"
#include "parry/command_line.hpp"
#include "parry/ctl_protocol.hpp"
#include "parry/kinematics.hpp"

namespace {

// The flange pose by forward kinematics of the measured joints; refused when parryd has none or
// they are older than kMaxFeedbackAge (the EGM session stopped: the pose may be stale).
constexpr double kMaxFeedbackAge = 0.5;  // s; EGM sends every 4 ms
int print_pose(const parry::ctl::Response& r, const char* image) {
    if (r.has_feedback == 0) {
        std::fprintf(stderr,
                     "parryctl: parryd has had no EGM feedback yet (is the controller's EGM session running?)\n");
        return 1;
    }
    if (!(r.feedback_age_s <= kMaxFeedbackAge)) {
        std::fprintf(stderr,
                     "parryctl: the newest EGM feedback is %.1f s old (more than %.1f s): the EGM session has "
                     "stopped, the pose may not be the robot's\n",
                     r.feedback_age_s, kMaxFeedbackAge);
        return 1;
    }
    parry::JointVector q;
    for (int j = 0; j < 6; ++j) q[j] = r.feedback_joints[j];
    std::fprintf(stderr, "parryctl: joints [deg] %.3f %.3f %.3f %.3f %.3f %.3f, feedback %.0f ms old\n",
                 q[0] * 180.0 / 3.14159265358979323846, q[1] * 180.0 / 3.14159265358979323846,
                 q[2] * 180.0 / 3.14159265358979323846, q[3] * 180.0 / 3.14159265358979323846,
                 q[4] * 180.0 / 3.14159265358979323846, q[5] * 180.0 / 3.14159265358979323846, r.feedback_age_s * 1e3);
    std::fputs(parry::calib::format_flange_pose(image, parry::forward_tool0(parry::irb1600_6_12_geometry(), q)).c_str(),
               stdout);
    return 0;
}

int usage(const char* problem) {
    std::fprintf(stderr,
                 "parryctl: %s\nusage: parryctl [--socket PATH] [--timeout MS] status|stats|clear-fault|pose [IMAGE]\n",
                 problem);
    return 2;
}

// One `name value` line per counter of a module's table (ctl/counter_names.hpp).
template <typename Counters, std::size_t N>
void print_counters(const Counters& counters, const parry::ctl::CounterName<Counters> (&names)[N]) {
    for (const parry::ctl::CounterName<Counters>& n : names)
        std::printf("%s %llu\n", n.name, static_cast<unsigned long long>(counters.*n.field));
}

void print_status(const parry::ctl::Response& r) {
    std::printf("state %s", r.state);
    if (r.fault_cause[0] != '\0') std::printf(" (fault: %s)", r.fault_cause);
    std::printf("\nstream %s\nuptime %.3f s\n", r.stream_phase, r.uptime_s);
    auto line = [](const char* name, std::uint64_t v) {
        std::printf("%s %llu\n", name, static_cast<unsigned long long>(v));
    };
    line("allocations-after-init", r.allocations_after_init);
    line("table-valid", r.table_valid);
    line("table-checks", r.table_checks);
    line("can-open", r.can_open);
    print_counters(r.control, parry::ctl::kControlCounterNames);
    print_counters(r.egm, parry::ctl::kEgmCounterNames);
    print_counters(r.can, parry::ctl::kCanCounterNames);
    print_counters(r.perception, parry::ctl::kPerceptionCounterNames);
    print_counters(r.aims, parry::ctl::kAimCounterNames);
    print_counters(r.recorder, parry::ctl::kRecorderCounterNames);
    print_counters(r.record_intake, parry::ctl::kRecordIntakeCounterNames);
    const int live = r.live_track_count < parry::ctl::kMaxLiveTracks ? r.live_track_count : parry::ctl::kMaxLiveTracks;
    line("tracks-live", static_cast<std::uint64_t>(live > 0 ? live : 0));
    for (int i = 0; i < live; ++i) {
        const parry::ctl::TrackStatus& t = r.live_tracks[i];
        std::printf("track %u %s frames %d inner-in ", t.id, t.confirmed != 0 ? "confirmed" : "tentative", t.frames);
        if (std::isfinite(t.inner_in_s)) {
            std::printf("%.3f s", t.inner_in_s);
        } else {
            std::printf("-");
        }
        std::printf("%s\n", t.aimed != 0 ? " aimed" : "");
    }
}

void print_stats(const parry::ctl::Response& r) {
    std::printf("%-22s %10s %12s %12s %12s\n", "stage", "count", "min us", "median us", "max us");
    for (int i = 0; i < r.timing_count && i < parry::ctl::kMaxTimings; ++i) {
        const parry::ctl::TimingSummary& t = r.timings[i];
        std::printf("%-22s %10llu %12.1f %12.1f %12.1f\n", t.name, static_cast<unsigned long long>(t.count),
                    static_cast<double>(t.min_ns) / 1e3, static_cast<double>(t.median_ns) / 1e3,
                    static_cast<double>(t.max_ns) / 1e3);
    }
    std::printf("histograms (log2 ns bins: [2^i, 2^(i+1)) ns: count)\n");
    for (int i = 0; i < r.timing_count && i < parry::ctl::kMaxTimings; ++i) {
        const parry::ctl::TimingSummary& t = r.timings[i];
        std::printf("%s:", t.name);
        for (int b = 0; b < parry::ctl::kHistogramBins; ++b) {
            if (t.bins[b] != 0) std::printf(" %d:%llu", b, static_cast<unsigned long long>(t.bins[b]));
        }
        std::printf("\n");
    }
}

int records_main(const char* dir) {
    std::vector<parry::ctl::RecordCheck> records;
    std::string error;
    if (!parry::ctl::check_flight_records(dir, records, error)) {
        std::fprintf(stderr, "parryctl records: %s\n", error.c_str());
        return 2;
    }
    int counts[3] = {};
    for (const parry::ctl::RecordCheck& r : records) {
        ++counts[static_cast<int>(r.state)];
        std::printf("%s %s lines %llu setpoints %llu outcome %s%s%s\n", r.name.c_str(),
                    parry::ctl::record_state_name(r.state), static_cast<unsigned long long>(r.lines),
                    static_cast<unsigned long long>(r.setpoints), r.outcome.empty() ? "-" : r.outcome.c_str(),
                    r.why.empty() ? "" : ": ", r.why.c_str());
    }
    std::printf("records %zu complete %d partial %d corrupt %d\n", records.size(), counts[0], counts[1], counts[2]);
    return counts[2] == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
    parry::LongOptions long_options(argc, argv);
    if (!long_options.apply(argc, argv, "parryctl")) return 2;
    if (argc == 3 && std::strcmp(argv[1], "records") == 0) return records_main(argv[2]);
    const char* socket_path = parry::ctl::kDefaultCtlSocket;
    const char* command = nullptr;
    const char* image = nullptr;  // pose: the line's label
    int timeout_ms = 2000;
    for (int i = 1; i < argc; ++i) {
        if (std::strcmp(argv[i], "--socket") == 0 && i + 1 < argc) {
            socket_path = argv[++i];
        } else if (std::strcmp(argv[i], "--timeout") == 0 && i + 1 < argc) {
            timeout_ms = std::atoi(argv[++i]);
        } else if (command == nullptr && argv[i][0] != '-') {
            command = argv[i];
        } else if (command != nullptr && std::strcmp(command, "pose") == 0 && image == nullptr && argv[i][0] != '-') {
            image = argv[i];
        } else {
            return usage("unknown or incomplete argument");
        }
    }
    if (command == nullptr) return usage("a command is required");
    parry::ctl::Request request;
    if (std::strcmp(command, "status") == 0 || std::strcmp(command, "pose") == 0)
        request.command = parry::ctl::Command::kStatus;
    else if (std::strcmp(command, "stats") == 0)
        request.command = parry::ctl::Command::kStats;
    else if (std::strcmp(command, "clear-fault") == 0)
        request.command = parry::ctl::Command::kClearFault;
    else
        return usage("unknown command");

    const int fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd < 0) {
        std::fprintf(stderr, "parryctl: socket: %s\n", std::strerror(errno));
        return 3;
    }
    // Autobind an abstract address so parryd can answer.
    sockaddr_un self{};
    self.sun_family = AF_UNIX;
    if (::bind(fd, reinterpret_cast<const sockaddr*>(&self), sizeof(sa_family_t)) != 0) {
        std::fprintf(stderr, "parryctl: bind: %s\n", std::strerror(errno));
        return 3;
    }
    sockaddr_un server{};
    server.sun_family = AF_UNIX;
    if (std::strlen(socket_path) >= sizeof server.sun_path) return usage("socket path too long");
    std::snprintf(server.sun_path, sizeof server.sun_path, "%s", socket_path);
    if (::sendto(fd, &request, sizeof request, 0, reinterpret_cast<const sockaddr*>(&server), sizeof server) !=
        static_cast<ssize_t>(sizeof request)) {
        std::fprintf(stderr, "parryctl: %s: %s (is parryd running?)\n", socket_path, std::strerror(errno));
        return 3;
    }
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) <= 0) {
        std::fprintf(stderr, "parryctl: no answer from %s within %d ms\n", socket_path, timeout_ms);
        return 3;
    }
    static parry::ctl::Response response;
    const ssize_t got = ::recv(fd, &response, sizeof response, 0);
    ::close(fd);
    if (got != static_cast<ssize_t>(sizeof response) || response.magic != parry::ctl::kMagic ||
        response.version != parry::ctl::kVersion) {
        std::fprintf(stderr, "parryctl: malformed answer (parryd of another version?)\n");
        return 3;
    }
    if (std::strcmp(command, "pose") == 0) return print_pose(response, image != nullptr ? image : "pose");
    if (request.command == parry::ctl::Command::kStats)
        print_stats(response);
    else
        print_status(response);
    if (request.command == parry::ctl::Command::kClearFault) {
        std::printf("clear-fault %s", parry::ctl::result_name(response.result));
        if (response.clear_blocker[0] != '\0') std::printf(" (still: %s)", response.clear_blocker);
        std::printf("\n");
        return response.result == parry::ctl::Result::kOk || response.result == parry::ctl::Result::kNotInFault ? 0 : 1;
    }
    return response.result == parry::ctl::Result::kOk ? 0 : 1;
}
