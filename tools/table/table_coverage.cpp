#include "table/table_coverage.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

#include "parry/table_loader.hpp"

namespace parry {

double CellCoverage::reachable_fraction() const {
    return open() == 0 ? std::nan("") : static_cast<double>(reachable) / static_cast<double>(open());
}

TableCoverage table_coverage(const TableContent& content) {
    TableCoverage coverage;
    coverage.outer = make_dome_grid(content.dome.outer);
    coverage.inner = make_dome_grid(content.dome.inner);
    coverage.per_outer_cell.resize(static_cast<std::size_t>(coverage.outer.cell_count));
    const std::size_t inner_count = static_cast<std::size_t>(coverage.inner.cell_count);
    double duration_sum = 0.0;
    std::size_t feasible = 0;
    std::set<std::vector<double>> distinct;
    for (std::size_t t = 0; t < content.tunnel_count(); ++t) {
        const std::size_t outer_cell = t / inner_count;
        CellCoverage& cell = coverage.per_outer_cell[outer_cell];
        CellCoverage& face =
            coverage
                .per_face[static_cast<std::size_t>(coverage.outer.face_of_cell(static_cast<std::int32_t>(outer_cell)))];
        for (CellCoverage* c : {&cell, &face, &coverage.total}) ++c->tunnels;
        const auto& trajectory = content.tunnel_trajectory[t];
        if (trajectory) {
            for (CellCoverage* c : {&cell, &face, &coverage.total}) ++c->reachable;
            const double d = trajectory->duration;
            coverage.min_duration = feasible == 0 ? d : std::min(coverage.min_duration, d);
            coverage.max_duration = std::max(coverage.max_duration, d);
            duration_sum += d;
            ++feasible;
            std::vector<double> key(trajectory->goal.data(), trajectory->goal.data() + kJointCount);
            key.push_back(d);
            distinct.insert(key);
            continue;
        }
        const auto reason = static_cast<table::Unreachable>(content.tunnel_reason[t] & 0xFFu);
        ++coverage.by_reason[static_cast<std::size_t>(reason) & 7u];
        if (reason == table::Unreachable::kPinched) {
            for (CellCoverage* c : {&cell, &face, &coverage.total}) ++c->pinched;
        }
    }
    coverage.mean_duration = feasible > 0 ? duration_sum / static_cast<double>(feasible) : 0.0;
    coverage.unique_trajectories = distinct.size();
    return coverage;
}

HeatMap coverage_heat_map(const TableCoverage& coverage) {
    HeatMap map;
    map.title = "Reachable tunnels per outer cell";
    map.value_label = "reachable open tunnels (%)";
    map.missing = "every tunnel of the cell pinched";
    const DomeGrid& grid = coverage.outer;
    static constexpr const char* kAxis = "xyz";
    for (int f = 0; f < kFaceCount; ++f) {
        if (!grid.face_is_cut(f)) continue;
        // Keep world z vertical: for x and y faces z is one of (u, v).
        const bool transpose = face_u_axis(f) == 2;
        HeatMapPanel panel;
        const CellCoverage& face = coverage.per_face[static_cast<std::size_t>(f)];
        char title[64];
        std::snprintf(title, sizeof title, "%s: %.0f %%", face_name(f), 100.0 * face.reachable_fraction());
        panel.title = title;
        panel.x_label = std::string("cell along ") + kAxis[transpose ? face_v_axis(f) : face_u_axis(f)];
        panel.y_label = std::string("cell along ") + kAxis[transpose ? face_u_axis(f) : face_v_axis(f)];
        panel.columns = transpose ? grid.nv[f] : grid.nu[f];
        panel.rows = transpose ? grid.nu[f] : grid.nv[f];
        panel.values.assign(static_cast<std::size_t>(panel.columns * panel.rows), std::nan(""));
        for (int iu = 0; iu < grid.nu[f]; ++iu) {
            for (int iv = 0; iv < grid.nv[f]; ++iv) {
                const std::size_t cell = static_cast<std::size_t>(grid.first_cell[f] + iu * grid.nv[f] + iv);
                const int column = transpose ? iv : iu;
                const int row = transpose ? iu : iv;
                panel.values[static_cast<std::size_t>(row * panel.columns + column)] =
                    coverage.per_outer_cell[cell].reachable_fraction();
            }
        }
        map.panels.push_back(panel);
    }
    return map;
}

}  // namespace parry
