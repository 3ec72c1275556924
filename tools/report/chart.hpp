#pragma once
// Charts for the reports (`make demo`, `parry-bench e2e`, `parry-bench planners`, `parry-table
// inspect --png`), drawn by gnuplot (Debian's gnuplot-nox). A chart is described here (series,
// labels with units, a title naming the run, the paper's reference), written as a gnuplot script
// with its numbers inline, and drawn by a gnuplot child process. gnuplot rather than matplotlib:
// one small package instead of a Python stack, ~20 ms to start, and its pngcairo and svg
// terminals give antialiased PNG and vector SVG from the same script. Host-only.
//
// The numbers come from the report the tool also writes as CSV; the script is a temporary file,
// so the CSV stays the only file holding them.
#include <string>
#include <vector>

namespace parry {

// One named row of values: a bar per category, or a marker per category.
struct ChartSeries {
    std::string name;
    std::vector<double> values;  // one per category; NaN: nothing drawn there
    std::string color;           // "#rrggbb"; empty: the chart's palette, by position
};

struct BarChart {
    std::string title;
    std::string run;  // the run the numbers come from (protocol, seed, commit): the title's second line
    std::string x_label;
    std::string y_label;                  // with its unit
    std::string reference;                // the paper's figure or table the chart compares with: the title's third line
    std::vector<std::string> categories;  // x axis; labels are thinned when there are many
    std::vector<ChartSeries> bars;        // side by side in each category, or stacked
    bool stacked = false;
    // Short horizontal lines across each category (e.g. the paper's figure, the time available),
    // drawn over the bars and listed in the key.
    std::vector<ChartSeries> markers;
};

// One grid of cells coloured by a share in [0, 1]; NaN cells are grey (`HeatMap::missing`).
struct HeatMapPanel {
    std::string title;
    std::string x_label;
    std::string y_label;
    int columns = 0;
    int rows = 0;
    std::vector<double> values;  // rows x columns, row 0 at the bottom
};

struct HeatMap {
    std::string title;
    std::string run;
    std::string value_label;           // the colour bar's label, with its unit
    std::string missing;               // what a grey cell means
    std::vector<HeatMapPanel> panels;  // side by side
};

// Where a chart goes: ".svg" writes SVG, anything else PNG.
struct ChartFile {
    std::string path;
    int width = 1100;
    int height = 600;
};

[[nodiscard]] std::string gnuplot_script(const BarChart& chart, const ChartFile& file);
[[nodiscard]] std::string gnuplot_script(const HeatMap& map, const ChartFile& file);
// A gnuplot string literal that reads back as `text` (control characters become spaces).
[[nodiscard]] std::string gnuplot_quote(const std::string& text);

// Runs gnuplot on `script`. False with `error` saying why: gnuplot is not installed (and how to
// install it), or what gnuplot reported.
[[nodiscard]] bool draw_chart(const std::string& script, std::string& error);

// The file ending of the reports' charts: "png", or "svg" with PARRY_CHART_FORMAT=svg. False with
// `error` set for any other value of PARRY_CHART_FORMAT.
[[nodiscard]] bool report_chart_extension(std::string& extension, std::string& error);

// A report's charts, each to be written as `stem`.png (or .svg: report_chart_extension).
struct ReportChart {
    std::string stem;
    BarChart chart;
};
// Draws every chart, the messages prefixed with `tool`: "TOOL: chart FILE" on stdout for each one
// drawn, "TOOL: chart FILE skipped: why" on stderr for each one not. The report goes on either way.
void draw_report_charts(const std::vector<ReportChart>& charts, const std::string& tool);

// `git rev-parse --short HEAD` of the working directory, for chart titles; "unknown" outside a
// git checkout or without git.
[[nodiscard]] std::string source_commit();

}  // namespace parry
