// The report's figures (e2e_report.hpp): outcome against launch distance, the time budget of
// every throw, RMS joint torque against the paper's; for volleys, the block rate against the
// ball's index and against the interval to the previous ball, each beside its ceiling.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>

#include "bench/e2e_report.hpp"
#include "report/chart.hpp"

namespace parry::bench {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Stacked counts of each fate per metre of launch distance.
BarChart outcome_chart(const E2eReport& report) {
    BarChart chart;
    chart.title = "Outcome against launch distance";
    chart.run = report.title;
    chart.x_label = "launch distance (m)";
    chart.y_label = "throws";
    chart.stacked = true;
    double lo = 1e9, hi = -1e9;
    for (const E2eThrow& t : report.throws) {
        lo = std::min(lo, t.distance);
        hi = std::max(hi, t.distance);
    }
    if (hi < lo) return chart;
    const double bin = hi - lo > 4.0 ? 1.0 : 0.5;  // m
    lo = bin * std::floor(lo / bin);
    const int bins = static_cast<int>(std::floor((hi - lo) / bin)) + 1;
    for (int b = 0; b < bins; ++b) {
        char label[32];
        std::snprintf(label, sizeof label, "%g-%g", lo + b * bin, lo + (b + 1) * bin);
        chart.categories.push_back(label);
    }
    std::map<E2eFate, std::vector<double>> counts;
    for (const E2eThrow& t : report.throws) {
        std::vector<double>& c = counts[t.fate];
        c.resize(chart.categories.size(), 0.0);
        c[static_cast<std::size_t>(std::floor((t.distance - lo) / bin))] += 1.0;
    }
    for (const auto& [fate, values] : counts) chart.bars.push_back({e2e_fate_name(fate), values, ""});
    return chart;
}

// Per throw: perception, planning, execution and overhead stacked; the time the ball left.
BarChart budget_chart(const E2eReport& report) {
    BarChart chart;
    chart.title = "Time budget per executed intercept";
    chart.run = report.title;
    chart.x_label = "throw index";
    chart.y_label = "time (ms)";
    chart.reference = "paper: 82.9 ms perception + 212 ms + 50 ms overhead (red)";
    chart.stacked = true;
    // T_e is parryd's eq. (1) execution time, the controller's lag included; the overhead without
    // that lag (the table's figure has it) so the stack counts it once.
    const char* names[] = {"T_obs first sight to commit", "T_d observation age", "T_p query",
                           "T_e block time + controller lag", "overhead: commit to first setpoint"};
    for (const char* name : names) chart.bars.push_back({name, {}, ""});
    ChartSeries available{"time available (first sight to shield)", {}, "#000000"};
    ChartSeries paper{"paper: 82.9 + 212 + 50 ms", {}, "#c80000"};
    ChartSeries ideal{"ideal controller: first sight to shield in place", {}, "#009600"};
    auto ms = [](double s) { return s >= 0.0 ? 1000.0 * s : kNaN; };
    for (const E2eThrow& t : report.throws) {
        if (!t.executed) continue;  // the others have no T_e (e2e.csv says why)
        chart.categories.push_back(std::to_string(t.index));
        const double values[5] = {t.T_obs, t.T_d, t.T_p, t.T_e,
                                  t.overhead >= 0.0 ? std::max(t.overhead - report.control_lag, 0.0) : -1.0};
        for (int k = 0; k < 5; ++k) chart.bars[static_cast<std::size_t>(k)].values.push_back(ms(values[k]));
        available.values.push_back(t.T_t >= 0.0 ? ms(t.T_t + std::max(t.T_obs, 0.0)) : kNaN);
        paper.values.push_back(82.9 + 212.0 + 50.0);
        ideal.values.push_back(report.has_ideal ? ms(t.ideal.floor) : kNaN);
    }
    chart.markers = {available, paper};
    if (report.has_ideal) chart.markers.push_back(ideal);
    return chart;
}

// Mean RMS torque of joints 1-3 while moving, against the paper's INSAT and RRT-Connect.
BarChart torque_chart(const E2eReport& report) {
    BarChart chart;
    chart.title = "RMS joint torque while moving";
    chart.run = report.title;
    chart.x_label = "joint";
    chart.y_label = "RMS torque (Nm)";
    chart.reference = "paper: Table II, RMS joint torque of INSAT and RRT-Connect";
    chart.categories = {"J1", "J2", "J3"};
    std::vector<double> ours(3, 0.0);
    int moved = 0;
    for (const E2eThrow& t : report.throws) {
        if (t.moving <= 0.0) continue;
        ++moved;
        for (int j = 0; j < 3; ++j) ours[static_cast<std::size_t>(j)] += t.rms[j];
    }
    for (double& v : ours) v = moved > 0 ? v / moved : kNaN;
    chart.bars = {{"parry (this run)", ours, ""},
                  {"paper INSAT", {11.0, 24.5, 16.2}, ""},
                  {"paper RRT-Connect", {102.0, 130.0, 43.6}, ""}};
    return chart;
}

// Blocked % (and the ceiling's) per row; NaN where a row has no balls.
// The counts go into the category labels when there are few (ball indices); e2e.txt has them all.
BarChart block_rate_chart(const E2eReport& report, const std::vector<BlockRateRow>& rows, const char* title,
                          const char* x_label, bool counts_in_labels) {
    BarChart chart;
    chart.title = title;
    chart.run = report.title;
    chart.x_label = x_label;
    chart.y_label = "balls blocked (%)";
    ChartSeries measured{"blocked (the referee)", {}, ""};
    ChartSeries ceiling{"ceiling: ideal controller, greedy in arrival order", {}, ""};
    for (const BlockRateRow& r : rows) {
        chart.categories.push_back(counts_in_labels ? r.label + " (" + std::to_string(r.balls) + ")" : r.label);
        measured.values.push_back(r.balls > 0 ? 100.0 * r.blocked / r.balls : kNaN);
        ceiling.values.push_back(r.balls > 0 ? 100.0 * r.ceiling / r.balls : kNaN);
    }
    chart.bars = {measured};
    if (report.has_ideal) chart.bars.push_back(ceiling);
    return chart;
}

}  // namespace

void write_e2e_charts(const std::string& dir, const E2eReport& report) {
    std::vector<ReportChart> charts = {{dir + "/outcome-vs-distance", outcome_chart(report)},
                                       {dir + "/time-budget", budget_chart(report)},
                                       {dir + "/rms-torque", torque_chart(report)}};
    if (report.volley_size > 1) {
        charts.push_back(
            {dir + "/block-rate-vs-ball-index", block_rate_chart(report, block_rate_by_ball_index(report),
                                                                 "Block rate against the ball's index in its volley",
                                                                 "ball index, 0-based in launch order (balls)", true)});
        charts.push_back({dir + "/block-rate-vs-interval",
                          block_rate_chart(report, block_rate_by_interval(report),
                                           "Block rate against the interval to the previous ball",
                                           "interval to the previous launch of the volley (s)", false)});
    }
    draw_report_charts(charts, "e2e");
}

}  // namespace parry::bench
