#include "bench/e2e_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

#include "sim/launcher.hpp"
#include "sim/sim_model.hpp"

namespace parry::bench {

const char* e2e_fate_name(E2eFate fate) {
    switch (fate) {
        case E2eFate::kBlocked: return "blocked";
        case E2eFate::kBlockedAtHome: return "blocked-at-home";
        case E2eFate::kNotSeen: return "not-seen";
        case E2eFate::kNoCommit: return "no-commit";
        case E2eFate::kNoTunnel: return "no-tunnel";
        case E2eFate::kUnreachable: return "unreachable";
        case E2eFate::kBudgetSkip: return "eq1-skip";
        case E2eFate::kOtherSkip: return "other-skip";
        case E2eFate::kLate: return "late-hit-while-moving";
        case E2eFate::kMissedAtPose: return "missed-at-pose";
        case E2eFate::kFault: return "parryd-fault";
        case E2eFate::kHitOther: return "hit-other";
    }
    return "?";
}

namespace {

// One CSV record: fields split on commas outside double quotes.
std::vector<std::string> csv_fields(const std::string& line) {
    std::vector<std::string> fields(1);
    bool quoted = false;
    for (const char c : line) {
        if (c == '"') {
            quoted = !quoted;
        } else if (c == ',' && !quoted) {
            fields.emplace_back();
        } else {
            fields.back() += c;
        }
    }
    return fields;
}

// The number after `key` in `line` (e.g. "t=" or "T_d "), NaN when absent.
double after(const std::string& line, const char* key) {
    const std::size_t at = line.rfind(key);
    if (at == std::string::npos) return std::nan("");
    const char* begin = line.c_str() + at + std::strlen(key);
    char* end = nullptr;
    const double v = std::strtod(begin, &end);
    return end == begin ? std::nan("") : v;
}

struct LogEvent {
    double time = 0.0;  // on the clock of the launches
    std::string text;
};

}  // namespace

bool read_e2e_report(const std::string& dir, double parryd_start, bool sim_time, double control_lag, E2eReport& out,
                     std::string& error) {
    std::ifstream csv(dir + "/throws.csv");
    std::string line;
    if (!csv || !std::getline(csv, line)) {
        error = dir + "/throws.csv: missing or empty (did parry-sim run?)";
        return false;
    }
    std::map<std::string, std::size_t> column;
    {
        const std::vector<std::string> header = csv_fields(line);
        for (std::size_t i = 0; i < header.size(); ++i) column[header[i]] = i;
    }
    for (const char* need : {"index",
                             "distance_m",
                             "flight_time_s",
                             "outcome",
                             "decided_after_s",
                             "launched_at_s",
                             "launched_wall_s",
                             "first_sight_s",
                             "moving_s",
                             "rms_moving_total_j1_Nm",
                             "decided_ball_x",
                             "decided_q1",
                             "launch_x",
                             "launch_vx",
                             "plate_crossed",
                             "plate_offset_m",
                             "plate_edge_margin_m",
                             "ball_touched_static",
                             "ball_touched_shield",
                             "shield_impulse_Ns",
                             "rebound_angle_rad",
                             "ball_peak_torque_j1_Nm"}) {
        if (column.count(need) == 0) {
            error = dir + "/throws.csv: no column '" + need + "' (parry-sim too old?)";
            return false;
        }
    }
    // A volley run's columns (parry-sim run --volley); without them every throw is its own volley.
    const bool volleys = column.count("volley") > 0 && column.count("ball_index") > 0 && column.count("interval_s") > 0;
    std::vector<double> launch;
    while (std::getline(csv, line)) {
        const std::vector<std::string> f = csv_fields(line);
        if (f.size() < column.size()) continue;
        auto num = [&](const char* name) { return std::atof(f[column[name]].c_str()); };
        E2eThrow t;
        t.index = static_cast<int>(num("index"));
        t.volley = t.index;
        if (volleys) {
            t.volley = static_cast<int>(num("volley"));
            t.ball_index = static_cast<int>(num("ball_index"));
            const std::string& gap = f[column["interval_s"]];
            if (!gap.empty()) t.interval = std::atof(gap.c_str());
            out.volley_size = std::max(out.volley_size, t.ball_index + 1);
        }
        t.distance = num("distance_m");
        t.flight_time = num("flight_time_s");
        t.outcome = f[column["outcome"]];
        t.decided_after = num("decided_after_s");
        t.first_sight = num("first_sight_s");
        t.moving = num("moving_s");
        const std::size_t j1 = column["rms_moving_total_j1_Nm"];
        for (int j = 0; j < 3; ++j) t.rms[j] = std::atof(f[j1 + j].c_str());
        for (int a = 0; a < 3; ++a) t.decided_ball[a] = std::atof(f[column["decided_ball_x"] + a].c_str());
        for (int j = 0; j < 6; ++j) t.decided_q[j] = std::atof(f[column["decided_q1"] + j].c_str());
        for (int a = 0; a < 3; ++a) {
            t.launch_position[a] = std::atof(f[column["launch_x"] + a].c_str());
            t.launch_velocity[a] = std::atof(f[column["launch_vx"] + a].c_str());
        }
        if (num("plate_crossed") != 0.0) {
            t.plate_offset = num("plate_offset_m");
            t.plate_edge_margin = num("plate_edge_margin_m");
        }
        t.touched_shield = num("ball_touched_shield") != 0.0;
        t.touched_static = num("ball_touched_static") != 0.0;
        t.shield_impulse = num("shield_impulse_Ns");
        t.rebound_angle = std::strtod(f[column["rebound_angle_rad"]].c_str(), nullptr);
        for (int j = 0; j < 3; ++j) t.ball_peak_torque[j] = std::atof(f[column["ball_peak_torque_j1_Nm"] + j].c_str());
        launch.push_back(num(sim_time ? "launched_at_s" : "launched_wall_s"));
        out.throws.push_back(t);
    }
    std::ifstream log(dir + "/parryd.log");
    if (!log) {
        error = dir + "/parryd.log: missing";
        return false;
    }
    std::vector<LogEvent> events;
    while (std::getline(log, line)) {
        const double t = after(line, " t=");
        if (std::isfinite(t)) events.push_back({parryd_start + t, line});
    }
    // parryd's logger writes each thread's ring in turn: a commit (perception) may follow the
    // intercept it started (control) in the file. Their times order them.
    std::stable_sort(events.begin(), events.end(),
                     [](const LogEvent& a, const LogEvent& b) { return a.time < b.time; });
    out.control_lag = control_lag;
    for (std::size_t i = 0; i < out.throws.size(); ++i) {
        E2eThrow& t = out.throws[i];
        // A throw's events: from its launch until the next launch (or its flight + 1 s). parryd's
        // log names no ball: in a volley, what parryd does about a ball after the next one's launch
        // is that one's (the fates of volley balls are approximate; the referee's outcomes are not).
        const double begin = launch[i] - 0.005;
        const double end = i + 1 < launch.size() ? launch[i + 1] - 0.005 : launch[i] + t.flight_time + 1.0;
        double tracked_at = -1.0, committed_at = -1.0;
        bool in_fault = false;  // parryd's FAULT state, replayed from the log up to this throw
        for (const LogEvent& e : events) {
            // Out of service from a FAULT until parryd is IDLE again (a cleared fault goes to BOOT,
            // which waits for the arm at home).
            if (e.text.find("-> FAULT") != std::string::npos) in_fault = true;
            if (e.text.find("-> IDLE") != std::string::npos) in_fault = false;
            if (e.time < begin) {
                t.faulted = in_fault;
                continue;
            }
            if (e.time >= end) break;
            // A fault after the decision (e.g. the EGM watchdog once the simulator has ended) is no cause.
            if (e.time < launch[i] + t.decided_after) t.faulted = t.faulted || in_fault;
            const std::string& s = e.text;
            if (s.find("-> TRACKING") != std::string::npos && !t.tracked) {
                t.tracked = true;
                tracked_at = e.time;
            } else if (s.find("ball-at-shield=") != std::string::npos && !t.committed) {
                t.committed = true;
                committed_at = e.time;
                const double query_ns = after(s, "query=");
                if (std::isfinite(query_ns)) t.T_p = query_ns * 1e-9;
                if (s.find(": no-tunnel") != std::string::npos) t.skip = "skip-no-tunnel";
                if (s.find(": unreachable") != std::string::npos) t.skip = "skip-unreachable";
            } else if (s.find("track lost") != std::string::npos && s.find(": too-late") != std::string::npos &&
                       !t.committed) {
                t.skip = "skip-budget";  // the tracker found every trajectory too late: eq. (1) decided
                t.slack = std::nan("");  // by how much is not logged
            } else if (s.find("TRACKING -> IDLE (skip-") != std::string::npos && !t.executed) {
                const std::size_t open = s.find("(skip-");
                t.skip = s.substr(open + 1, s.find(')', open) - open - 1);
                const double slack = after(s, "slack=");
                if (std::isfinite(slack)) t.slack = slack;
            } else if (s.find("(re-aim, ") != std::string::npos) {
                ++t.reaims;
            } else if (s.find(" started: trajectory ") != std::string::npos && !t.executed) {
                t.executed = true;
                t.started_after = e.time - launch[i];
                // Continuous mode: the first motion is its own commit, and it starts in starts_in.
                const double starts_in = after(s, "starts_in=");
                if (!t.committed) {
                    t.committed = true;
                    committed_at = e.time;
                }
                if (t.first_sight >= 0.0) {
                    t.first_motion = t.started_after + (std::isfinite(starts_in) ? starts_in : 0.0) - t.first_sight;
                }
                t.T_d = after(s, "T_d ");
                t.T_p = after(s, "T_p ");
                t.T_t = after(s, "T_t=");
                t.T_e = after(s, "T_e=");
                t.slack = after(s, "slack=");
                if (committed_at >= 0.0) t.overhead = e.time - committed_at + control_lag;
            }
        }
        if (!t.tracked && t.committed) tracked_at = committed_at;  // the oracle: no track, a commit
        t.tracked = t.tracked || t.committed;
        if (tracked_at >= 0.0 && committed_at >= 0.0) t.T_obs = committed_at - tracked_at;
        if (t.outcome == "blocked") {
            t.fate = t.executed ? E2eFate::kBlocked : E2eFate::kBlockedAtHome;
        } else if (t.faulted) {
            t.fate = E2eFate::kFault;
        } else if (t.executed) {
            // Still moving: the hit came before the trajectory's end took effect at the arm.
            t.fate = t.decided_after < t.started_after + t.T_e + control_lag ? E2eFate::kLate : E2eFate::kMissedAtPose;
        } else if (t.skip == "skip-no-tunnel") {
            t.fate = E2eFate::kNoTunnel;
        } else if (t.skip == "skip-unreachable") {
            t.fate = E2eFate::kUnreachable;
        } else if (t.skip == "skip-budget") {
            t.fate = E2eFate::kBudgetSkip;
        } else if (!t.skip.empty()) {
            t.fate = E2eFate::kOtherSkip;
        } else if (!t.tracked) {
            t.fate = E2eFate::kNotSeen;
        } else if (!t.committed) {
            t.fate = E2eFate::kNoCommit;
        } else {
            t.fate = E2eFate::kHitOther;
        }
    }
    return true;
}

void add_ideal_intercepts(E2eReport& report, const CellSetup& cell, const TableView* table, double oracle_due) {
    const IdealInterceptor ideal(cell, table);
    const double drag = sim::drag_constant(cell.config.ball_radius, sim::kBallMass);
    auto ball_of = [&](const E2eThrow& t, double launched) {
        sim::BallState launch;
        launch.position = Eigen::Vector3d(t.launch_position[0], t.launch_position[1], t.launch_position[2]);
        launch.velocity = Eigen::Vector3d(t.launch_velocity[0], t.launch_velocity[1], t.launch_velocity[2]);
        const int steps = static_cast<int>(std::ceil((t.flight_time + 0.5) / sim::kFlightStep));
        double known = t.first_sight;
        if (oracle_due >= 0.0 && !(known >= 0.0 && known <= oracle_due)) known = oracle_due;
        return VolleyBall{sim::ball_flight(launch, sim::kFlightStep, steps, drag), known, launched};
    };
    std::vector<E2eThrow>& all = report.throws;
    for (std::size_t first = 0; first < all.size();) {
        std::size_t end = first + 1;
        while (end < all.size() && all[end].volley == all[first].volley) ++end;
        if (end - first == 1) {
            const VolleyBall b = ball_of(all[first], 0.0);
            all[first].ideal = ideal.evaluate(b.flight, sim::kFlightStep, b.first_sight);
        } else {
            std::vector<VolleyBall> balls;
            double launched = 0.0;
            for (std::size_t i = first; i < end; ++i) {
                if (std::isfinite(all[i].interval)) launched += all[i].interval;
                balls.push_back(ball_of(all[i], launched));
            }
            const std::vector<IdealIntercept> verdicts = ideal.evaluate_volley(balls, sim::kFlightStep);
            for (std::size_t i = first; i < end; ++i) all[i].ideal = verdicts[i - first];
        }
        first = end;
    }
    report.has_ideal = true;
}

std::vector<BlockRateRow> block_rate_by_ball_index(const E2eReport& report) {
    std::vector<BlockRateRow> rows(static_cast<std::size_t>(report.volley_size));
    for (std::size_t k = 0; k < rows.size(); ++k) rows[k].label = std::to_string(k);
    for (const E2eThrow& t : report.throws) {
        if (t.ball_index < 0 || t.ball_index >= report.volley_size) continue;
        BlockRateRow& r = rows[static_cast<std::size_t>(t.ball_index)];
        ++r.balls;
        r.blocked += t.outcome == "blocked";
        r.ceiling += t.ideal.blockable;
    }
    return rows;
}

std::vector<BlockRateRow> block_rate_by_interval(const E2eReport& report) {
    const int bins = static_cast<int>(std::lround((kIntervalBinMax - kIntervalBinMin) / kIntervalBin));
    std::vector<BlockRateRow> rows(static_cast<std::size_t>(bins));
    for (int b = 0; b < bins; ++b) {
        char label[32];
        std::snprintf(label, sizeof label, "%.1f-%.1f", kIntervalBinMin + b * kIntervalBin,
                      kIntervalBinMin + (b + 1) * kIntervalBin);
        rows[static_cast<std::size_t>(b)].label = label;
    }
    // Intervals are whole EGM cycles, measured as differences of simulated times: 1.0 s may come
    // out a hair below; a microsecond's tolerance puts it in the bin it names.
    constexpr double kTolerance = 1e-6;  // s
    for (const E2eThrow& t : report.throws) {
        const double interval = t.interval + kTolerance;
        if (!(interval >= kIntervalBinMin && interval < kIntervalBinMax)) continue;
        const int b = std::min(bins - 1, static_cast<int>(std::floor((interval - kIntervalBinMin) / kIntervalBin)));
        BlockRateRow& r = rows[static_cast<std::size_t>(b)];
        ++r.balls;
        r.blocked += t.outcome == "blocked";
        r.ceiling += t.ideal.blockable;
    }
    return rows;
}

std::string e2e_throw_line(const E2eThrow& t) {
    char text[512];
    auto ms = [](double s) { return s >= 0.0 ? 1000.0 * s : std::nan(""); };
    std::snprintf(text, sizeof text,
                  "throw %3d  %5.2f m  flight %.3f s  %-7s  seen %6.3f s  T_obs %5.1f  T_d %5.1f  T_p %6.3f  T_e %5.1f"
                  "  overhead %5.1f ms  slack %+6.1f ms  %-21s  rms J1-J3 %5.1f %5.1f %5.1f Nm",
                  t.index, t.distance, t.flight_time, t.outcome.c_str(), t.first_sight, ms(t.T_obs), ms(t.T_d),
                  ms(t.T_p), ms(t.T_e), ms(t.overhead), 1000.0 * t.slack, e2e_fate_name(t.fate), t.rms[0], t.rms[1],
                  t.rms[2]);
    return text;
}

namespace {

struct Stat {
    int n = 0;
    double mean = 0.0, p95 = 0.0;
};

Stat stat(std::vector<double> v) {
    Stat s;
    v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !(x >= 0.0); }), v.end());
    if (v.empty()) return s;
    std::sort(v.begin(), v.end());
    s.n = static_cast<int>(v.size());
    for (const double x : v) s.mean += x;
    s.mean /= s.n;
    s.p95 = v[static_cast<std::size_t>(std::ceil(0.95 * s.n)) - 1];
    return s;
}

}  // namespace

