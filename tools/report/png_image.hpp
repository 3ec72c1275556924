#pragma once
// A small RGB canvas written as PNG (libpng): enough to draw heat-maps with labels.
#include <cstdint>
#include <string>
#include <vector>

namespace parry {

struct Rgb {
    std::uint8_t r = 0, g = 0, b = 0;
};

class PngImage {
public:
    PngImage(int width, int height, Rgb background);

    void fill_rect(int x, int y, int w, int h, Rgb color);
    // Text in a built-in 5x7 pixel font, scaled by `scale`. Characters it lacks are left blank.
    void draw_text(int x, int y, const std::string& text, int scale, Rgb color);
    [[nodiscard]] static int text_width(const std::string& text, int scale) {
        return static_cast<int>(text.size()) * 6 * scale;
    }

    [[nodiscard]] bool write(const std::string& path, std::string& error) const;

    [[nodiscard]] int width() const { return width_; }
    [[nodiscard]] int height() const { return height_; }
    [[nodiscard]] Rgb at(int x, int y) const { return pixels_[static_cast<std::size_t>(y * width_ + x)]; }

private:
    int width_;
    int height_;
    std::vector<Rgb> pixels_;
};

// A perceptually ordered colour for a value in [0, 1] (dark blue -> green -> yellow).
[[nodiscard]] Rgb heat_color(double value);

}  // namespace parry
