#include "report/chart.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace parry {
namespace {

constexpr Rgb kWhite{255, 255, 255};
constexpr Rgb kInk{30, 30, 30};
constexpr Rgb kGrid{222, 222, 222};
constexpr int kWidth = 1100;
constexpr int kHeight = 600;
constexpr int kText = 2;        // text scale: 12 px per character, 14 px high
constexpr int kLineHeight = 20;

std::string tick_label(double value, double step) {
    const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
    char text[32];
    std::snprintf(text, sizeof text, "%.*f", decimals, std::abs(value) < 0.5 * step ? 0.0 : value);
    return text;
}

int legend_width(const std::vector<const ChartSeries*>& entries) {
    int widest = 0;
    for (const ChartSeries* s : entries) widest = std::max(widest, PngImage::text_width(s->name, kText));
    return entries.empty() ? 0 : widest + 50;
}

// Title and y label on top, legend on the right; returns the plot area with its axes unset.
ChartLayout frame(PngImage& image, const std::string& title, const std::string& y_label,
                  const std::vector<const ChartSeries*>& legend, int bottom_margin) {
    image.draw_text(10, 8, title, kText, kInk);
    image.draw_text(10, 30, y_label, kText, kInk);
    ChartLayout layout;
    layout.left = 100;
    layout.top = 56;
    layout.width = kWidth - layout.left - legend_width(legend) - 20;
    layout.height = kHeight - layout.top - bottom_margin;
    const int legend_left = layout.left + layout.width + 20;
    for (std::size_t i = 0; i < legend.size(); ++i) {
        const int y = layout.top + static_cast<int>(i) * kLineHeight;
        image.fill_rect(legend_left, y, 20, 14, legend[i]->color);
        image.draw_text(legend_left + 28, y, legend[i]->name, kText, kInk);
    }
    return layout;
}

void draw_value_axis(PngImage& image, const ChartLayout& layout) {
    const ChartAxis& y = layout.y;
    const int count = static_cast<int>(std::lround((y.high - y.low) / y.step));
    for (int i = 0; i <= count; ++i) {
        const double value = y.low + i * y.step;
        const int py = layout.y_pixel(value);
        image.fill_rect(layout.left, py, layout.width, 1, kGrid);
        const std::string label = tick_label(value, y.step);
        image.draw_text(layout.left - 8 - PngImage::text_width(label, kText), py - 7, label, kText, kInk);
    }
    image.fill_rect(layout.left - 1, layout.top, 1, layout.height + 1, kInk);
    image.fill_rect(layout.left - 1, layout.top + layout.height, layout.width + 1, 1, kInk);
}

// Labels under evenly spaced slots, every k-th one so that none overlap.
void draw_category_labels(PngImage& image, const ChartLayout& layout, const std::vector<std::string>& labels) {
    if (labels.empty()) return;
    const double slot = static_cast<double>(layout.width) / static_cast<double>(labels.size());
    int widest = 0;
    for (const std::string& label : labels) widest = std::max(widest, PngImage::text_width(label, kText));
    const int every = std::max(1, static_cast<int>(std::ceil((widest + 12) / slot)));
    for (std::size_t i = 0; i < labels.size(); i += static_cast<std::size_t>(every)) {
        const int centre = layout.left + static_cast<int>((static_cast<double>(i) + 0.5) * slot);
        image.draw_text(centre - PngImage::text_width(labels[i], kText) / 2, layout.top + layout.height + 10,
                        labels[i], kText, kInk);
    }
}

void fill_between(PngImage& image, int x, int width, int y_a, int y_b, Rgb color) {
    const int top = std::min(y_a, y_b);
    image.fill_rect(x, top, width, std::max(y_a, y_b) - top, color);
}

}  // namespace

ChartAxis nice_axis(double low, double high, int ticks) {
    if (!std::isfinite(low) || !std::isfinite(high)) return {};
    if (high < low) std::swap(low, high);
    if (high - low <= 0.0) {
        const double pad = low == 0.0 ? 1.0 : 0.1 * std::abs(low);
        low -= pad;
        high += pad;
    }
    const double raw = (high - low) / std::max(1, ticks);
    const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
    const double normalised = raw / magnitude;
    const double step = (normalised < 1.5 ? 1.0 : normalised < 3.0 ? 2.0 : normalised < 7.0 ? 5.0 : 10.0) * magnitude;
    return {std::floor(low / step + 1e-9) * step, std::ceil(high / step - 1e-9) * step, step};
}

int ChartLayout::y_pixel(double value) const {
    return top + height - static_cast<int>(std::lround((value - y.low) / (y.high - y.low) * height));
}

int ChartLayout::x_pixel(double value) const {
    return left + static_cast<int>(std::lround((value - x.low) / (x.high - x.low) * width));
}

Rgb series_color(int index) {
    constexpr Rgb kPalette[] = {{31, 119, 180}, {255, 127, 14}, {44, 160, 44}, {214, 39, 40},
                                {148, 103, 189}, {140, 86, 75}, {227, 119, 194}, {23, 190, 207}};
    constexpr int kCount = sizeof kPalette / sizeof kPalette[0];
    return kPalette[((index % kCount) + kCount) % kCount];
}