namespace {

// The block rate of a volley run per ball index and per interval bin, each beside its ceiling.
std::string volley_tables(const E2eReport& report) {
    std::ostringstream s;
    char line[400];
    auto table = [&](const char* title, const std::vector<BlockRateRow>& rows) {
        s << title;
        for (const BlockRateRow& r : rows) {
            if (r.balls == 0) continue;
            std::snprintf(line, sizeof line, "    %-9s %5d balls  blocked %5.1f %%", r.label.c_str(), r.balls,
                          100.0 * r.blocked / r.balls);
            s << line;
            if (report.has_ideal) {
                std::snprintf(line, sizeof line, "  ceiling %5.1f %%", 100.0 * r.ceiling / r.balls);
                s << line;
            }
            s << '\n';
        }
    };
    std::snprintf(line, sizeof line, "  volleys of %d: block rate per ball index (0-based, launch order)%s\n",
                  report.volley_size,
                  report.has_ideal ? "; ceiling: what the ideal controller blocking each volley greedily in arrival "
                                     "order blocks of these balls (its sacrifices included: no bound per row)"
                                   : "");
    table(line, block_rate_by_ball_index(report));
    table("  block rate against the interval to the previous ball of the volley (s; the first balls left out)\n",
          block_rate_by_interval(report));
    return s.str();
}

}  // namespace

