#include "table/table_coverage.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

#include "parry/table_loader.hpp"
#include "report/png_image.hpp"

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
        CellCoverage& face = coverage.per_face[static_cast<std::size_t>(
            coverage.outer.face_of_cell(static_cast<std::int32_t>(outer_cell)))];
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

bool write_coverage_png(const TableCoverage& coverage, const std::string& path, std::string& error) {
    constexpr int kCell = 28, kGap = 44, kTitle = 40, kLegend = 60;
    const DomeGrid& grid = coverage.outer;
    struct Panel {
        int face, columns, rows;
        bool transpose;  // true: u runs down the rows
    };
    std::vector<Panel> panels;
    for (int f = 0; f < kFaceCount; ++f) {
        if (!grid.face_is_cut(f)) continue;
        // Keep world z vertical: for x and y faces z is one of (u, v).
        const bool z_is_u = face_u_axis(f) == 2;
        panels.push_back(Panel{f, z_is_u ? grid.nv[f] : grid.nu[f], z_is_u ? grid.nu[f] : grid.nv[f], z_is_u});
    }
    int width = kGap, height = 0;
    for (const Panel& p : panels) {
        width += p.columns * kCell + kGap;
        height = std::max(height, p.rows * kCell);
    }
    width = std::max(width, 420);
    PngImage image(width, kTitle + height + kGap + kLegend, Rgb{255, 255, 255});
    const Rgb ink{20, 20, 20};
    image.draw_text(kGap, 10, "reachable tunnels per outer cell", 2, ink);
    int left = kGap;
    for (const Panel& p : panels) {
        const int top = kTitle + (height - p.rows * kCell);
        for (int iu = 0; iu < grid.nu[p.face]; ++iu) {
            for (int iv = 0; iv < grid.nv[p.face]; ++iv) {
                const std::size_t cell = static_cast<std::size_t>(grid.first_cell[p.face] + iu * grid.nv[p.face] + iv);
                const double share = coverage.per_outer_cell[cell].reachable_fraction();
                const int column = p.transpose ? iv : iu;
                const int row_from_bottom = p.transpose ? iu : iv;
                const Rgb color = std::isnan(share) ? Rgb{190, 190, 190} : heat_color(share);
                image.fill_rect(left + column * kCell + 1, top + (p.rows - 1 - row_from_bottom) * kCell + 1, kCell - 2,
                                kCell - 2, color);
            }
        }
        const CellCoverage& face = coverage.per_face[static_cast<std::size_t>(p.face)];
        char label[64];
        std::snprintf(label, sizeof label, "%s %.0f%%", face_name(p.face), 100.0 * face.reachable_fraction());
        image.draw_text(left, kTitle + height + 8, label, 2, ink);
        // Which world axes run across and up this panel.
        static constexpr const char* kAxis = "xyz";
        const int across = p.transpose ? face_v_axis(p.face) : face_u_axis(p.face);
        const int up = p.transpose ? face_u_axis(p.face) : face_v_axis(p.face);
        std::snprintf(label, sizeof label, "h:%c v:%c", kAxis[across], kAxis[up]);
        image.draw_text(left, kTitle + height + 26, label, 1, ink);
        left += p.columns * kCell + kGap;
    }
    const int legend_top = kTitle + height + kGap;
    for (int i = 0; i <= 100; ++i) image.fill_rect(kGap + 3 * i, legend_top, 3, 14, heat_color(i / 100.0));
    image.draw_text(kGap, legend_top + 20, "0%", 2, ink);
    image.draw_text(kGap + 300 - PngImage::text_width("100%", 2), legend_top + 20, "100%", 2, ink);
    image.fill_rect(kGap + 330, legend_top, 14, 14, Rgb{190, 190, 190});
    image.draw_text(kGap + 350, legend_top, "pinched", 2, ink);
    return image.write(path, error);
}

}  // namespace parry
