#pragma once
// A small RGB canvas written as PNG (libpng): the rendered scene of `parry-sim render`.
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
    [[nodiscard]] bool write(const std::string& path, std::string& error) const;

    [[nodiscard]] int width() const { return width_; }
    [[nodiscard]] int height() const { return height_; }
    [[nodiscard]] Rgb at(int x, int y) const { return pixels_[static_cast<std::size_t>(y * width_ + x)]; }

private:
    int width_;
    int height_;
    std::vector<Rgb> pixels_;
};

}  // namespace parry
