#include "calib/limits_command.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include "calib/drive_capability.hpp"
#include "calib/egm_sensor_link.hpp"
#include "calib/limits_session.hpp"
#include "calib/sim_controller_link.hpp"
#include "report/chart.hpp"

namespace parry::calib {
namespace {

int usage() {
    std::fprintf(
        stderr,
        "usage: parry-calib limits --cell CELL.toml --out DIR [--joints 1,2,...] [--poses folded,mid,stretched]\n"
        "                          [--robot]\n"
        "  Identifies the largest joint accelerations (jerk = 20 x acceleration) whose excitation S-curves\n"
        "  the robot still tracks within the shield's tolerance, streamed over EGM to the cell's physical\n"
        "  simulated arm (parry-sim's MuJoCo arm under [robot.drives], in-process, lock-step), or with\n"
        "  --robot to the robot controller on the cell's [egm] UDP link, as parryd would (a real IRC5\n"
        "  running board/irb1600-zed2i/rapid/ParryEGM.mod, or parry-sim run --idle S). Writes\n"
        "  DIR/limits.toml (proposed [robot.limits] acceleration/jerk with a 0.8 margin, [egm] lookahead),\n"
        "  DIR/report.md and DIR/joint<N>.png. Development mode only ([realtime] mode).\n"
        "  Exit 0 done, 1 bad input or the session stopped (what was measured is still written), 2 usage.\n");
    return 2;
}

bool parse_list(const char* text, const std::vector<std::string>& names, std::vector<int>& out) {
    out.clear();
    std::stringstream in(text);
    std::string item;
    while (std::getline(in, item, ',')) {
        int index = -1;
        for (std::size_t i = 0; i < names.size(); ++i) {
            if (item == names[i]) index = static_cast<int>(i);
        }
        if (index < 0 || std::find(out.begin(), out.end(), index) != out.end()) return false;
        out.push_back(index);
    }
    return !out.empty();
}

void plot_joint(const std::string& path, const std::vector<const Excursion*>& shown, const std::string& title,
                std::string& error) {
    std::ostringstream s;
    s.precision(6);
    s << "set terminal pngcairo size 1100,650\nset output " << gnuplot_quote(path) << "\n";
    s << "set title " << gnuplot_quote(title) << " noenhanced\nset xlabel 'time from the excursion start (s)'\n"
      << "set ylabel 'joint position from the pose (rad)'\nset key outside bottom center horizontal noenhanced\nset "
         "grid\n";
    std::string plots;
    for (std::size_t k = 0; k < shown.size(); ++k) {
        const Excursion& e = *shown[k];
        s << "$d" << k << " << EOD\n";
        const double t0 = e.samples.front().time;
        const double q0 = e.samples.front().reference[e.joint];
        for (std::size_t i = 0; i < e.samples.size(); ++i) {
            s << e.samples[i].time - t0 << ' ' << e.samples[i].reference[e.joint] - q0 << ' ' << e.expected[i] - q0
              << ' ' << e.samples[i].measured[e.joint] - q0 << '\n';
        }
        s << "EOD\n";
        char label[160];
        std::snprintf(label, sizeof label, "%.1f rad/s^2 (%s, error %.4f rad)", e.acceleration,
                      e.passed ? "passed" : "FAILED", e.tracking_error);
        plots += std::string(plots.empty() ? "plot " : ", ") + "$d" + std::to_string(k) +
                 " using 1:2 with lines dt 2 title " + gnuplot_quote(std::string("streamed ") + label) + ", $d" +
                 std::to_string(k) + " using 1:3 with lines title " + gnuplot_quote("EGM layer alone") + ", $d" +
                 std::to_string(k) + " using 1:4 with lines lw 2 title " + gnuplot_quote("measured");
    }
    s << plots << "\n";
    if (!draw_chart(s.str(), error)) error = path + ": " + error;
}

}  // namespace

int limits_command(int argc, char** argv) {
    std::string cell_path, out;
    const std::vector<std::string> joint_names = {"1", "2", "3", "4", "5", "6"};
    const std::vector<std::string> pose_names = {"folded", "mid", "stretched"};
    LimitsPlan plan;
    plan.joints = {0, 1, 2, 3, 4, 5};
    plan.poses = {0, 1, 2};
    bool robot = false;
    for (int i = 0; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--robot") {
            robot = true;
            continue;
        }
        if (i + 1 >= argc) return usage();
        const char* v = argv[++i];
        if (a == "--cell") {
            cell_path = v;
        } else if (a == "--out") {
            out = v;
        } else if (a == "--joints") {
            if (!parse_list(v, joint_names, plan.joints)) {
                std::fprintf(stderr, "parry-calib limits: --joints '%s': want joint numbers 1..6, comma-separated\n",
                             v);
                return 2;
            }
        } else if (a == "--poses") {
            if (!parse_list(v, pose_names, plan.poses)) {
                std::fprintf(stderr, "parry-calib limits: --poses '%s': want folded, mid, stretched, comma-separated\n",
                             v);
                return 2;
            }
        } else {
            return usage();
        }
    }
    if (cell_path.empty() || out.empty()) return usage();
    CellSetup cell;
    std::string error;
    if (!load_cell_setup(cell_path, cell, error)) {
        std::fprintf(stderr, "parry-calib limits: %s\n", error.c_str());
        return 1;
    }
    if (cell.config.realtime.mode != RunMode::kDevelopment) {
        std::fprintf(stderr,
                     "parry-calib limits: %s: [realtime] mode is \"production\": the identification streams "
                     "excitation moves, never on a cell armed for throws (development mode only)\n",
                     cell_path.c_str());
        return 1;
    }
    if (const std::string missing = sim::physical_arm_missing(cell); !robot && !missing.empty()) {
        std::fprintf(stderr, "parry-calib limits: %s\n", missing.c_str());
        return 1;
    }
    std::error_code ec;
    std::filesystem::create_directories(out, ec);
    if (ec) {
        std::fprintf(stderr, "parry-calib limits: --out %s: %s\n", out.c_str(), ec.message().c_str());
        return 1;
    }
    sim::EgmMotionConfig egm;  // ABB's documented defaults, as parry-sim runs them
    egm.velocity_limit = cell.limits().velocity;
    std::unique_ptr<sim::SimModel> model, peer;
    std::unique_ptr<sim::SimCell> world;
    std::unique_ptr<ControllerLink> link;
    if (robot) {
        auto udp = std::make_unique<EgmSensorLink>();
        if (!udp->open(cell.config.egm, 0.5, error)) {
            std::fprintf(stderr, "parry-calib limits: %s: %s\n", cell_path.c_str(), error.c_str());
            return 1;
        }
        link = std::move(udp);
    } else {
        model = sim::SimModel::load(cell, error);
        peer = sim::SimModel::load(cell, error);
        if (!model || !peer) {
            std::fprintf(stderr, "parry-calib limits: %s\n", error.c_str());
            return 1;
        }
        world = std::make_unique<sim::SimCell>(cell, *model, egm);
        link = std::make_unique<SimControllerLink>(*world);
    }
    LimitsSession session(cell, *link, egm);
    const std::vector<ExcitationPose> poses = excitation_poses(cell.config);
    session.on_excursion = [&](const Excursion& e) {
        std::printf(
            "joint %d %-9s a %7.2f rad/s^2  amplitude %+.3f rad  lag %5.1f ms  tracking error %.4f rad "
            "(tolerance %.4f)  achieved a %7.2f  %s\n",
            e.joint + 1, poses[static_cast<std::size_t>(e.pose)].name.c_str(), e.acceleration, e.amplitude, 1e3 * e.lag,
            e.tracking_error, e.tolerance, e.achieved_acceleration,
            e.passed    ? "passed"
            : e.aborted ? "FAILED (braked)"
                        : "FAILED");
        std::fflush(stdout);
    };
    LimitsResult result = session.run(plan);
    if (world && world->stop().stopped) result.error += " (the simulated controller: " + world->stop().describe() + ")";

