#include "bench/e2e_bench.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "bench/e2e_report.hpp"
#include "report/chart.hpp"
#include "sim/volley.hpp"

namespace parry::bench {
namespace {

struct Options {
    int throws = 20;
    std::string protocol = "hardware";
    std::string seed = "1";
    std::string perception = "camera";
    bool position_only = false, kinematic = false, lockstep = false, any_launch = false, keep_faults = false;
    bool from = false;  // only the report, of the run already in `report`
    std::string oracle_age = "0.0829";
    std::string intercept_mode;  // empty: the cell's [perception] mode
    std::string report, cell = "board/sim/cell.toml", table, build;
    sim::VolleyConfig volley;
};

double wall_now() {
    timespec t{};
    ::clock_gettime(CLOCK_MONOTONIC, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// Starts `argv` with stdout/stderr to the given files ("" keeps ours). The pid, or -1.
pid_t spawn(const std::vector<std::string>& argv, const std::string& out, const std::string& err) {
    const pid_t pid = ::fork();
    if (pid != 0) return pid;
    auto redirect = [](const std::string& path, int fd) {
        if (path.empty()) return;
        const int f = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (f >= 0) {
            ::dup2(f, fd);
            ::close(f);
        }
    };
    redirect(out, 1);
    redirect(err, 2);
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    ::execv(args[0], args.data());
    std::fprintf(stderr, "parry-bench e2e: cannot run %s: %s\n", args[0], std::strerror(errno));
    ::_exit(127);
}

int wait_exit(pid_t pid) {
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

// Runs a command to completion, its stdout into `out` (appended). Its exit code.
int run_to(const std::vector<std::string>& argv, const std::string& out) {
    const pid_t pid = spawn(argv, out, "/dev/null");
    return pid < 0 ? 127 : wait_exit(pid);
}

std::string slurp(const std::string& path) {
    std::ifstream in(path);
    std::ostringstream text;
    if (in) text << in.rdbuf();
    return text.str();
}

// parryd's start on CLOCK_MONOTONIC: now minus its uptime (parryctl status), read between two
// clock readings. NaN while parryd does not answer.
// The uptime is read somewhere inside the window of a parryctl process start, which on a
// loaded host lasts tens of ms, and every event of the report is placed with this offset: the
// reading from the narrowest of several windows is taken.
double parryd_start(const std::string& parryctl, const std::string& socket, const std::string& scratch) {
    double start = std::nan(""), narrowest = 1e9;
    for (int attempt = 0; attempt < 8; ++attempt) {
        const double before = wall_now();
        if (run_to({parryctl, "--socket", socket, "status"}, scratch) != 0) return std::nan("");
        const double window = wall_now() - before;
        const std::string text = slurp(scratch);
        const std::size_t at = text.find("uptime ");
        if (at == std::string::npos) return std::nan("");
        if (window < narrowest) {
            narrowest = window;
            start = before + 0.5 * window - std::atof(text.c_str() + at + 7);
        }
    }
    return start;
}

int parse(int argc, char** argv, Options& o) {
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        const bool has_value = i + 1 < argc;
        if (a == "--position-only") {
            o.position_only = true;
        } else if (a == "--kinematic") {
            o.kinematic = true;
        } else if (a == "--lockstep") {
            o.lockstep = true;
        } else if (has_value && a == "--from") {
            o.from = true;
            o.report = argv[++i];
        } else if (a == "--keep-faults") {
            o.keep_faults = true;
        } else if (a == "--any-launch") {
            o.any_launch = true;
        } else if (has_value && sim::is_volley_option(a)) {
            if (const std::string why = sim::read_volley_option(a, argv[++i], o.volley); !why.empty()) {
                std::fprintf(stderr, "parry-bench e2e: %s\n", why.c_str());
                return 2;
            }
        } else if (has_value && a == "--throws") {
            char* end = nullptr;
            const long n = std::strtol(argv[++i], &end, 10);
            if (*end != '\0' || n < 1 || n > 100000) {
                std::fprintf(stderr, "parry-bench e2e: --throws '%s': want a whole number >= 1\n", argv[i]);
                return 2;
            }
            o.throws = static_cast<int>(n);
        } else if (has_value &&
                   (a == "--protocol" || a == "--seed" || a == "--perception" || a == "--report" || a == "--cell" ||
                    a == "--table" || a == "--build" || a == "--oracle-age" || a == "--intercept-mode")) {
            std::string& v = a == "--protocol"         ? o.protocol
                             : a == "--intercept-mode" ? o.intercept_mode
                             : a == "--seed"           ? o.seed
                             : a == "--perception"     ? o.perception
                             : a == "--report"         ? o.report
                             : a == "--cell"           ? o.cell
                             : a == "--table"          ? o.table
                             : a == "--build"          ? o.build
                                                       : o.oracle_age;
            v = argv[++i];
        } else {
            std::fprintf(stderr, "parry-bench e2e: unknown or incomplete argument '%s'\nusage: parry-bench %s\n",
                         a.c_str(), kE2eBenchUsage);
            return 2;
        }
    }
    if (const std::string why = sim::volley_config_error(o.volley, false); !why.empty()) {
        std::fprintf(stderr, "parry-bench e2e: %s\n", why.c_str());
        return 2;
    }
    if (o.protocol != "sim" && o.protocol != "hardware") {
        std::fprintf(stderr, "parry-bench e2e: --protocol '%s': want sim or hardware\n", o.protocol.c_str());
        return 2;
    }
    if (o.perception != "camera" && o.perception != "oracle") {
        std::fprintf(stderr, "parry-bench e2e: --perception '%s': want camera or oracle\n", o.perception.c_str());
        return 2;
    }
    if (!o.intercept_mode.empty() && o.intercept_mode != "commit-once" && o.intercept_mode != "continuous") {
        std::fprintf(stderr, "parry-bench e2e: --intercept-mode '%s': want commit-once or continuous\n",
                     o.intercept_mode.c_str());
        return 2;
    }
    if (o.intercept_mode == "continuous" && o.perception != "camera") {
        std::fprintf(stderr,
                     "parry-bench e2e: --intercept-mode continuous runs on the camera path: add --perception camera\n");
        return 2;
    }
    if (o.lockstep && o.perception == "camera") {
        std::fprintf(stderr,
                     "parry-bench e2e: --lockstep runs on the oracle (the camera renders in real time): "
                     "add --perception oracle\n");
        return 2;
    }
    if (o.build.empty()) {
        std::error_code ec;
        o.build = std::filesystem::read_symlink("/proc/self/exe", ec).parent_path().string();
        if (ec) o.build = "build";
    }
    if (o.table.empty()) o.table = o.build + "/tables/sim.parry";
    if (o.report.empty()) o.report = o.build + "/e2e";
    return 0;
}

// The report of a finished run in o.report (its e2e-run.txt says how to join the logs).
int report_run(const Options& o) {
    std::ifstream run(o.report + "/e2e-run.txt");
    double start = std::nan(""), lag = 0.0;
    int sim_time = 0, faults_cleared = 0;
    std::string key, title;
    while (run >> key) {
        if (key == "parryd_start") run >> start;
        if (key == "sim_time") run >> sim_time;
        if (key == "control_lag") run >> lag;
        if (key == "faults_cleared") run >> faults_cleared;
        if (key == "title") std::getline(run >> std::ws, title);
    }
    if (!std::isfinite(start)) {
        std::fprintf(stderr, "parry-bench e2e: %s/e2e-run.txt: missing or without parryd_start\n", o.report.c_str());
        return 1;
    }
    E2eReport report;
    report.title = title;
    report.faults_cleared = faults_cleared;
    std::string error;
    if (!read_e2e_report(o.report, start, sim_time != 0, lag, report, error)) {
        std::fprintf(stderr, "parry-bench e2e: %s\n", error.c_str());
        return 1;
    }
    // The ceilings need the cell and its table; without them the report goes on without ceilings.
    CellSetup cell;
    TableView table;
    ErrorText table_error;
    if (!load_cell_setup(o.cell, cell, error)) {
        std::fprintf(stderr, "parry-bench e2e: no ceilings: %s\n", error.c_str());
    } else {
        const bool have_table = table.open(o.table.c_str(), cell.cell_hash, table_error) == LoadStatus::kOk;
        if (!have_table)
            std::fprintf(stderr, "parry-bench e2e: no table ceiling: %s: %s\n", o.table.c_str(), table_error.c_str());
        add_ideal_intercepts(report, cell, have_table ? &table : nullptr,
                             o.perception == "oracle" ? std::atof(o.oracle_age.c_str()) : std::nan(""));
    }
    if (!write_e2e_report(o.report, report, error)) {
        std::fprintf(stderr, "parry-bench e2e: %s\n", error.c_str());
        return 1;
    }
    for (const E2eThrow& t : report.throws) std::printf("%s\n", e2e_throw_line(t).c_str());
    std::printf("%s", e2e_summary(report).c_str());
    std::printf("parry-sim: %s", slurp(o.report + "/summary.txt").c_str());
    if (faults_cleared > 0) {
        std::printf("e2e: parryd FAULTed and was cleared (parryctl clear-fault) %d times: see the fate parryd-fault\n",
                    faults_cleared);
    }
    write_e2e_charts(o.report, report);
    // The picture: the first blocked throw at its first shield touch (else the cell at home).
    std::vector<std::string> render = {o.build + "/parry-sim", "render", "--cell", o.cell, "--out",
                                       o.report + "/scene.png"};
    for (const E2eThrow& t : report.throws) {
        if (t.fate != E2eFate::kBlocked) continue;
        char joints[200], ball[100];
        std::snprintf(joints, sizeof joints, "%.6f,%.6f,%.6f,%.6f,%.6f,%.6f", t.decided_q[0], t.decided_q[1],
                      t.decided_q[2], t.decided_q[3], t.decided_q[4], t.decided_q[5]);
        std::snprintf(ball, sizeof ball, "%.6f,%.6f,%.6f", t.decided_ball[0], t.decided_ball[1], t.decided_ball[2]);
        render.insert(render.end(), {"--joints", joints, "--ball", ball});
        std::printf("e2e: picture of blocked throw %d at its first shield touch\n", t.index);
        break;
    }
    if (run_to(render, "/dev/null") == 0) std::printf("e2e: picture %s/scene.png\n", o.report.c_str());
    std::printf("e2e: report in %s/ (e2e.txt, e2e.csv, throws.csv, sim.txt, parryd.log, records/)\n", o.report.c_str());
    return 0;
}

}  // namespace

int run_e2e_bench(int argc, char** argv) {
    Options o;
    if (const int code = parse(argc, argv, o); code != 0) return code;
    if (o.from) return report_run(o);
    for (const std::string* path : {&o.cell, &o.table}) {
        if (!std::filesystem::exists(*path)) {
            std::fprintf(stderr, "parry-bench e2e: %s: no such file\n", path->c_str());
            return 1;
        }
    }
    std::error_code ec;
    std::filesystem::remove_all(o.report, ec);
    std::filesystem::create_directories(o.report + "/records", ec);
    if (ec) {
        std::fprintf(stderr, "parry-bench e2e: --report %s: %s\n", o.report.c_str(), ec.message().c_str());
        return 1;
    }
    char scratch_template[] = "/tmp/parry-e2e.XXXXXX";
    if (::mkdtemp(scratch_template) == nullptr) {
        std::fprintf(stderr, "parry-bench e2e: mkdtemp: %s\n", std::strerror(errno));
        return 1;
    }
    const std::string work = scratch_template;
    const std::string fifo = work + "/obs", socket = work + "/ctl.sock";
    const std::string clock = "/parry-clock-" + std::to_string(::getpid());
    const bool oracle = o.perception == "oracle";
    if (oracle && ::mkfifo(fifo.c_str(), 0600) != 0) {
        std::fprintf(stderr, "parry-bench e2e: mkfifo %s: %s\n", fifo.c_str(), std::strerror(errno));
        return 1;
    }
    const std::string parryctl = o.build + "/parryctl";
    std::vector<std::string> parryd = {o.build + "/parryd",   "--cell",   o.cell, "--table", o.table, "--record",
                                       o.report + "/records", "--socket", socket, "--dev"};
    if (oracle) parryd.insert(parryd.end(), {"--observations", fifo});
    if (!o.intercept_mode.empty()) parryd.insert(parryd.end(), {"--intercept-mode", o.intercept_mode});
    if (o.lockstep) parryd.insert(parryd.end(), {"--sim-clock", clock});
    const pid_t parryd_pid = spawn(parryd, o.report + "/parryd.out", o.report + "/parryd.log");
    int code = 0;
    auto stop_parryd = [&] {
        ::kill(parryd_pid, SIGTERM);
        return wait_exit(parryd_pid);
    };
    double start = o.lockstep ? 0.0 : std::nan("");  // lock-step: parryd starts at simulated time 0
    if (!o.lockstep) {
        for (int attempt = 0; attempt < 200 && !std::isfinite(start); ++attempt) {
            ::usleep(50000);
            int status = 0;
            if (::waitpid(parryd_pid, &status, WNOHANG) == parryd_pid) break;
            start = parryd_start(parryctl, socket, work + "/status.txt");
        }
        if (!std::isfinite(start)) {
            std::fprintf(stderr, "parry-bench e2e: parryd did not start:\n%s", slurp(o.report + "/parryd.log").c_str());
            stop_parryd();
            return 1;
        }
    }
    const double lag = 0.016;  // s, parry-sim run's default control lag
    std::vector<std::string> sim = {
        o.build + "/parry-sim", "run",      "--cell", o.cell, "--throws", std::to_string(o.throws),
        "--protocol",           o.protocol, "--seed", o.seed, "--report", o.report};
    if (oracle) {
        sim.insert(sim.end(), {"--oracle-fifo", fifo, "--oracle-age", o.oracle_age});
    } else {
        sim.push_back("--camera");
        if (!o.any_launch) sim.push_back("--in-view");
    }
    std::string volleys;  // the title's words for them
    if (o.volley.requested) {
        char text[120];
        std::snprintf(text, sizeof text, "%g", o.volley.interval);
        sim.insert(sim.end(), {"--volley", std::to_string(o.volley.size), "--interval", text});
        volleys = " volleys of " + std::to_string(o.volley.size) + " balls " + text + " s apart";
        if (o.volley.jitter > 0.0) {
            std::snprintf(text, sizeof text, "%g", o.volley.jitter);
            sim.insert(sim.end(), {"--interval-jitter", text});
            volleys += std::string(" +- ") + text + " s";
        }
    }
    if (o.position_only) sim.push_back("--position-only");
    if (o.kinematic) sim.push_back("--kinematic");
    if (o.lockstep) sim.insert(sim.end(), {"--lockstep", "--clock-shm", clock});
    char title[400];
    std::snprintf(title, sizeof title, "%d%s, %s protocol, seed %s, perception %s%s%s%s%s%s%s", o.throws,
                  o.volley.requested ? volleys.c_str() : " throws", o.protocol.c_str(), o.seed.c_str(),
                  o.perception.c_str(), o.intercept_mode.empty() ? "" : (", " + o.intercept_mode).c_str(),
                  oracle ? (" (T_d " + o.oracle_age + " s)").c_str() : "",
                  !oracle && !o.any_launch ? ", launches in the camera's view" : "",
                  o.lockstep ? ", lock-step on the sim clock" : ", real time",
                  o.position_only ? ", position-only sensor (no speedRef)" : "",
                  o.kinematic ? ", kinematic arm" : ", physical arm");
    std::printf("e2e: %s; parryd on %s with %s\n", title, o.cell.c_str(), o.table.c_str());
    std::fflush(stdout);
    // The simulated controller is a hard real-time peer, as the IRC5 is: SCHED_FIFO when allowed.
    if (run_to({"/usr/bin/chrt", "-f", "60", "/bin/true"}, "/dev/null") == 0) {
        sim.insert(sim.begin(), {"/usr/bin/chrt", "-f", "60"});
    }
    const pid_t sim_pid = spawn(sim, o.report + "/sim.txt", o.report + "/sim.err");
    // A parryd FAULT (e.g. perception-stalled when the loaded host starves the camera) stays until
    // an operator clears it; unless --keep-faults, clear it as one would, logged and counted.
    int sim_code = -1, faults_cleared = 0;
    while (sim_code < 0) {
        ::usleep(200000);
        int status = 0;
        if (::waitpid(sim_pid, &status, WNOHANG) == sim_pid) {
            sim_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128;
            break;
        }
        if (o.keep_faults || o.lockstep) continue;  // lock-step: nothing may change a run from outside
        if (run_to({parryctl, "--socket", socket, "status"}, work + "/poll.txt") == 0 &&
            slurp(work + "/poll.txt").find("state FAULT") != std::string::npos &&
            run_to({parryctl, "--socket", socket, "clear-fault"}, "/dev/null") == 0) {
            ++faults_cleared;
        }
    }
    (void)run_to({parryctl, "--socket", socket, "status"}, o.report + "/parryd-stats.txt");
    (void)run_to({parryctl, "--socket", socket, "stats"}, work + "/stats.txt");
    std::ofstream(o.report + "/parryd-stats.txt", std::ios::app) << slurp(work + "/stats.txt");
    const int parryd_code = stop_parryd();
    std::filesystem::remove_all(work, ec);
    if (sim_code != 0) {
        std::fprintf(stderr, "parry-bench e2e: parry-sim exited with %d:\n%s", sim_code,
                     slurp(o.report + "/sim.err").c_str());
        code = 1;
    }
    if (parryd_code != 0) {
        std::fprintf(stderr, "parry-bench e2e: parryd exited with %d (see %s/parryd.log)\n", parryd_code,
                     o.report.c_str());
        code = 1;
    }
    {
        std::ofstream run(o.report + "/e2e-run.txt");
        run.precision(12);
        run << "parryd_start " << start << "\nsim_time " << (o.lockstep ? 1 : 0) << "\ncontrol_lag " << lag
            << "\nfaults_cleared " << faults_cleared << "\ntitle " << title << ", commit " << source_commit() << '\n';
    }
    if (const int reported = report_run(o); reported != 0) return reported;
    return code;
}

}  // namespace parry::bench
