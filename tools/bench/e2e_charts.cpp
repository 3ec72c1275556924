// The report's figures (e2e_report.hpp): outcome against launch distance, the time budget of
// every throw, RMS joint torque against the paper's.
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

bool save(const PngImage& image, const std::string& path, std::string& error) { return image.write(path, error); }

// Stacked counts of each fate per metre of launch distance.
PngImage outcome_chart(const E2eReport& report) {
    BarChart chart;
    chart.title = "Outcome against launch distance";
    chart.y_label = "throws";
    chart.stacked = true;
    double lo = 1e9, hi = -1e9;
    for (const E2eThrow& t : report.throws) {
        lo = std::min(lo, t.distance);
        hi = std::max(hi, t.distance);
    }
    if (hi < lo) return render_bar_chart(chart);
    const double bin = hi - lo > 4.0 ? 1.0 : 0.5;  // m
    lo = bin * std::floor(lo / bin);
    const int bins = static_cast<int>(std::floor((hi - lo) / bin)) + 1;
    for (int b = 0; b < bins; ++b) {
        char label[32];
        std::snprintf(label, sizeof label, "%g-%g m", lo + b * bin, lo + (b + 1) * bin);
        chart.categories.push_back(label);
    }
    std::map<E2eFate, std::vector<double>> counts;
    for (const E2eThrow& t : report.throws) {
        std::vector<double>& c = counts[t.fate];
        c.resize(chart.categories.size(), 0.0);
        c[static_cast<std::size_t>(std::floor((t.distance - lo) / bin))] += 1.0;
    }
    int color = 0;
    for (const auto& [fate, values] : counts) {
        chart.bars.push_back({e2e_fate_name(fate), series_color(color++), values, {}});
    }
    return render_bar_chart(chart);
}

// Per throw: perception, planning, execution and overhead stacked; the time the ball left.
PngImage budget_chart(const E2eReport& report) {
    BarChart chart;
    chart.title = "Time budget per executed intercept (throw index)";
    chart.y_label = "ms";
    chart.stacked = true;
    // T_e is parryd's eq. (1) execution time, the controller's lag included; the overhead without
    // that lag (the table's figure has it) so the stack counts it once.
    const char* names[] = {"T_obs first sight to commit", "T_d observation age", "T_p query",
                           "T_e block time + controller lag", "overhead: commit to first setpoint"};
    for (int k = 0; k < 5; ++k) chart.bars.push_back({names[k], series_color(k), {}, {}});
    ChartSeries available{"time available (first sight to shield)", Rgb{0, 0, 0}, {}, {}};
    ChartSeries paper{"paper: 82.9 + 212 + 50 ms", Rgb{200, 0, 0}, {}, {}};
    auto ms = [](double s) { return s >= 0.0 ? 1000.0 * s : kNaN; };
    for (const E2eThrow& t : report.throws) {
        if (!t.executed) continue;  // the others have no T_e (e2e.csv says why)
        chart.categories.push_back(std::to_string(t.index));
        const double values[5] = {t.T_obs, t.T_d, t.T_p, t.T_e,
                                  t.overhead >= 0.0 ? std::max(t.overhead - report.control_lag, 0.0) : -1.0};
        for (int k = 0; k < 5; ++k) chart.bars[static_cast<std::size_t>(k)].values.push_back(ms(values[k]));
        available.values.push_back(t.T_t >= 0.0 ? ms(t.T_t + std::max(t.T_obs, 0.0)) : kNaN);
        paper.values.push_back(82.9 + 212.0 + 50.0);
    }
    chart.markers = {available, paper};
    return render_bar_chart(chart);
}

// Mean RMS torque of joints 1-3 while moving, against the paper's INSAT and RRT-Connect.
PngImage torque_chart(const E2eReport& report) {
    BarChart chart;
    chart.title = "RMS joint torque while moving";
    chart.y_label = "Nm";
    chart.categories = {"J1", "J2", "J3"};
    std::vector<double> ours(3, 0.0);
    int moved = 0;
    for (const E2eThrow& t : report.throws) {
        if (t.moving <= 0.0) continue;
        ++moved;
        for (int j = 0; j < 3; ++j) ours[static_cast<std::size_t>(j)] += t.rms[j];
    }
    for (double& v : ours) v = moved > 0 ? v / moved : kNaN;
    chart.bars = {{"parry (this run)", series_color(0), ours, {}},
                  {"paper INSAT", series_color(1), {11.0, 24.5, 16.2}, {}},
                  {"paper RRT-Connect", series_color(2), {102.0, 130.0, 43.6}, {}}};
    return render_bar_chart(chart);
}

}  // namespace

bool write_e2e_charts(const std::string& dir, const E2eReport& report, std::string& error) {
    return save(outcome_chart(report), dir + "/outcome-vs-distance.png", error) &&
           save(budget_chart(report), dir + "/time-budget.png", error) &&
           save(torque_chart(report), dir + "/rms-torque.png", error);
}

}  // namespace parry::bench