std::string e2e_summary(const E2eReport& report) {
    const std::vector<E2eThrow>& all = report.throws;
    const int n = static_cast<int>(all.size());
    std::map<E2eFate, int> fates;
    std::vector<double> obs, td, tp, te, oh, rms[3], first_motion, plate_offset, plate_miss;
    int reaims = 0, plate_inside = 0, plate_never = 0;
    int moved = 0;
    for (const E2eThrow& t : all) {
        ++fates[t.fate];
        if (t.executed) {
            obs.push_back(t.T_obs);
            td.push_back(t.T_d);
            tp.push_back(t.T_p);
            te.push_back(t.T_e);
            oh.push_back(t.overhead);
            first_motion.push_back(t.first_motion);
            reaims += t.reaims;
            if (std::isnan(t.plate_offset)) {
                ++plate_never;
            } else {
                plate_offset.push_back(t.plate_offset);
                if (t.plate_edge_margin >= 0.0)
                    ++plate_inside;
                else
                    plate_miss.push_back(-t.plate_edge_margin);
            }
        }
        if (t.moving > 0.0) {
            ++moved;
            for (int j = 0; j < 3; ++j) rms[j].push_back(t.rms[j]);
        }
    }
    std::ostringstream s;
    char line[512];
    const int by_intercept = fates[E2eFate::kBlocked], at_home = fates[E2eFate::kBlockedAtHome];
    const int blocked = by_intercept + at_home;
    auto pct = [n](int k) { return n > 0 ? 100.0 * k / n : 0.0; };
    std::snprintf(
        line, sizeof line,
        "e2e summary: %s\n  %d throws, %d blocked (%.1f %%): %d by an intercept (%.1f %%), %d by the shield at "
        "home (%.1f %%)\n",
        report.title.c_str(), n, blocked, pct(blocked), by_intercept, pct(by_intercept), at_home, pct(at_home));
    s << line;
    if (report.has_ideal) {
        int ceiling = 0, table_ceiling = 0;
        for (const E2eThrow& t : all) {
            ceiling += t.ideal.blockable ? 1 : 0;
            table_ceiling += t.ideal.table_blockable ? 1 : 0;
        }
        std::snprintf(line, sizeof line,
                      "  ceiling %.1f %% (%d: an ideal controller knowing the ball at first sight, obstacles ignored), "
                      "table ceiling %.1f %% (%d: the best table trajectory); blocked = %.1f %% of the ceiling\n",
                      pct(ceiling), ceiling, pct(table_ceiling), table_ceiling,
                      ceiling > 0 ? 100.0 * blocked / ceiling : 0.0);
        s << line;
    }
    if (report.volley_size > 1) s << volley_tables(report);
    const std::pair<const char*, const std::vector<double>*> rows[] = {
        {"T_obs perception: first sight to commit", &obs},
        {"T_d  age of the committing observation", &td},
        {"T_p  planning query", &tp},
        {"T_e  execution", &te},
        {"overhead: commit to setpoint + EGM lag", &oh}};
    s << "  time budget of the executed throws (ms): mean / p95 (n)\n";
    for (const auto& [name, values] : rows) {
        const Stat st = stat(*values);
        std::snprintf(line, sizeof line, "    %-42s %8.3f / %8.3f  (%d)\n", name, 1000.0 * st.mean, 1000.0 * st.p95,
                      st.n);
        s << line;
    }
    {
        const Stat fm = stat(first_motion);
        std::snprintf(line, sizeof line, "    %-42s %8.3f / %8.3f  (%d)\n", "first sight to first motion",
                      1000.0 * fm.mean, 1000.0 * fm.p95, fm.n);
        s << line;
        std::snprintf(line, sizeof line, "  re-aims: %d over %d executed throws (%.2f per throw)\n", reaims, fm.n,
                      fm.n > 0 ? static_cast<double>(reaims) / fm.n : 0.0);
        s << line;
    }
    {
        const Stat off = stat(plate_offset), miss = stat(plate_miss);
        std::snprintf(
            line, sizeof line,
            "  the plate where the ball met its plane (executed throws): offset from its centre %.0f / %.0f mm "
            "(mean / p95, %d); inside the plate %d, outside %d (by %.0f / %.0f mm), never met %d\n",
            1000.0 * off.mean, 1000.0 * off.p95, off.n, plate_inside, miss.n, 1000.0 * miss.mean, 1000.0 * miss.p95,
            plate_never);
        s << line;
    }
    {
        int referee[4] = {};  // blocked, deflected-but-hit, hit, pending
        int pending_static = 0;
        std::vector<double> impulse, angle, peak[3];
        for (const E2eThrow& t : all) {
            const int k = t.outcome == "blocked"             ? 0
                          : t.outcome == "deflected-but-hit" ? 1
                          : t.outcome == "hit"               ? 2
                                                             : 3;
            ++referee[k];
            pending_static += k == 3 && t.touched_static;
            if (!t.touched_shield) continue;
            impulse.push_back(t.shield_impulse);
            if (t.rebound_angle >= 0.0) angle.push_back(t.rebound_angle);
            for (int j = 0; j < 3; ++j) peak[j].push_back(t.ball_peak_torque[j]);
        }
        const Stat imp = stat(impulse), ang = stat(angle), p1 = stat(peak[0]), p2 = stat(peak[1]), p3 = stat(peak[2]);
        std::snprintf(
            line, sizeof line,
            "  referee: %d blocked (%.1f %%), %d deflected-but-hit (%.1f %%), %d hit (%.1f %%), %d pending (%d of "
            "them after touching the floor, the pedestal or an obstacle)\n"
            "  the ball on the shield (%d throws): impulse %.3f / %.3f N s (mean / p95), rebound %.2f / %.2f rad "
            "off incoming (%d), peak ball torque J1-J3 %.1f %.1f %.1f Nm (mean)\n",
            referee[0], pct(referee[0]), referee[1], pct(referee[1]), referee[2], pct(referee[2]), referee[3],
            pending_static, imp.n, imp.mean, imp.p95, ang.mean, ang.p95, ang.n, p1.mean, p2.mean, p3.mean);
        s << line;
    }
    const Stat r1 = stat(rms[0]), r2 = stat(rms[1]), r3 = stat(rms[2]);
    std::snprintf(line, sizeof line, "  RMS joint torque J1-J3 while moving (%d throws): %.1f %.1f %.1f Nm\n", moved,
                  r1.mean, r2.mean, r3.mean);
    s << line;
    s << "  fates:";
    for (const auto& [fate, count] : fates) {
        std::snprintf(line, sizeof line, " %s %d (%.1f %%)", e2e_fate_name(fate), count, pct(count));
        s << line;
    }
    s << "\n";
    if (report.faults_cleared > 0) {
        std::snprintf(line, sizeof line, "  parryd FAULTs cleared by the run (parryctl clear-fault): %d\n",
                      report.faults_cleared);
        s << line;
    }
    return s.str();
}

