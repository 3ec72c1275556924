#include "report/chart.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>

extern char** environ;

namespace parry {
namespace {

constexpr const char* kPalette[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728",
                                    "#9467bd", "#8c564b", "#e377c2", "#17becf"};
constexpr int kPaletteSize = sizeof kPalette / sizeof kPalette[0];
// More category labels than this overlap at the default size, so only every k-th is printed.
constexpr std::size_t kMostCategoryLabels = 30;

bool ends_with(const std::string& text, const std::string& tail) {
    return text.size() >= tail.size() && text.compare(text.size() - tail.size(), tail.size(), tail) == 0;
}

std::string number(double value) {
    if (!std::isfinite(value)) return "NaN";
    char text[32];
    std::snprintf(text, sizeof text, "%.9g", value);
    return text;
}

// noenhanced: labels such as "T_obs" are printed as written, not as subscripts.
std::string preamble(const ChartFile& file) {
    const std::string size = std::to_string(file.width) + "," + std::to_string(file.height);
    std::string script = ends_with(file.path, ".svg")
                             ? "set terminal svg noenhanced size " + size + " font 'sans,12' background rgb 'white'\n"
                             : "set terminal pngcairo noenhanced size " + size + " font 'sans,11'\n";
    return script + "set output " + gnuplot_quote(file.path) + "\n";
}

// The title's lines, joined by gnuplot's string concatenation; empty lines are left out.
std::string title_expression(const std::vector<std::string>& lines) {
    std::string expression;
    for (const std::string& line : lines) {
        if (line.empty()) continue;
        expression += (expression.empty() ? "" : ".\"\\n\".") + gnuplot_quote(line);
    }
    return expression.empty() ? "''" : expression;
}

std::string color_of(const ChartSeries& series, int position) {
    return series.color.empty() ? kPalette[position % kPaletteSize] : series.color;
}

// Runs argv[0] (looked up in PATH) with stdin from /dev/null and `capture_fd` (1 or 2) read into
// `captured`, the other output discarded. Its exit status, or -1 with `spawn_errno` set when it
// could not be started.
int run_capturing(const std::vector<std::string>& argv, int capture_fd, std::string& captured, int& spawn_errno) {
    int pipe_fds[2];
    if (::pipe2(pipe_fds, O_CLOEXEC) != 0) {
        spawn_errno = errno;
        return -1;
    }
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&actions, capture_fd == 1 ? 2 : 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_adddup2(&actions, pipe_fds[1], capture_fd);
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    pid_t pid = -1;
    spawn_errno = posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    ::close(pipe_fds[1]);
    if (spawn_errno != 0) {
        ::close(pipe_fds[0]);
        return -1;
    }
    char buffer[4096];
    for (;;) {
        const ssize_t n = ::read(pipe_fds[0], buffer, sizeof buffer);
        if (n > 0) {
            captured.append(buffer, static_cast<std::size_t>(n));
        } else if (n == 0 || errno != EINTR) {
            break;
        }
    }
    ::close(pipe_fds[0]);
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

std::string trimmed(std::string text) {
    while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back()))) text.pop_back();
    const std::size_t first = text.find_first_not_of(" \t\n");
    return first == std::string::npos ? "" : text.substr(first);
}

}  // namespace

std::string gnuplot_quote(const std::string& text) {
    // Inside single quotes gnuplot expands nothing; a quote is written twice.
    std::string quoted = "'";
    for (const char c : text) {
        if (c == '\'') {
            quoted += "''";
        } else {
            quoted += std::iscntrl(static_cast<unsigned char>(c)) ? ' ' : c;
        }
    }
    return quoted + "'";
}

std::string gnuplot_script(const BarChart& chart, const ChartFile& file) {
    std::string script = preamble(file);
    script += "set title " + title_expression({chart.title, chart.run, chart.reference}) + "\n";
    script += "set xlabel " + gnuplot_quote(chart.x_label) + "\nset ylabel " + gnuplot_quote(chart.y_label) + "\n";
    const std::size_t categories = chart.categories.size();
    if (categories == 0) {
        return script +
               "unset xtics\nset xrange [0:1]\nset yrange [0:1]\n"
               "set label 'no data' at graph 0.5, graph 0.5 center\nplot 2 notitle\nunset output\n";
    }
    script += "set key below height 1\nset grid ytics lc rgb '#dddddd'\n";
    script += "set style data histograms\n";
    script +=
        chart.stacked ? "set style histogram rowstacked\nset boxwidth 0.8\n" : "set style histogram clustered gap 1\n";
    script += "set style fill solid 0.9 border lc rgb '#404040'\n";
    script += "set xrange [-0.6:" + number(static_cast<double>(categories) - 0.4) + "]\n";
    script += "set yrange [*<0:0<*]\n";
    const std::size_t every = (categories + kMostCategoryLabels - 1) / kMostCategoryLabels;
    script += "set xtics nomirror (";
    for (std::size_t c = 0; c < categories; c += every) {
        script += (c == 0 ? "" : ", ") + gnuplot_quote(chart.categories[c]) + " " + std::to_string(c);
    }
    script += ")\n";
    // One row per category: the bars' values, then the markers'.
    script += "$data << EOD\n";
    for (std::size_t c = 0; c < categories; ++c) {
        std::string row;
        for (const std::vector<ChartSeries>* group : {&chart.bars, &chart.markers}) {
            for (const ChartSeries& s : *group)
                row += (row.empty() ? "" : " ") + number(c < s.values.size() ? s.values[c] : std::nan(""));
        }
        script += row + "\n";
    }
    script += "EOD\nplot ";
    int column = 1;
    for (const ChartSeries& s : chart.bars) {
        script += (column == 1 ? "" : ", ") + std::string("$data using ") + std::to_string(column) + " title " +
                  gnuplot_quote(s.name) + " lc rgb " + gnuplot_quote(color_of(s, column - 1));
        ++column;
    }
    for (const ChartSeries& s : chart.markers) {
        script += (column == 1 ? "" : ", ") + std::string("$data using ($0-0.45):") + std::to_string(column) +
                  ":(0.9):(0) title " + gnuplot_quote(s.name) + " with vectors nohead lw 3 lc rgb " +
                  gnuplot_quote(color_of(s, column - 1));
        ++column;
    }
    return script + "\nunset output\n";
}

