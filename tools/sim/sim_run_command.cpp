// parry-sim run: throws at the simulated cell. See usage() below.
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>

#include "sim/egm_robot_link.hpp"
#include "sim/scripted_sensor.hpp"
#include "sim/live_camera.hpp"
#include "sim/sim_commands.hpp"
#include "sim/sim_runner.hpp"
#include "sim/stereo_camera.hpp"
#include "sim/volley.hpp"

namespace parry::sim {
namespace {

void usage(FILE* out) {
    std::fprintf(
        out,
        "usage: parry-sim run [--cell CELL.toml] [--throws N] [--protocol sim|hardware] [--seed S]\n"
        "                     [--lockstep] [--oracle-fifo PATH] [--camera] [--report DIR] [--scripted]\n"
        "                     [--clock-shm /NAME] [--oracle-age S] [--oracle-sight S] [--lag S] [--gain K]\n"
        "                     [--bandwidth HZ] [--in-view] [--position-only] [--kinematic] [--idle S]"
        " [--level raw|filtering] [--distance MIN,MAX] [--flight-time MIN,MAX]\n"
        "                     [--volley K --interval S [--interval-jitter J]]\n"
        "  Acts as the robot controller on the cell's [egm] link (UDP client to parryd), launches N seeded\n"
        "  throws, writes the oracle's `path` line of each to --oracle-fifo (parryd --observations) and\n"
        "  prints one line per throw and a summary; --report DIR also writes DIR/throws.csv, DIR/summary.txt.\n"
        "  --lockstep   no wall clock: each cycle waits for the reply to its EgmRobot (deterministic)\n"
        "  --scripted   an in-process deterministic sensor instead of parryd (implies --lockstep)\n"
        "  --camera     renders the live stereo camera into [camera] shm_name for parryd (real time only)\n"
        "  --in-view    keeps only throws the camera sees at launch (both eyes, depth range): others are\n"
        "               drawn again, counted in the summary\n"
        "  --position-only  the controller drops the sensor's speedRef (a sensor streaming positions only)\n"
        "  --idle S     no throws: only S s of EGM cycles, the controller for a sensor such as parry-calib limits\n"
        "  --volley K   volleys of K balls (1-4): --throws N then counts volleys (N x K balls); each ball drawn\n"
        "               as a single throw, launched S s after the previous one (--interval S >= 0.1), each gap\n"
        "               S + uniform[-J, J] (--interval-jitter J <= S - 0.1); several balls may fly at once\n"
        "  --kinematic  the arm follows the motor reference exactly (no drives, torques by inverse dynamics)\n"
        "               instead of MuJoCo's dynamics under the cell's [robot.drives]; a tracking error beyond\n"
        "               their tracking_limit stops the physical controller and ends the run (exit 3).\n"
        "               The ball then flies kinematically through everything and its first shield touch\n"
        "               blocks; without it the ball is a MuJoCo body and blocked / deflected-but-hit / hit\n"
        "               follow where it goes (tools/sim/adjudicator.hpp)\n"
        "  --clock-shm  publishes the simulated time in that POSIX shm page (include/parry/sim_clock.hpp)\n"
        "  --oracle-age T_d (s, default 0.05); --oracle-sight first sight after launch (s, default 0);\n"
        "  --lag EGM control lag (s, default 0.016, >= 0.004);\n"
        "  --gain position gain k (1/s, default 5); --bandwidth low-pass (Hz, default 20)\n");
}

struct Options {
    std::string cell = "board/sim/cell.toml";
    RunConfig run;
    Protocol protocol = Protocol::kSim;
    std::string oracle_fifo;
    bool camera = false;   // render the live stereo camera into parryd's camera shared memory
    bool in_view = false;  // launch only where the camera sees the ball
    std::string report;
    std::string clock_shm;
    bool scripted = false;
    ArmModel arm = ArmModel::kPhysical;
    EgmMotionConfig motion;
    bool distance_set = false, flight_set = false;
    double distance[2] = {}, flight[2] = {};
};

bool number(const char* text, double& out) {
    char* end = nullptr;
    out = std::strtod(text, &end);
    return end != text && *end == '\0' && std::isfinite(out);
}

bool range(const char* text, double out[2]) {
    const char* comma = std::strchr(text, ',');
    if (comma == nullptr) return false;
    const std::string lo(text, comma);
    return number(lo.c_str(), out[0]) && number(comma + 1, out[1]) && out[0] <= out[1];
}

// Returns 0 to go on, else the exit code (2 for bad arguments).
int parse(int argc, char** argv, Options& o) {
    bool idle = false;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        auto value = [&](const char* what) -> const char* {
            if (i + 1 >= argc) {
                std::fprintf(stderr, "parry-sim run: %s needs %s\n", a.c_str(), what);
                return nullptr;
            }
            return argv[++i];
        };
        auto bad = [&](const char* v, const char* why) {
            std::fprintf(stderr, "parry-sim run: %s '%s': %s\n", a.c_str(), v, why);
            return 2;
        };
        double x = 0.0;
        const char* v = nullptr;
        if (a == "--help" || a == "-h") {
            usage(stdout);
            return -1;
        } else if (a == "--camera") {
            o.camera = true;
        } else if (a == "--position-only") {
            o.motion.position_only = true;
        } else if (a == "--kinematic") {
            o.arm = ArmModel::kKinematic;
        } else if (a == "--in-view") {
            o.in_view = true;
        } else if (a == "--lockstep") {
            o.run.lockstep = true;
        } else if (a == "--scripted") {
            o.scripted = true;
            o.run.lockstep = true;
        } else if (a == "--cell" || a == "--oracle-fifo" || a == "--report" || a == "--clock-shm") {
            if ((v = value("a path")) == nullptr) return 2;
            (a == "--cell"          ? o.cell
             : a == "--oracle-fifo" ? o.oracle_fifo
             : a == "--report"      ? o.report
                                    : o.clock_shm) = v;
        } else if (a == "--idle") {
            if ((v = value("seconds")) == nullptr) return 2;
            if (!number(v, x) || x <= 0.0 || x > 86400.0) return bad(v, "want seconds > 0");
            o.run.throws = 0;
            o.run.warmup = x;
            idle = true;
        } else if (is_volley_option(a)) {
            if ((v = value("a number")) == nullptr) return 2;
            if (const std::string why = read_volley_option(a, v, o.run.volley); !why.empty()) {
                std::fprintf(stderr, "parry-sim run: %s\n", why.c_str());
                return 2;
            }
        } else if (a == "--throws") {
            if ((v = value("a count")) == nullptr) return 2;
            if (!number(v, x) || x < 1 || x > 1e6 || x != std::floor(x)) return bad(v, "want a whole number >= 1");
            o.run.throws = static_cast<int>(x);
        } else if (a == "--seed") {
            if ((v = value("a number")) == nullptr) return 2;
            char* end = nullptr;
            o.run.seed = std::strtoull(v, &end, 10);
            if (end == v || *end != '\0') return bad(v, "want a whole number");
        } else if (a == "--protocol") {
            if ((v = value("sim or hardware")) == nullptr) return 2;
            if (std::strcmp(v, "sim") == 0) {
                o.protocol = Protocol::kSim;
            } else if (std::strcmp(v, "hardware") == 0) {
                o.protocol = Protocol::kHardware;
            } else {
                return bad(v, "want sim or hardware");
            }
        } else if (a == "--level") {
            if ((v = value("raw or filtering")) == nullptr) return 2;
            if (std::strcmp(v, "raw") == 0) {
                o.motion.level = EgmFilterLevel::kRaw;
            } else if (std::strcmp(v, "filtering") == 0) {
                o.motion.level = EgmFilterLevel::kFiltering;
            } else {
                return bad(v, "want raw or filtering");
            }
        } else if (a == "--oracle-age" || a == "--oracle-sight" || a == "--lag" || a == "--gain" ||
                   a == "--bandwidth") {
            if ((v = value("a number")) == nullptr) return 2;
            if (!number(v, x) || x < 0.0) return bad(v, "want a number >= 0");
            if (a == "--oracle-age") o.run.oracle.age = x;
            if (a == "--oracle-sight") o.run.oracle.sight_delay = x;
            if (a == "--lag") {
                if (x < kEgmCycle - 1e-12) return bad(v, "the control lag is at least one EGM cycle (0.004 s)");
                o.motion.lag = x;
            }
            if (a == "--gain") o.motion.position_gain = x;
            if (a == "--bandwidth") {
                if (x <= 0.0) return bad(v, "want a bandwidth > 0");
                o.motion.bandwidth = x;
            }
        } else if (a == "--distance" || a == "--flight-time") {
            if ((v = value("MIN,MAX")) == nullptr) return 2;
            double* r = a == "--distance" ? o.distance : o.flight;
            if (!range(v, r) || r[0] <= 0.0) return bad(v, "want MIN,MAX with 0 < MIN <= MAX");
            (a == "--distance" ? o.distance_set : o.flight_set) = true;
        } else {
            std::fprintf(stderr, "parry-sim run: unknown option '%s'\n", a.c_str());
            usage(stderr);
            return 2;
        }
    }
    if (const std::string why = volley_config_error(o.run.volley, idle); !why.empty()) {
        std::fprintf(stderr, "parry-sim run: %s\n", why.c_str());
        return 2;
    }
    o.run.distribution = protocol_distribution(o.protocol);
    if (o.distance_set) {
        o.run.distribution.distance_min = o.distance[0];
        o.run.distribution.distance_max = o.distance[1];
    }
    if (o.flight_set) {
        o.run.distribution.flight_time_min = o.flight[0];
        o.run.distribution.flight_time_max = o.flight[1];
    }
    return 0;
}

// The oracle's output: parryd's observation FIFO (or a file it follows).
class OracleSink {
public:
    ~OracleSink() {
        if (fd_ >= 0) ::close(fd_);
    }
    bool open(const std::string& path, std::string& error) {
        struct stat st {};
        const bool fifo = ::stat(path.c_str(), &st) == 0 && S_ISFIFO(st.st_mode);
        fd_ = fifo ? ::open(path.c_str(), O_WRONLY | O_NONBLOCK | O_CLOEXEC)
                   : ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
        // A reader that is still starting (parryd waiting for --clock-shm): up to 10 s.
        for (int attempt = 0; fifo && fd_ < 0 && errno == ENXIO && attempt < 200; ++attempt) {
            ::usleep(50000);
            fd_ = ::open(path.c_str(), O_WRONLY | O_NONBLOCK | O_CLOEXEC);
        }
        if (fd_ < 0) {
            error = path + ": " + std::strerror(errno) +
                    (fifo && errno == ENXIO ? " (nobody reads the FIFO: start parryd first)" : "");
            return false;
        }
        return true;
    }
    void write(const std::string& line) {
        if (fd_ < 0) return;
        if (::write(fd_, line.data(), line.size()) != static_cast<ssize_t>(line.size())) ++failed_;
    }
    [[nodiscard]] int failed() const { return failed_; }

private:
    int fd_ = -1;
    int failed_ = 0;
};

// The physical ball's effect on the shield, or whether the static cell touched it.
std::string impact_text(const ThrowRecord& r) {
    if (!r.ball_touched_shield) return r.ball_touched_static ? "  ball off the floor, the pedestal or an obstacle" : "";
    const BallImpact& i = r.impact;
    char text[200];
    std::snprintf(text, sizeof text,
                  "  shield impulse %.3f N s, rebound %.2f rad off incoming, peak ball torque J1-J3 %.1f %.1f %.1f Nm",
                  i.shield_impulse.norm(), i.rebound_angle(), i.peak_torque[0], i.peak_torque[1], i.peak_torque[2]);
    return text;
}

// "  volley 3 ball 1 (+0.52 s)": the ball's place in its volley (0-based) and its gap to the one before.
std::string volley_text(const ThrowRecord& r) {
    char text[80];
    std::snprintf(text, sizeof text, "  volley %d ball %d", r.volley, r.ball_index);
    std::string out = text;
    if (std::isfinite(r.interval)) {
        std::snprintf(text, sizeof text, " (+%.3f s)", r.interval);
        out += text;
    }
    return out;
}

std::string throw_line(const ThrowRecord& r, bool volleys) {
    const JointVector total = r.torques.throw_window.rms_total();
    const JointVector moving = r.torques.moving.rms_total();
    char text[800];
    std::snprintf(text, sizeof text,
                  "throw %3d%s  distance %5.2f m  flight %.3f s  %-7s at %.3f s  contacts %ld%s%s  "
                  "rms J1-J3 %6.1f %6.1f %6.1f Nm (while moving %.2f s: %.1f %.1f %.1f)%s%s",
                  r.shot.index, volleys ? volley_text(r).c_str() : "", r.shot.distance, r.shot.flight_time,
                  outcome_name(r.outcome), r.decided_after, r.contacts.total(),
                  r.contacts.first.empty() ? "" : " first ", r.contacts.first.c_str(), total[0], total[1], total[2],
                  static_cast<double>(r.torques.moving.samples) * kPhysicsStep, moving[0], moving[1], moving[2],
                  r.settled ? "" : "  (arm not back home)", impact_text(r).c_str());
    return text;
}

void write_csv(const std::string& path, const std::vector<ThrowRecord>& records) {
    std::ofstream out(path);
    out << "index,distance_m,flight_time_s,launch_x,launch_y,launch_z,launch_vx,launch_vy,launch_vz,target_x,target_y,"
           "target_z,outer_face,inner_face,outcome,decided_after_s,ball_touched_arm,contact_self_steps,"
           "contact_floor_steps,contact_pedestal_steps,contact_obstacle_steps,first_contact";
    for (const char* kind : {"rms_total", "rms_dynamic", "rms_moving_total", "rms_moving_dynamic"}) {
        for (int j = 1; j <= 6; ++j) out << ',' << kind << "_j" << j << "_Nm";
    }
    out << ",moving_s,peak_utilization_pct,moved_max_rad,home_error_rad,tracking_error_max_rad,"
           "decided_tracking_error_rad,settled,oracle_fit_rms_m,oracle_fit_max_m,"
           "launched_at_s,launched_wall_s,first_sight_s,decided_ball_x,decided_ball_y,decided_ball_z,decided_q1,"
           "decided_q2,"
           "decided_q3,decided_q4,decided_q5,decided_q6,plate_crossed,plate_crossing_extrapolated,plate_crossing_s,"
           "plate_offset_m,plate_edge_margin_m,ball_touched_static,ball_touched_shield,shield_touch_after_s,shield_"
           "impulse_Ns,"
           "shield_impulse_x_Ns,shield_impulse_y_Ns,shield_impulse_z_Ns,rebound_x,rebound_y,rebound_z,rebound_angle_"
           "rad,"
           "ball_peak_torque_j1_Nm,ball_peak_torque_j2_Nm,ball_peak_torque_j3_Nm,oracle_line,volley,ball_index,"
           "interval_s\n";
    out.precision(9);
    for (const ThrowRecord& r : records) {
        const Throw& t = r.shot;
        out << t.index << ',' << t.distance << ',' << t.flight_time;
        for (const Eigen::Vector3d* v : {&t.launch.position, &t.launch.velocity, &t.target}) {
            out << ',' << v->x() << ',' << v->y() << ',' << v->z();
        }
        out << ',' << face_name(t.crossing.outer_face) << ',' << face_name(t.crossing.inner_face) << ','
            << outcome_name(r.outcome) << ',' << r.decided_after << ',' << (r.ball_touched_arm ? 1 : 0) << ','
            << r.contacts.self_steps << ',' << r.contacts.floor_steps << ',' << r.contacts.pedestal_steps << ','
            << r.contacts.obstacle_steps << ",\"" << r.contacts.first << '"';
        for (const TorqueSum* sum : {&r.torques.throw_window, &r.torques.moving}) {
            for (const JointVector& rms : {sum->rms_total(), sum->rms_dynamic()}) {
                for (int j = 0; j < 6; ++j) out << ',' << rms[j];
            }
        }
        out << ',' << static_cast<double>(r.torques.moving.samples) * kPhysicsStep;
        std::string line = r.prediction.line;
        if (!line.empty() && line.back() == '\n') line.pop_back();
        out << ',' << r.peak_utilization << ',' << r.moved_max << ',' << r.home_error << ',' << r.tracking_error_max
            << ',' << r.decided_tracking_error << ',' << (r.settled ? 1 : 0) << ',' << r.prediction.fit_rms << ','
            << r.prediction.fit_max << ',' << r.launched_at << ',' << r.launched_wall << ',' << t.first_sight;
        for (int a = 0; a < 3; ++a) out << ',' << r.decided_ball[a];
        for (int j = 0; j < 6; ++j) out << ',' << r.decided_joints[j];
        const PlateCrossing& c = r.plate_crossing;
        out << ',' << (c.crossed ? 1 : 0) << ',' << (c.extrapolated ? 1 : 0) << ',' << (c.time - r.launched_at) << ','
            << c.offset << ',' << c.edge_margin;
        const BallImpact& impact = r.impact;
        const Eigen::Vector3d rebound = impact.rebound_direction();
        out << ',' << (r.ball_touched_static ? 1 : 0) << ',' << (r.ball_touched_shield ? 1 : 0) << ','
            << r.shield_touch_after << ',' << impact.shield_impulse.norm();
        for (int a = 0; a < 3; ++a) out << ',' << impact.shield_impulse[a];
        for (int a = 0; a < 3; ++a) out << ',' << rebound[a];
        out << ',' << impact.rebound_angle();
        for (int j = 0; j < 3; ++j) out << ',' << impact.peak_torque[j];
        out << ",\"" << line << "\"," << r.volley << ',' << r.ball_index << ',';
        if (std::isfinite(r.interval)) out << r.interval;
        out << '\n';
    }
}

// "  per ball of a volley (index 0-based): 0 blocked 40/50 (80.0 %), 1 ...".
std::string per_ball_index(const std::vector<ThrowRecord>& records, int size) {
    std::string out = "  volleys of " + std::to_string(size) + ", blocked per ball (index 0-based, launch order):";
    for (int k = 0; k < size; ++k) {
        int n = 0, blocked = 0;
        for (const ThrowRecord& r : records) {
            if (r.ball_index != k) continue;
            ++n;
            blocked += r.outcome == Outcome::kBlocked;
        }
        char text[80];
        std::snprintf(text, sizeof text, " %d: %d/%d (%.1f %%)", k, blocked, n, n > 0 ? 100.0 * blocked / n : 0.0);
        out += text;
    }
    return out + "\n";
}

std::string summary(const std::vector<ThrowRecord>& records, const RunStats& s, const Options& o) {
    int blocked = 0, deflected = 0, hit = 0, with_contact = 0, not_home = 0, moved = 0, on_shield = 0,
        pending_static = 0;
    double impulse_sum = 0.0;
    double tracking_max = 0.0, decided_tracking_max = 0.0;
    JointVector rms_total = JointVector::Zero(), rms_dynamic = JointVector::Zero();
    for (const ThrowRecord& r : records) {
        blocked += r.outcome == Outcome::kBlocked;
        hit += r.outcome == Outcome::kHit;
        deflected += r.outcome == Outcome::kDeflectedHit;
        pending_static += r.outcome == Outcome::kPending && r.ball_touched_static;
        if (r.ball_touched_shield && o.arm == ArmModel::kPhysical) {
            ++on_shield;
            impulse_sum += r.impact.shield_impulse.norm();
        }
        with_contact += r.contacts.total() > 0;
        not_home += !r.settled;
        tracking_max = std::max(tracking_max, r.tracking_error_max);
        if (r.outcome != Outcome::kPending)
            decided_tracking_max = std::max(decided_tracking_max, r.decided_tracking_error);
        if (r.torques.moving.samples > 0) {
            ++moved;
            rms_total += r.torques.moving.rms_total();
            rms_dynamic += r.torques.moving.rms_dynamic();
        }
    }
    const double n = records.empty() ? 1.0 : static_cast<double>(records.size());
    rms_total /= std::max(1, moved);
    rms_dynamic /= std::max(1, moved);
    char text[1700];
    const int head = std::snprintf(
        text, sizeof text,
        "summary: %zu throws (protocol %s, seed %llu, %s), %d blocked (%.1f %%), %d deflected-but-hit, %d hit, "
        "%d pending\n"
        "  arm contacts (self/floor/pedestal/obstacle) in %d throws; arm not back home after %d\n"
        "  mean RMS torque J1-J3 while moving (%d throws) %.1f %.1f %.1f Nm (dynamic part %.1f %.1f %.1f Nm)\n"
        "  EGM: %llu EgmRobot sent, %llu replies applied, %llu cycles without a new reply, %llu rejected"
        ", %llu late cycles (latest %.1f ms, schedule slipped %.1f ms)\n"
        "  simulated %.1f s in %.1f s wall (%.2fx real time, %.0f physics steps/s)\n"
        "  launcher: %d throws crossing both domes redrawn (out of the camera's view at launch)%s\n",
        records.size(), protocol_name(o.protocol), static_cast<unsigned long long>(o.run.seed),
        o.scripted       ? "scripted sensor"
        : o.run.lockstep ? "lock-step"
                         : "real time",
        blocked, 100.0 * blocked / n, deflected, hit, static_cast<int>(records.size()) - blocked - deflected - hit,
        with_contact, not_home, moved, rms_total[0], rms_total[1], rms_total[2], rms_dynamic[0], rms_dynamic[1],
        rms_dynamic[2], static_cast<unsigned long long>(s.sent), static_cast<unsigned long long>(s.replies),
        static_cast<unsigned long long>(s.missing), static_cast<unsigned long long>(s.rejected),
        static_cast<unsigned long long>(s.late_cycles), 1000.0 * s.max_late, 1000.0 * s.slipped, s.sim_time,
        s.wall_time, s.wall_time > 0 ? s.sim_time / s.wall_time : 0.0,
        s.wall_time > 0 ? s.sim_time / kPhysicsStep / s.wall_time : 0.0, s.filtered,
        o.in_view ? "" : " (--in-view off)");
    std::snprintf(text + head, sizeof text - static_cast<std::size_t>(head),
                  "  arm: %s; servo tracking error up to %.4f rad (at the decisions up to %.4f rad)\n"
                  "  ball: %s; mean shield impulse %.3f N s over the %d throws that touched it; %d pending after "
                  "touching the floor, the pedestal or an obstacle\n%s%s%s",
                  o.arm == ArmModel::kPhysical ? "physical (MuJoCo dynamics, [robot.drives])" : "kinematic",
                  tracking_max, decided_tracking_max,
                  o.arm == ArmModel::kPhysical
                      ? "physical (a MuJoCo body, [ball] restitution and friction)"
                      : "kinematic (the drag flight through everything, first shield touch blocks)",
                  on_shield > 0 ? impulse_sum / on_shield : 0.0, on_shield, pending_static,
                  s.stop.stopped ? "  CONTROLLER STOPPED: " : "", s.stop.stopped ? s.stop.describe().c_str() : "",
                  s.stop.stopped ? "\n" : "");
    return o.run.volley.requested ? text + per_ball_index(records, o.run.volley.size) : std::string(text);
}

}  // namespace