PngImage render_bar_chart(const BarChart& chart, ChartLayout* layout_out) {
    PngImage image(kWidth, kHeight, kWhite);
    std::vector<const ChartSeries*> legend;
    for (const ChartSeries& s : chart.bars) legend.push_back(&s);
    for (const ChartSeries& s : chart.markers) legend.push_back(&s);
    ChartLayout layout = frame(image, chart.title, chart.y_label, legend, 50);

    const std::size_t categories = chart.categories.size();
    double low = 0.0;
    double high = 0.0;
    for (std::size_t c = 0; c < categories; ++c) {
        double positive = 0.0;
        double negative = 0.0;
        for (const ChartSeries& s : chart.bars) {
            const double v = c < s.values.size() ? s.values[c] : std::numeric_limits<double>::quiet_NaN();
            if (!std::isfinite(v)) continue;
            if (chart.stacked) {
                (v >= 0.0 ? positive : negative) += v;
            } else {
                positive = std::max(positive, v);
                negative = std::min(negative, v);
            }
        }
        for (const ChartSeries& m : chart.markers) {
            if (c < m.values.size() && std::isfinite(m.values[c])) {
                positive = std::max(positive, m.values[c]);
                negative = std::min(negative, m.values[c]);
            }
        }
        high = std::max(high, positive);
        low = std::min(low, negative);
    }
    layout.y = nice_axis(low, high);
    draw_value_axis(image, layout);

    const double slot = categories == 0 ? 0.0 : static_cast<double>(layout.width) / static_cast<double>(categories);
    const int series_count = std::max<int>(1, static_cast<int>(chart.bars.size()));
    const double group = 0.8 * slot;
    const int bar_width = std::max(1, static_cast<int>(chart.stacked ? group : group / series_count) - 1);
    const int zero = layout.y_pixel(0.0);
    for (std::size_t c = 0; c < categories; ++c) {
        const double group_left = layout.left + static_cast<double>(c) * slot + 0.1 * slot;
        double positive = 0.0;
        double negative = 0.0;
        for (std::size_t j = 0; j < chart.bars.size(); ++j) {
            const ChartSeries& s = chart.bars[j];
            if (c >= s.values.size() || !std::isfinite(s.values[c])) continue;
            const double v = s.values[c];
            if (chart.stacked) {
                double& base = v >= 0.0 ? positive : negative;
                fill_between(image, static_cast<int>(group_left), bar_width, layout.y_pixel(base), layout.y_pixel(base + v),
                             s.color);
                base += v;
            } else {
                const int x = static_cast<int>(group_left + static_cast<double>(j) * group / series_count);
                fill_between(image, x, bar_width, zero, layout.y_pixel(v), s.color);
            }
        }
        for (const ChartSeries& m : chart.markers) {
            if (c < m.values.size() && std::isfinite(m.values[c])) {
                image.fill_rect(static_cast<int>(group_left) - 2, layout.y_pixel(m.values[c]) - 1,
                                static_cast<int>(group) + 4, 3, m.color);
            }
        }
    }
    draw_category_labels(image, layout, chart.categories);
    if (layout_out != nullptr) *layout_out = layout;
    return image;
}

PngImage render_scatter_chart(const ScatterChart& chart, ChartLayout* layout_out) {
    PngImage image(kWidth, kHeight, kWhite);
    std::vector<const ChartSeries*> legend;
    for (const ChartSeries& s : chart.series) legend.push_back(&s);
    ChartLayout layout = frame(image, chart.title, chart.y_label, legend, 70);

    double x_low = std::numeric_limits<double>::infinity();
    double x_high = -x_low;
    double y_low = x_low;
    double y_high = -x_low;
    for (const ChartSeries& s : chart.series) {
        for (std::size_t i = 0; i < s.values.size() && i < s.x.size(); ++i) {
            if (!std::isfinite(s.x[i]) || !std::isfinite(s.values[i])) continue;
            x_low = std::min(x_low, s.x[i]);
            x_high = std::max(x_high, s.x[i]);
            y_low = std::min(y_low, s.values[i]);
            y_high = std::max(y_high, s.values[i]);
        }
    }
    if (!std::isfinite(x_low)) x_low = x_high = y_low = y_high = 0.0;
    layout.x = nice_axis(x_low, x_high, 8);
    layout.y = nice_axis(y_low, y_high);
    draw_value_axis(image, layout);
    const int x_ticks = static_cast<int>(std::lround((layout.x.high - layout.x.low) / layout.x.step));
    for (int i = 0; i <= x_ticks; ++i) {
        const double value = layout.x.low + i * layout.x.step;
        const int px = layout.x_pixel(value);
        image.fill_rect(px, layout.top + layout.height, 1, 6, kInk);
        const std::string label = tick_label(value, layout.x.step);
        image.draw_text(px - PngImage::text_width(label, kText) / 2, layout.top + layout.height + 10, label, kText, kInk);
    }
    image.draw_text(layout.left + (layout.width - PngImage::text_width(chart.x_label, kText)) / 2,
                    layout.top + layout.height + 36, chart.x_label, kText, kInk);
    for (const ChartSeries& s : chart.series) {
        for (std::size_t i = 0; i < s.values.size() && i < s.x.size(); ++i) {
            if (!std::isfinite(s.x[i]) || !std::isfinite(s.values[i])) continue;
            image.fill_rect(layout.x_pixel(s.x[i]) - 3, layout.y_pixel(s.values[i]) - 3, 7, 7, s.color);
        }
    }
    if (layout_out != nullptr) *layout_out = layout;
    return image;
}

}  // namespace parry