    const std::string commit = source_commit();
    const JointLimits& current = cell.limits();
    JointVector acceleration = current.acceleration, jerk = current.jerk;
    std::ostringstream toml, report;
    toml.precision(4);
    report.precision(4);
    toml << "# parry-calib limits --cell " << cell_path << " (commit " << commit << "): proposed limits, "
         << plan.margin << " x the largest acceleration that kept the tracking error within the shield's tolerance\n"
         << "# at every excitation pose, jerk 20 x acceleration. Joints not identified keep the cell's values.\n";
    report << "# Joint limits identified on " << cell_path << "\n\n"
           << "`parry-calib limits --cell " << cell_path << " --out " << out << "` at commit " << commit
           << (robot ? ", against the robot controller on the cell's [egm] link (" +
                           std::string(cell.config.egm.listen_address) + ":" + std::to_string(cell.config.egm.port) +
                           ").\n\n"
                     : std::string(
                           ", against the physical simulated arm (MuJoCo, `[robot.drives]`), EGM in lock-step.\n\n"));
    if (!result.ok) report << "**The session stopped early:** " << result.error << "\n\n";
    report << "| joint | identified (rad/s²) | proposed acceleration | proposed jerk | drive model at the poses: the "
              "largest level the joint alone follows within the tolerance [followed with no torque shortfall, the "
              "speed where it starts] (rad/s², rad/s; tools/calib/drive_capability.hpp) | note "
              "|\n|---|---|---|---|---|---|\n";
    for (const JointResult& jr : result.joints) {
        const int j = jr.joint;
        std::ostringstream capability;
        capability.precision(4);
        for (std::size_t k = 0; peer && k < plan.poses.size(); ++k) {
            const int p = plan.poses[k];
            const auto e = std::find_if(result.excursions.begin(), result.excursions.end(),
                                        [&](const Excursion& x) { return x.joint == j && x.pose == p; });
            if (e == result.excursions.end()) continue;
            const DriveCapability c =
                drive_capability(cell, *peer, egm, poses[static_cast<std::size_t>(p)].q, j, e->amplitude);
            capability << (k ? ", " : "") << pose_names[static_cast<std::size_t>(p)] << ' ' << c.acceleration
                       << (c.bounded ? "" : " (not bounded up to the excursions' reach)") << " [" << c.exact;
            if (c.exact_bounded) {
                capability << ", short at " << c.speed << " rad/s]";
            } else {
                capability << ", never short]";
            }
        }
        if (jr.identified) {
            acceleration[j] = plan.margin * jr.acceleration;
            jerk[j] = kExcitationJerkRatio * acceleration[j];
        }
        report << "| J" << j + 1 << " | " << (jr.identified ? std::to_string(jr.acceleration) : "—") << " | "
               << acceleration[j] << " | " << jerk[j] << " | " << capability.str() << " | " << jr.note << " |\n";
    }
    for (const JointResult& jr : result.joints) {
        if (jr.capped) toml << "# J" << jr.joint + 1 << ": a lower bound, no level failed (see report.md)\n";
        if (!jr.identified) toml << "# J" << jr.joint + 1 << ": not identified, the cell's value (see report.md)\n";
    }
    toml << "[robot.limits]\nacceleration = [";
    for (int j = 0; j < kJointCount; ++j) toml << (j ? ", " : "") << acceleration[j];
    toml << "]   # rad/s^2\njerk = [";
    for (int j = 0; j < kJointCount; ++j) toml << (j ? ", " : "") << jerk[j];
    toml << "]   # rad/s^3\n\n[egm]\nlookahead = "
         << (result.excursions.empty() ? cell.config.egm.lookahead : result.lookahead)
         << "   # s, the median lag of the measured joints behind the streamed reference\n";
    report << "\nlookahead (median lag of the measured joint behind the streamed reference): " << 1e3 * result.lookahead
           << " ms\n\n## Excursions\n\n| joint | pose | a (rad/s²) | jerk | amplitude (rad) | tolerance (rad) | lag "
              "behind "
              "EGM layer (ms) | tracking error (rad) | achieved v / a / j | result "
              "|\n|---|---|---|---|---|---|---|---|---|---|\n";
    for (const Excursion& e : result.excursions) {
        report << "| J" << e.joint + 1 << " | " << poses[static_cast<std::size_t>(e.pose)].name << " | "
               << e.acceleration << " | " << e.jerk << " | " << e.amplitude << " | " << e.tolerance << " | "
               << 1e3 * e.lag << " | " << e.tracking_error << " | " << e.achieved_speed << " / "
               << e.achieved_acceleration << " / " << e.achieved_jerk << " | " << (e.passed ? "passed" : "FAILED")
               << " |\n";
    }
    std::ofstream(out + "/limits.toml") << toml.str();
    std::ofstream(out + "/report.md") << report.str();
    // Per joint: the fastest excursion that passed and the slowest that failed, at the first pose.
    for (const JointResult& jr : result.joints) {
        const Excursion* pass = nullptr;
        const Excursion* fail = nullptr;
        for (const Excursion& e : result.excursions) {
            if (e.joint != jr.joint || e.pose != plan.poses.front() || e.samples.empty()) continue;
            if (e.passed && (pass == nullptr || e.acceleration > pass->acceleration)) pass = &e;
            if (!e.passed && (fail == nullptr || e.acceleration < fail->acceleration)) fail = &e;
        }
        std::vector<const Excursion*> shown;
        if (pass != nullptr) shown.push_back(pass);
        if (fail != nullptr) shown.push_back(fail);
        if (shown.empty()) continue;
        const std::string png = out + "/joint" + std::to_string(jr.joint + 1) + ".png";
        std::string plot_error;
        plot_joint(png, shown,
                   "J" + std::to_string(jr.joint + 1) + " at pose " +
                       pose_names[static_cast<std::size_t>(plan.poses.front())] + ": streamed, EGM layer, measured (" +
                       cell_path + ", commit " + commit + ")",
                   plot_error);
        if (plot_error.empty()) {
            std::printf("parry-calib limits: plot %s\n", png.c_str());
        } else {
            std::fprintf(stderr, "parry-calib limits: plot skipped: %s\n", plot_error.c_str());
        }
    }
    std::printf("parry-calib limits: wrote %s/limits.toml and %s/report.md\n", out.c_str(), out.c_str());
    if (!result.ok) {
        std::fprintf(stderr, "parry-calib limits: %s\n", result.error.c_str());
        return 1;
    }
    return 0;
}

}  // namespace parry::calib