int run_command(int argc, char** argv) {
    Options o;
    if (const int code = parse(argc, argv, o); code != 0) return code < 0 ? 0 : code;
    CellSetup cell;
    std::string error;
    if (!load_cell_setup(o.cell, cell, error)) {
        std::fprintf(stderr, "parry-sim run: %s\n", error.c_str());
        return 1;
    }
    std::unique_ptr<SimModel> model = SimModel::load(cell, error, o.run.volley.size);
    if (!model) {
        std::fprintf(stderr, "parry-sim run: %s\n", error.c_str());
        return 1;
    }
    if (const std::string missing = physical_arm_missing(cell); o.arm == ArmModel::kPhysical && !missing.empty()) {
        std::fprintf(stderr, "parry-sim run: %s\n", missing.c_str());
        return 1;
    }
    o.motion.velocity_limit = cell.limits().velocity;
    SimCell world(cell, *model, o.motion, o.arm);
    // When the camera first sees each throw (both eyes): what a camera-path miss comes from.
    std::unique_ptr<StereoCamera> sight = StereoCamera::create(cell.config, o.run.seed, error);
    if (!sight && o.in_view) {
        std::fprintf(stderr, "parry-sim run: --in-view: %s\n", error.c_str());
        return 1;
    }
    if (sight) {
        o.run.launch_filter = [&sight, &o](Throw& shot, const std::vector<BallState>& flight) {
            for (std::size_t i = 0; i < flight.size(); ++i) {
                if (sight->sees(flight[i].position)) {  // the world frame, as the live camera renders
                    shot.first_sight = static_cast<double>(i) * kFlightStep;
                    break;
                }
            }
            return !o.in_view || shot.first_sight == 0.0;
        };
    }
    // The throws before anything starts: a volley the launcher cannot draw ends the run here.
    ThrowPlan plan;
    try {
        plan = plan_throws(cell.config, o.run);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "parry-sim run: %s\n", e.what());
        return 1;
    }

    std::unique_ptr<EgmUdpPeer> udp;
    std::unique_ptr<ScriptedSensor> scripted;
    EgmPeer* peer = nullptr;
    if (o.scripted) {
        scripted = std::make_unique<ScriptedSensor>(cell);
        peer = scripted.get();
    } else {
        udp = std::make_unique<EgmUdpPeer>();
        if (!udp->open(cell.config.egm, error)) {
            std::fprintf(stderr, "parry-sim run: %s: %s\n", o.cell.c_str(), error.c_str());
            return 1;
        }
        peer = udp.get();
    }
    // The clock first: a parryd started before the simulator waits for it before it opens its FIFO.
    SimClockWriter clock;
    if (!o.clock_shm.empty()) {
        const SimClockStatus st = clock.create(o.clock_shm.c_str());
        if (st != SimClockStatus::kOk) {
            std::fprintf(stderr, "parry-sim run: --clock-shm %s: %s (%s)\n", o.clock_shm.c_str(),
                         sim_clock_status_name(st), std::strerror(errno));
            return 1;
        }
    }
    OracleSink sink;
    if (!o.oracle_fifo.empty() && !sink.open(o.oracle_fifo, error)) {
        std::fprintf(stderr, "parry-sim run: --oracle-fifo %s\n", error.c_str());
        return 1;
    }
    if (!o.report.empty()) {
        std::error_code ec;
        std::filesystem::create_directories(o.report, ec);
        if (ec) {
            std::fprintf(stderr, "parry-sim run: --report %s: %s\n", o.report.c_str(), ec.message().c_str());
            return 1;
        }
    }

    // Real time: like the controller, no page faults in the cycle (best effort without privileges).
    if (!o.run.lockstep && ::mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
        std::fprintf(stderr, "parry-sim run: warning: mlockall failed (%s); cycles may be late\n",
                     std::strerror(errno));
    }
    std::unique_ptr<LiveCamera> live_camera;
    if (o.camera) {
        if (o.run.lockstep) {
            std::fprintf(stderr,
                         "parry-sim run: --camera renders in real time; it cannot be combined with --lockstep\n");
            return 2;
        }
        live_camera = LiveCamera::start(cell.config, o.run.seed, error);
        if (!live_camera) {
            std::fprintf(stderr, "parry-sim run: --camera: %s\n", error.c_str());
            return 1;
        }
    }
    SimRunner::Hooks hooks;
    if (live_camera) {
        hooks.after_cycle = [&](const SimCell& c) {
            std::array<BallState, kMaxBalls> balls;
            for (int k = 0; k < c.ball_count(); ++k) balls[static_cast<std::size_t>(k)] = c.ball(k);
            live_camera->update({balls.data(), static_cast<std::size_t>(c.ball_count())});
        };
    }
    hooks.perception = [&](const std::string& line) {
        if (scripted) (void)scripted->perceive(line);
        sink.write(line);
    };
    hooks.throw_done = [&o](const ThrowRecord& r) {
        std::printf("%s\n", throw_line(r, o.run.volley.requested).c_str());
        std::fflush(stdout);
    };
    SimRunner runner(cell, world, *peer, o.run, hooks);
    if (clock.is_open()) runner.set_clock(&clock);
    bool ok = false;
    try {
        ok = runner.run(plan);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "parry-sim run: %s\n", e.what());
        return 1;
    }
    const std::string text = summary(runner.records(), runner.stats(), o);
    std::printf("%s", text.c_str());
    if (sink.failed() > 0) std::printf("  oracle: %d lines could not be written\n", sink.failed());
    if (live_camera)
        std::printf("  camera: %llu frames rendered into the shared memory\n",
                    static_cast<unsigned long long>(live_camera->frames()));
    if (!o.report.empty()) {
        write_csv(o.report + "/throws.csv", runner.records());
        std::ofstream(o.report + "/summary.txt") << text;
    }
    clock.close(true);
    if (runner.stats().stop.stopped) {
        std::fprintf(stderr, "parry-sim run: the simulated controller stopped: %s\n",
                     runner.stats().stop.describe().c_str());
        return 3;
    }
    if (!ok) {
        std::fprintf(stderr, "parry-sim run: sending to the EGM sensor failed\n");
        return 1;
    }
    return 0;
}

}  // namespace parry::sim
