// The report charts: the axes cover the data on round ticks, every bar and point lands where its
// value says (read back from the pixels, not from the drawing code), and the PNG file holds
// exactly the pixels drawn (read back with libpng).
#include "report/chart.hpp"

#include <gtest/gtest.h>
#include <png.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <unistd.h>

namespace parry {
namespace {

bool same(Rgb a, Rgb b) { return a.r == b.r && a.g == b.g && a.b == b.b; }

// Columns holding `color` anywhere in the plot area, grouped into contiguous runs; for each run
// the highest and lowest row of that colour.
struct ColourRun {
    int first_column = 0, last_column = 0, top = 0, bottom = 0;
};
std::vector<ColourRun> colour_runs(const PngImage& image, const ChartLayout& layout, Rgb color) {
    std::vector<ColourRun> runs;
    bool inside = false;
    for (int x = layout.left; x < layout.left + layout.width; ++x) {
        int top = -1;
        int bottom = -1;
        for (int y = layout.top - 2; y <= layout.top + layout.height + 1; ++y) {
            if (!same(image.at(x, y), color)) continue;
            if (top < 0) top = y;
            bottom = y;
        }
        if (top < 0) {
            inside = false;
            continue;
        }
        if (!inside) runs.push_back({x, x, top, bottom});
        inside = true;
        ColourRun& run = runs.back();
        run.last_column = x;
        run.top = std::min(run.top, top);
        run.bottom = std::max(run.bottom, bottom);
    }
    return runs;
}

TEST(NiceAxis, CoversTheDataOnRoundTicks) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> exponent(-4.0, 4.0);
    for (int trial = 0; trial < 2000; ++trial) {
        const double scale = std::pow(10.0, exponent(rng));
        std::uniform_real_distribution<double> value(-scale, scale);
        const double a = value(rng);
        const double b = value(rng);
        const ChartAxis axis = nice_axis(std::min(a, b), std::max(a, b));
        ASSERT_LE(axis.low, std::min(a, b));
        ASSERT_GE(axis.high, std::max(a, b));
        const double mantissa = axis.step / std::pow(10.0, std::floor(std::log10(axis.step) + 1e-12));
        ASSERT_TRUE(std::abs(mantissa - 1) < 1e-9 || std::abs(mantissa - 2) < 1e-9 || std::abs(mantissa - 5) < 1e-9)
            << axis.step;
        const double ticks = (axis.high - axis.low) / axis.step;
        ASSERT_NEAR(ticks, std::round(ticks), 1e-6);
        ASSERT_GE(ticks, 2.0);
        ASSERT_LE(ticks, 14.0);
    }
    const ChartAxis flat = nice_axis(3.0, 3.0);
    EXPECT_LT(flat.low, 3.0);
    EXPECT_GT(flat.high, 3.0);
}

TEST(BarChart, EveryBarEndsAtItsValue) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> value(20.0, 300.0);
    BarChart chart;
    chart.title = "RMS torque";
    for (int c = 0; c < 6; ++c) chart.categories.push_back("J" + std::to_string(c + 1));
    for (int s = 0; s < 3; ++s) {
        ChartSeries series{"planner " + std::to_string(s), series_color(s), {}, {}};
        for (int c = 0; c < 6; ++c) series.values.push_back(value(rng));
        chart.bars.push_back(series);
    }
    chart.bars[1].values[2] = std::nan("");  // a missing value draws no bar
    ChartLayout layout;
    const PngImage image = render_bar_chart(chart, &layout);
    for (int s = 0; s < 3; ++s) {
        const std::vector<ColourRun> runs = colour_runs(image, layout, chart.bars[s].color);
        std::vector<double> expected;
        for (double v : chart.bars[s].values) {
            if (std::isfinite(v)) expected.push_back(v);
        }
        ASSERT_EQ(runs.size(), expected.size()) << "series " << s;
        for (std::size_t i = 0; i < runs.size(); ++i) {
            EXPECT_NEAR(runs[i].top, layout.y_pixel(expected[i]), 1) << "series " << s << " bar " << i;
            EXPECT_NEAR(runs[i].bottom, layout.y_pixel(0.0), 1);
            if (i > 0) {
                EXPECT_GT(runs[i].first_column, runs[i - 1].last_column);
            }
        }
    }
}

