#include "report/png_image.hpp"

#include <png.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>

namespace parry {

PngImage::PngImage(int width, int height, Rgb background)
    : width_(width), height_(height), pixels_(static_cast<std::size_t>(width * height), background) {}

void PngImage::fill_rect(int x, int y, int w, int h, Rgb color) {
    for (int row = std::max(0, y); row < std::min(height_, y + h); ++row) {
        for (int col = std::max(0, x); col < std::min(width_, x + w); ++col) {
            pixels_[static_cast<std::size_t>(row * width_ + col)] = color;
        }
    }
}

bool PngImage::write(const std::string& path, std::string& error) const {
    FILE* file = std::fopen(path.c_str(), "wb");
    if (file == nullptr) {
        error = path + ": cannot open for writing: " + std::strerror(errno);
        return false;
    }
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    png_infop info = png != nullptr ? png_create_info_struct(png) : nullptr;
    if (png == nullptr || info == nullptr || setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        std::fclose(file);
        error = path + ": libpng failed to write the image";
        return false;
    }
    png_init_io(png, file);
    png_set_IHDR(png, info, static_cast<png_uint_32>(width_), static_cast<png_uint_32>(height_), 8, PNG_COLOR_TYPE_RGB,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    std::vector<png_byte> row(static_cast<std::size_t>(width_) * 3);
    for (int y = 0; y < height_; ++y) {
        for (int x = 0; x < width_; ++x) {
            const Rgb& p = pixels_[static_cast<std::size_t>(y * width_ + x)];
            row[static_cast<std::size_t>(3 * x)] = p.r;
            row[static_cast<std::size_t>(3 * x + 1)] = p.g;
            row[static_cast<std::size_t>(3 * x + 2)] = p.b;
        }
        png_write_row(png, row.data());
    }
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    if (std::fclose(file) != 0) {
        error = path + ": write failed: " + std::strerror(errno);
        return false;
    }
    return true;
}

}  // namespace parry
