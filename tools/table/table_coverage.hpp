#pragma once
// What a table covers, per outer dome face and per outer cell: the numbers `parry-table inspect`
// prints and the heat-map it draws.
#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "parry/dome.hpp"
#include "report/chart.hpp"
#include "table/table_file.hpp"

namespace parry {

struct CellCoverage {
    std::size_t tunnels = 0;    // inner cells paired with this outer cell
    std::size_t pinched = 0;    // of those, tunnels no ball can fly through
    std::size_t reachable = 0;  // of those, tunnels with a trajectory
    [[nodiscard]] std::size_t open() const { return tunnels - pinched; }
    // Share of the open tunnels the table answers; NaN when none is open.
    [[nodiscard]] double reachable_fraction() const;
};

struct TableCoverage {
    DomeGrid outer;
    DomeGrid inner;
    std::vector<CellCoverage> per_outer_cell;
    std::array<CellCoverage, kFaceCount> per_face{};
    CellCoverage total;
    std::array<std::size_t, 8> by_reason{};  // index = table::Unreachable value
    std::size_t unique_trajectories = 0;
    double min_duration = 0.0, mean_duration = 0.0, max_duration = 0.0;  // s
};

[[nodiscard]] TableCoverage table_coverage(const TableContent& content);

// The heat-map `parry-table inspect --png` draws: one panel per cut outer face; each cell coloured
// by the share of its open tunnels that are reachable (grey: every tunnel pinched). Vertical is
// world z where the face spans it. The caller names the run (`HeatMap::run`).
[[nodiscard]] HeatMap coverage_heat_map(const TableCoverage& coverage);

}  // namespace parry