bool write_e2e_report(const std::string& dir, const E2eReport& report, std::string& error) {
    std::ofstream csv(dir + "/e2e.csv");
    std::ofstream txt(dir + "/e2e.txt");
    if (!csv || !txt) {
        error = dir + ": cannot write e2e.csv / e2e.txt";
        return false;
    }
    csv << "index,distance_m,flight_time_s,outcome,fate,first_sight_s,tracked,committed,executed,skip,T_obs_s,T_d_s,T_"
           "p_s,"
           "T_e_s,T_t_s,overhead_s,slack_s,decided_after_s,moving_s,rms_j1_Nm,rms_j2_Nm,rms_j3_Nm,ideal_blockable,"
           "ideal_slack_s,"
           "ideal_floor_s,table_ideal_blockable,table_ideal_slack_s,table_ideal_floor_s,first_motion_s,reaims,"
           "plate_offset_m,plate_edge_margin_m,ball_touched_static,ball_touched_shield,shield_impulse_Ns,rebound_angle_"
           "rad,"
           "ball_peak_torque_j1_Nm,ball_peak_torque_j2_Nm,ball_peak_torque_j3_Nm,volley,ball_index,interval_s\n";
    csv.precision(9);
    for (const E2eThrow& t : report.throws) {
        csv << t.index << ',' << t.distance << ',' << t.flight_time << ',' << t.outcome << ',' << e2e_fate_name(t.fate)
            << ',' << t.first_sight << ',' << t.tracked << ',' << t.committed << ',' << t.executed << ',' << t.skip
            << ',' << t.T_obs << ',' << t.T_d << ',' << t.T_p << ',' << t.T_e << ',' << t.T_t << ',' << t.overhead
            << ',' << t.slack << ',' << t.decided_after << ',' << t.moving << ',' << t.rms[0] << ',' << t.rms[1] << ','
            << t.rms[2] << ',' << t.ideal.blockable << ',' << t.ideal.slack << ',' << t.ideal.floor << ','
            << t.ideal.table_blockable << ',' << t.ideal.table_slack << ',' << t.ideal.table_floor << ','
            << t.first_motion << ',' << t.reaims << ',' << t.plate_offset << ',' << t.plate_edge_margin << ','
            << t.touched_static << ',' << t.touched_shield << ',' << t.shield_impulse << ',' << t.rebound_angle << ','
            << t.ball_peak_torque[0] << ',' << t.ball_peak_torque[1] << ',' << t.ball_peak_torque[2] << ',' << t.volley
            << ',' << t.ball_index << ',';
        if (std::isfinite(t.interval)) csv << t.interval;
        csv << '\n';
        txt << e2e_throw_line(t) << '\n';
    }
    txt << e2e_summary(report);
    return true;
}

}  // namespace parry::bench
