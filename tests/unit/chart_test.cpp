// The report charts: the script handed to gnuplot carries every series value, label and title
// as given (read back from the script's data block and quoted strings), gnuplot turns it into a
// PNG or SVG of the size asked for (read from the file's header), and a missing gnuplot or a bad
// output path is an error that says so. The tests that run gnuplot skip when it is not installed.
// No pixel is compared: the drawing is gnuplot's.
#include "report/chart.hpp"

#include <gtest/gtest.h>
#include <png.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "report/png_image.hpp"

namespace parry {
namespace {

// The rows of the data block `name` of a script, each split into numbers (NaN as written).
std::vector<std::vector<double>> data_block(const std::string& script, const std::string& name) {
    std::vector<std::vector<double>> rows;
    const std::size_t start = script.find(name + " << EOD\n");
    if (start == std::string::npos) return rows;
    std::istringstream lines(script.substr(script.find('\n', start) + 1));
    std::string line;
    while (std::getline(lines, line) && line != "EOD") {
        std::istringstream fields(line);
        std::vector<double> row;
        std::string field;
        while (fields >> field) row.push_back(field == "NaN" ? std::nan("") : std::stod(field));
        rows.push_back(row);
    }
    return rows;
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

std::string temporary_path(const std::string& ending) {
    std::string path = "/tmp/parry-chart-test-XXXXXX" + ending;
    const int fd = mkstemps(path.data(), static_cast<int>(ending.size()));
    if (fd >= 0) close(fd);
    return path;
}

std::string slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
}

struct PngSize {
    bool valid = false;
    std::uint32_t width = 0, height = 0;
};
// The PNG signature and the IHDR chunk that must follow it.
PngSize png_size(const std::string& bytes) {
    static const std::string kSignature = "\x89PNG\r\n\x1a\n";
    PngSize size;
    if (bytes.size() < 24 || bytes.compare(0, 8, kSignature) != 0 || bytes.compare(12, 4, "IHDR") != 0) return size;
    auto be32 = [&](std::size_t at) {
        std::uint32_t v = 0;
        for (std::size_t i = 0; i < 4; ++i) v = (v << 8) | static_cast<unsigned char>(bytes[at + i]);
        return v;
    };
    return {true, be32(16), be32(20)};
}

// Draws `script`; skips the test when gnuplot is not installed.
#define DRAW_OR_SKIP(script)                                                           \
    do {                                                                               \
        std::string draw_error;                                                        \
        if (!draw_chart(script, draw_error)) {                                         \
            if (contains(draw_error, "gnuplot not found")) GTEST_SKIP() << draw_error; \
            FAIL() << draw_error;                                                      \
        }                                                                              \
    } while (false)

BarChart budget_like_chart() {
    BarChart chart;
    chart.title = "Time budget against the paper's";
    chart.run = "20 throws, hardware protocol, seed 1, commit abc1234";
    chart.x_label = "throw index";
    chart.y_label = "time (ms)";
    chart.reference = "paper: Table I";
    chart.stacked = true;
    chart.categories = {"1", "2", "3", "4"};
    chart.bars = {
        {"T_d", {50, 80, 20, 100}, ""}, {"T_p", {1, std::nan(""), 3, 1}, ""}, {"T_e", {200, 310, 150, 250}, ""}};
    chart.markers = {{"eq1-skip against", {300, 350, 400, 280}, "#000000"}};
    return chart;
}

TEST(GnuplotQuote, ReadsBackAsWrittenAndExpandsNothing) {
    EXPECT_EQ(gnuplot_quote("against"), "'against'");
    EXPECT_EQ(gnuplot_quote("it's"), "'it''s'");
    EXPECT_EQ(gnuplot_quote("a \"b\" $c `d` \\n"), "'a \"b\" $c `d` \\n'");
    EXPECT_EQ(gnuplot_quote("two\nlines"), "'two lines'");
}

TEST(BarChartScript, CarriesEverySeriesValueInOrder) {
    const BarChart chart = budget_like_chart();
    const std::string script = gnuplot_script(chart, ChartFile{"/tmp/x.png"});
    const std::vector<std::vector<double>> rows = data_block(script, "$data");
    ASSERT_EQ(rows.size(), chart.categories.size());
    for (std::size_t c = 0; c < rows.size(); ++c) {
        ASSERT_EQ(rows[c].size(), chart.bars.size() + chart.markers.size()) << c;
        for (std::size_t s = 0; s < chart.bars.size(); ++s) {
            const double want = chart.bars[s].values[c];
            if (std::isnan(want)) {
                EXPECT_TRUE(std::isnan(rows[c][s])) << c << "," << s;
            } else {
                EXPECT_DOUBLE_EQ(rows[c][s], want) << c << "," << s;
            }
        }
        EXPECT_DOUBLE_EQ(rows[c].back(), chart.markers[0].values[c]) << c;
    }
    EXPECT_TRUE(contains(script, "rowstacked"));
    EXPECT_TRUE(contains(script, "using ($0-0.45):4:(0.9):(0) title 'eq1-skip against' with vectors"));  // column 4
}

TEST(BarChartScript, CarriesTheLabelsTitleRunAndReference) {
    const BarChart chart = budget_like_chart();
    const std::string script = gnuplot_script(chart, ChartFile{"/tmp/x.png", 800, 500});
    EXPECT_TRUE(contains(script, "set terminal pngcairo noenhanced size 800,500"));  // T_d stays T_d
    EXPECT_TRUE(contains(script, "set output '/tmp/x.png'"));
    EXPECT_TRUE(contains(
        script, "set title 'Time budget against the paper''s'.\"\\n\".'" + chart.run + "'.\"\\n\".'paper: Table I'\n"));
    EXPECT_TRUE(contains(script, "set xlabel 'throw index'"));
    EXPECT_TRUE(contains(script, "set ylabel 'time (ms)'"));
    for (const ChartSeries& s : chart.bars) EXPECT_TRUE(contains(script, "title '" + s.name + "'")) << s.name;
    EXPECT_TRUE(contains(script, "with vectors nohead lw 3 lc rgb '#000000'"));
    EXPECT_TRUE(contains(script, "set xtics nomirror ('1' 0, '2' 1, '3' 2, '4' 3)"));
}

TEST(BarChartScript, GroupedBarsAndThinnedLabels) {
    BarChart chart;
    chart.title = "many";
    ChartSeries series{"s", {}, ""};
    for (int c = 0; c < 200; ++c) {
        chart.categories.push_back(std::to_string(c));
        series.values.push_back(c);
    }
    chart.bars = {series};
    const std::string script = gnuplot_script(chart, ChartFile{"/tmp/x.png"});
    EXPECT_TRUE(contains(script, "clustered"));
    EXPECT_EQ(data_block(script, "$data").size(), 200u);
    const std::string tics =
        script.substr(script.find("set xtics"), script.find('\n', script.find("set xtics")) - script.find("set xtics"));
    int labels = 0;
    for (std::size_t at = tics.find('\''); at != std::string::npos; at = tics.find('\'', at + 1)) ++labels;
    EXPECT_LE(labels / 2, 30) << tics;
    EXPECT_TRUE(contains(tics, "'0' 0"));
}

TEST(BarChartScript, SvgWhenThePathSaysSo) {
    EXPECT_TRUE(contains(gnuplot_script(budget_like_chart(), ChartFile{"/tmp/x.svg"}), "set terminal svg noenhanced"));
}

TEST(HeatMapScript, CarriesEveryPanelInPercent) {
    HeatMap map;
    map.title = "Reachable tunnels per outer cell";
    map.value_label = "reachable (%)";
    map.missing = "pinched";
    map.panels = {{"+x: 50 %", "cell along y", "cell along z", 3, 2, {0.1, 0.5, std::nan(""), 0.9, 1.0, 0.7}},
                  {"-y: 20 %", "cell along x", "cell along z", 1, 2, {0.2, 0.3}}};
    const std::string script = gnuplot_script(map, ChartFile{"/tmp/x.png"});
    for (std::size_t p = 0; p < map.panels.size(); ++p) {
        const HeatMapPanel& panel = map.panels[p];
        const std::vector<std::vector<double>> rows = data_block(script, "$panel" + std::to_string(p));
        ASSERT_EQ(rows.size(), static_cast<std::size_t>(panel.rows)) << p;
        for (int r = 0; r < panel.rows; ++r) {
            ASSERT_EQ(rows[static_cast<std::size_t>(r)].size(), static_cast<std::size_t>(panel.columns));
            for (int c = 0; c < panel.columns; ++c) {
                const double want = panel.values[static_cast<std::size_t>(r * panel.columns + c)];
                const double got = rows[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)];
                if (std::isnan(want)) {
                    EXPECT_TRUE(std::isnan(got));
                } else {
                    EXPECT_NEAR(got, 100.0 * want, 1e-9);
                }
            }
        }
        EXPECT_TRUE(contains(script, "set title '" + panel.title + "'"));
        EXPECT_TRUE(contains(script, "set xlabel '" + panel.x_label + "'"));
    }
    EXPECT_TRUE(contains(script, "multiplot layout 1,2"));
    EXPECT_TRUE(contains(script, "'grey: pinched'"));
}

TEST(DrawChart, PngOfTheSizeAsked) {
    const std::string path = temporary_path(".png");
    DRAW_OR_SKIP(gnuplot_script(budget_like_chart(), ChartFile{path, 640, 360}));
    const PngSize size = png_size(slurp(path));
    std::remove(path.c_str());
    ASSERT_TRUE(size.valid);
    EXPECT_EQ(size.width, 640u);
    EXPECT_EQ(size.height, 360u);
}

TEST(DrawChart, SvgDocument) {
    const std::string path = temporary_path(".svg");
    DRAW_OR_SKIP(gnuplot_script(budget_like_chart(), ChartFile{path}));
    const std::string svg = slurp(path);
    std::remove(path.c_str());
    EXPECT_TRUE(svg.rfind("<?xml", 0) == 0 || svg.rfind("<svg", 0) == 0) << svg.substr(0, 80);
    EXPECT_TRUE(contains(svg, "</svg>"));
    EXPECT_TRUE(contains(svg, "eq1-skip against"));
}

TEST(DrawChart, HeatMapAndEmptyChartAreImagesToo) {
    HeatMap map;
    map.title = "coverage";
    map.panels = {{"+x", "u", "v", 2, 2, {0.0, 0.5, std::nan(""), 1.0}}};
    const std::string path = temporary_path(".png");
    DRAW_OR_SKIP(gnuplot_script(map, ChartFile{path, 500, 400}));
    PngSize size = png_size(slurp(path));
    EXPECT_TRUE(size.valid && size.width == 500u && size.height == 400u);
    BarChart empty;
    empty.title = "no throws";
    DRAW_OR_SKIP(gnuplot_script(empty, ChartFile{path, 300, 200}));
    size = png_size(slurp(path));
    std::remove(path.c_str());
    EXPECT_TRUE(size.valid && size.width == 300u && size.height == 200u);
}

TEST(DrawChart, UnwritableOutputIsGnuplotsError) {
    std::string error;
    const std::string script = gnuplot_script(budget_like_chart(), ChartFile{"/nonexistent-dir/x.png"});
    if (draw_chart(script, error)) FAIL() << "drew into a missing folder";
    if (contains(error, "gnuplot not found")) GTEST_SKIP() << error;
    EXPECT_TRUE(contains(error, "gnuplot failed")) << error;
    EXPECT_TRUE(contains(error, "cannot open file")) << error;
}

TEST(DrawChart, MissingGnuplotSaysHowToInstallIt) {
    const char* saved = std::getenv("PATH");
    const std::string path = saved != nullptr ? saved : "";
    setenv("PATH", "/nonexistent-dir", 1);
    std::string error;
    const bool drawn = draw_chart(gnuplot_script(budget_like_chart(), ChartFile{"/tmp/never.png"}), error);
    setenv("PATH", path.c_str(), 1);
    EXPECT_FALSE(drawn);
    EXPECT_EQ(error, "gnuplot not found (apt-get install gnuplot-nox)");
}

TEST(ReportChartExtension, PngUnlessSvgIsAsked) {
    std::string extension, error;
    unsetenv("PARRY_CHART_FORMAT");
    ASSERT_TRUE(report_chart_extension(extension, error));
    EXPECT_EQ(extension, "png");
    setenv("PARRY_CHART_FORMAT", "svg", 1);
    ASSERT_TRUE(report_chart_extension(extension, error));
    EXPECT_EQ(extension, "svg");
    setenv("PARRY_CHART_FORMAT", "pdf", 1);
    EXPECT_FALSE(report_chart_extension(extension, error));
    EXPECT_EQ(error, "PARRY_CHART_FORMAT 'pdf': want png or svg");
    unsetenv("PARRY_CHART_FORMAT");
}

// The scene render's canvas (parry-sim render): the file holds exactly the pixels drawn.
TEST(PngImage, FileHoldsThePixelsDrawn) {
    PngImage image(7, 5, Rgb{255, 255, 255});
    image.fill_rect(2, 1, 3, 2, Rgb{10, 200, 30});
    image.fill_rect(6, 4, 9, 9, Rgb{1, 2, 3});  // clipped at the edge
    const std::string path = temporary_path(".png");
    std::string error;
    ASSERT_TRUE(image.write(path, error)) << error;
    png_image read{};
    read.version = PNG_IMAGE_VERSION;
    ASSERT_TRUE(png_image_begin_read_from_file(&read, path.c_str())) << read.message;
    read.format = PNG_FORMAT_RGB;
    std::vector<png_byte> pixels(PNG_IMAGE_SIZE(read));
    ASSERT_TRUE(png_image_finish_read(&read, nullptr, pixels.data(), 0, nullptr)) << read.message;
    std::remove(path.c_str());
    ASSERT_EQ(static_cast<int>(read.width), image.width());
    ASSERT_EQ(static_cast<int>(read.height), image.height());
    for (int y = 0; y < image.height(); ++y) {
        for (int x = 0; x < image.width(); ++x) {
            const png_byte* p = &pixels[static_cast<std::size_t>(3 * (y * image.width() + x))];
            const Rgb want = image.at(x, y);
            ASSERT_TRUE(want.r == p[0] && want.g == p[1] && want.b == p[2]) << x << "," << y;
        }
    }
    EXPECT_EQ(image.at(3, 2).g, 200);
    EXPECT_EQ(image.at(6, 4).b, 3);
}

TEST(PngImage, UnwritablePathIsAnErrorNamingIt) {
    const PngImage image(4, 4, Rgb{});
    std::string error;
    EXPECT_FALSE(image.write("/nonexistent-dir/x.png", error));
    EXPECT_NE(error.find("/nonexistent-dir/x.png"), std::string::npos) << error;
}

}  // namespace
}  // namespace parry
