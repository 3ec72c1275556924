#pragma once
// Charts for the reports (`make demo`, `parry-bench e2e`, `parry-bench planners`): bar charts
// (grouped or stacked) and scatter plots drawn on a PngImage. Host-only; no plotting library,
// so the figures come out the same on every machine.
#include <string>
#include <vector>

#include "report/png_image.hpp"

namespace parry {

// One named, coloured row of values: a bar per category, or a scatter cloud.
struct ChartSeries {
    std::string name;
    Rgb color;
    std::vector<double> values;  // bar charts: one per category (NaN: no bar). Scatter: y values.
    std::vector<double> x;       // scatter only: as many as `values`
};

struct BarChart {
    std::string title;
    std::string y_label;
    std::vector<std::string> categories;  // x axis; labels are thinned when they would overlap
    std::vector<ChartSeries> bars;        // side by side in each category, or stacked
    bool stacked = false;
    // Short horizontal ticks across each category (e.g. the paper's figure, the time available);
    // drawn over the bars, listed in the legend.
    std::vector<ChartSeries> markers;
};

struct ScatterChart {
    std::string title;
    std::string x_label;
    std::string y_label;
    std::vector<ChartSeries> series;
};

// A value axis: [low, high] covering the data, ticks every `step`, both multiples of step.
struct ChartAxis {
    double low = 0.0;
    double high = 1.0;
    double step = 0.1;
};
// Round 1-2-5 ticks, about `ticks` of them; `low`/`high` are the data's range.
[[nodiscard]] ChartAxis nice_axis(double low, double high, int ticks = 6);

// Where a chart puts its plot area (pixels) and the value axes it chose: tests use it to read
// values back from the picture.
struct ChartLayout {
    int left = 0, top = 0, width = 0, height = 0;
    ChartAxis x;  // scatter only
    ChartAxis y;
    [[nodiscard]] int y_pixel(double value) const;
    [[nodiscard]] int x_pixel(double value) const;
};

[[nodiscard]] PngImage render_bar_chart(const BarChart& chart, ChartLayout* layout = nullptr);
[[nodiscard]] PngImage render_scatter_chart(const ScatterChart& chart, ChartLayout* layout = nullptr);

// A fixed palette for series 0, 1, 2, ... (distinct on white and in grey print).
[[nodiscard]] Rgb series_color(int index);

}  // namespace parry