TEST(BarChart, StackedSegmentsAddUpAndMarkersSitAtTheirValues) {
    BarChart chart;
    chart.stacked = true;
    chart.categories = {"1", "2", "3", "4"};
    chart.bars = {{"T_d", series_color(0), {0.05, 0.08, 0.02, 0.10}, {}},
                  {"T_p", series_color(1), {0.01, 0.00, 0.03, 0.01}, {}},
                  {"T_e", series_color(2), {0.20, 0.31, 0.15, 0.25}, {}}};
    chart.markers = {{"available", Rgb{0, 0, 0}, {0.30, 0.35, 0.40, 0.28}, {}}};
    ChartLayout layout;
    const PngImage image = render_bar_chart(chart, &layout);
    const std::vector<ColourRun> top_segments = colour_runs(image, layout, chart.bars[2].color);
    ASSERT_EQ(top_segments.size(), 4u);
    for (std::size_t c = 0; c < 4; ++c) {
        const double total = chart.bars[0].values[c] + chart.bars[1].values[c] + chart.bars[2].values[c];
        const int marker = layout.y_pixel(chart.markers[0].values[c]);
        EXPECT_NEAR(top_segments[c].top, layout.y_pixel(total), 1) << c;
        EXPECT_NEAR(top_segments[c].bottom, layout.y_pixel(chart.bars[0].values[c] + chart.bars[1].values[c]), 1) << c;
        const int centre = (top_segments[c].first_column + top_segments[c].last_column) / 2;
        EXPECT_TRUE(same(image.at(centre, marker), chart.markers[0].color)) << c;
    }
}

TEST(ScatterChart, EveryPointIsWhereItsCoordinatesSay) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> distance(6.0, 12.0);
    std::uniform_real_distribution<double> slack(-0.4, 0.2);
    ScatterChart chart{"outcome", "launch distance (m)", "slack (s)", {}};
    for (int s = 0; s < 2; ++s) {
        ChartSeries series{s == 0 ? "blocked" : "hit", series_color(s + 2), {}, {}};
        for (int i = 0; i < 40; ++i) {
            series.x.push_back(distance(rng));
            series.values.push_back(slack(rng));
        }
        chart.series.push_back(series);
    }
    ChartLayout layout;
    const PngImage image = render_scatter_chart(chart, &layout);
    EXPECT_LE(layout.x.low, 6.0);
    EXPECT_GE(layout.x.high, 12.0);
    for (const ChartSeries& series : chart.series) {
        for (std::size_t i = 0; i < series.x.size(); ++i) {
            // A later point of the other series may cover this one's centre, not all of its 7x7.
            int hits = 0;
            for (int dy = -3; dy <= 3; ++dy) {
                for (int dx = -3; dx <= 3; ++dx) {
                    hits += same(image.at(layout.x_pixel(series.x[i]) + dx, layout.y_pixel(series.values[i]) + dy),
                                 series.color);
                }
            }
            EXPECT_GT(hits, 0) << series.name << " " << i;
        }
    }
}

TEST(PngImage, FileHoldsThePixelsDrawn) {
    BarChart chart{"a chart", "y", {"A", "B"}, {{"s", series_color(0), {1.0, 2.0}, {}}}, false, {}};
    const PngImage image = render_bar_chart(chart);
    char path[] = "/tmp/parry-chart-XXXXXX";
    const int fd = mkstemp(path);
    ASSERT_GE(fd, 0);
    close(fd);
    std::string error;
    ASSERT_TRUE(image.write(path, error)) << error;

    png_image read{};
    read.version = PNG_IMAGE_VERSION;
    ASSERT_TRUE(png_image_begin_read_from_file(&read, path)) << read.message;
    read.format = PNG_FORMAT_RGB;
    std::vector<png_byte> pixels(PNG_IMAGE_SIZE(read));
    ASSERT_TRUE(png_image_finish_read(&read, nullptr, pixels.data(), 0, nullptr)) << read.message;
    std::remove(path);
    ASSERT_EQ(static_cast<int>(read.width), image.width());
    ASSERT_EQ(static_cast<int>(read.height), image.height());
    for (int y = 0; y < image.height(); ++y) {
        for (int x = 0; x < image.width(); ++x) {
            const png_byte* p = &pixels[static_cast<std::size_t>(3 * (y * image.width() + x))];
            ASSERT_TRUE(same(image.at(x, y), Rgb{p[0], p[1], p[2]})) << x << "," << y;
        }
    }
}

TEST(PngImage, UnwritablePathIsAnErrorNamingIt) {
    const PngImage image(4, 4, Rgb{});
    std::string error;
    EXPECT_FALSE(image.write("/nonexistent-dir/x.png", error));
    EXPECT_NE(error.find("/nonexistent-dir/x.png"), std::string::npos) << error;
}

}  // namespace
}  // namespace parry