std::string gnuplot_script(const HeatMap& map, const ChartFile& file) {
    std::string script = preamble(file);
    // viridis, as five stops
    script += "set palette defined (0 '#440154', 0.25 '#3b528b', 0.5 '#21918c', 0.75 '#5ec962', 1 '#fde725')\n";
    script += "set cbrange [0:100]\nset cblabel " + gnuplot_quote(map.value_label) + "\n";
    for (std::size_t p = 0; p < map.panels.size(); ++p) {
        const HeatMapPanel& panel = map.panels[p];
        script += "$panel" + std::to_string(p) + " << EOD\n";
        for (int row = 0; row < panel.rows; ++row) {
            std::string line;
            for (int col = 0; col < panel.columns; ++col) {
                const std::size_t i = static_cast<std::size_t>(row * panel.columns + col);
                line +=
                    (col == 0 ? "" : " ") + number(i < panel.values.size() ? 100.0 * panel.values[i] : std::nan(""));
            }
            script += line + "\n";
        }
        script += "EOD\n";
    }
    if (map.panels.empty()) {
        return script + "set title " + title_expression({map.title, map.run}) +
               "\nunset xtics\nunset ytics\nset label 'no panels' at graph 0.5, graph 0.5 center\nplot 2 notitle\n"
               "unset output\n";
    }
    script += "set multiplot layout 1," + std::to_string(map.panels.size()) + " title " +
              title_expression({map.title, map.run}) + "\n";
    script += "set size ratio -1\nunset colorbox\n";
    // The NaN cells are left undrawn, so the grey behind the grid shows through them.
    script +=
        "set object 1 rectangle from graph 0, graph 0 to graph 1, graph 1 behind fillcolor rgb '#bebebe' "
        "fillstyle solid noborder\n";
    script +=
        "set bmargin 5\nset label 1 " + gnuplot_quote("grey: " + map.missing) + " at screen 0.01, screen 0.025 left\n";
    for (std::size_t p = 0; p < map.panels.size(); ++p) {
        const HeatMapPanel& panel = map.panels[p];
        if (p == 1) script += "unset label 1\n";
        if (p + 1 == map.panels.size()) script += "set colorbox\n";
        script += "set title " + gnuplot_quote(panel.title) + "\nset xlabel " + gnuplot_quote(panel.x_label) +
                  "\nset ylabel " + gnuplot_quote(panel.y_label) + "\n";
        script += "set xrange [-0.5:" + number(panel.columns - 0.5) +
                  "]\nset yrange [-0.5:" + number(panel.rows - 0.5) + "]\n";
        script += "plot $panel" + std::to_string(p) + " matrix with image notitle\n";
    }
    return script + "unset multiplot\nunset output\n";
}

bool draw_chart(const std::string& script, std::string& error) {
    std::string path = (std::filesystem::temp_directory_path() / "parry-chart-XXXXXX.gp").string();
    const int fd = ::mkstemps(path.data(), 3);
    if (fd < 0) {
        error = "cannot create a temporary gnuplot script: " + std::string(std::strerror(errno));
        return false;
    }
    ::close(fd);
    std::ofstream(path) << script;
    std::string messages;
    int spawn_errno = 0;
    const int status = run_capturing({"gnuplot", path}, 2, messages, spawn_errno);
    std::remove(path.c_str());
    if (status < 0) {
        error = spawn_errno == ENOENT ? "gnuplot not found (apt-get install gnuplot-nox)"
                                      : "cannot run gnuplot: " + std::string(std::strerror(spawn_errno));
        return false;
    }
    if (status != 0) {
        error = "gnuplot failed (exit " + std::to_string(status) + "): " + trimmed(messages);
        return false;
    }
    return true;
}

bool report_chart_extension(std::string& extension, std::string& error) {
    const char* format = std::getenv("PARRY_CHART_FORMAT");
    extension = format == nullptr || *format == '\0' ? "png" : format;
    if (extension == "png" || extension == "svg") return true;
    error = "PARRY_CHART_FORMAT '" + extension + "': want png or svg";
    return false;
}

void draw_report_charts(const std::vector<ReportChart>& charts, const std::string& tool) {
    std::string extension, error;
    const bool format_known = report_chart_extension(extension, error);
    for (const ReportChart& chart : charts) {
        const std::string path = chart.stem + "." + (format_known ? extension : "png");
        if (format_known && draw_chart(gnuplot_script(chart.chart, ChartFile{path}), error)) {
            std::printf("%s: chart %s\n", tool.c_str(), path.c_str());
        } else {
            std::fprintf(stderr, "%s: chart %s skipped: %s\n", tool.c_str(), path.c_str(), error.c_str());
        }
    }
}

std::string source_commit() {
    std::string commit;
    int spawn_errno = 0;
    if (run_capturing({"git", "rev-parse", "--short", "HEAD"}, 1, commit, spawn_errno) != 0) return "unknown";
    commit = trimmed(commit);
    return commit.empty() ? "unknown" : commit;
}

}  // namespace parry
