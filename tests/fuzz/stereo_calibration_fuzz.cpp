// The stereo calibration loaders (OpenCV's stereoCalibrate YAML and the ZED factory SN*.conf,
// both read line by line from a file at start-up) on arbitrary files. The first input byte picks
// the loader (and for the ZED file the image size), the rest is the file. An accepted
// calibration must triangulate a pixel pair without a crash or undefined behaviour.
#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "parry/stereo_calibration.hpp"

// Where the reads go, so the optimiser keeps them (and ASan checks them).
volatile double fuzz_sink;

namespace {

// One in-memory file for the whole run, refilled per input; the loaders take a path.
struct MemoryFile {
    int fd = ::memfd_create("parry-fuzz-calibration", 0);
    char path[64] = {};
    MemoryFile() {
        if (fd < 0) std::abort();
        std::snprintf(path, sizeof path, "/proc/self/fd/%d", fd);
    }
    void fill(const std::uint8_t* data, std::size_t size) const {
        if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, data, size, 0) != static_cast<ssize_t>(size)) std::abort();
    }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const MemoryFile file;
    if (size < 1) return 0;
    file.fill(data + 1, size - 1);
    static constexpr int kZedSizes[4][2] = {{2208, 1242}, {1920, 1080}, {1280, 720}, {672, 376}};
    const int pick = data[0] % 5;
    parry::StereoCalibration calibration;
    parry::ErrorText error;
    const parry::CalibrationStatus status =
        pick == 0 ? parry::load_opencv_stereo_yaml(file.path, calibration, error)
                  : parry::load_zed_conf(file.path, kZedSizes[pick - 1][0], kZedSizes[pick - 1][1], calibration, error);
    if (status != parry::CalibrationStatus::kOk) return 0;
    const parry::Rectification rectification = parry::make_rectification(calibration);
    const Eigen::Vector2d centre(calibration.left.K(0, 2), calibration.left.K(1, 2));
    const Eigen::Vector2d left = parry::rectify_pixel(calibration.left, rectification.R1, rectification.f,
                                                      rectification.cx_left, rectification.cy, centre);
    fuzz_sink = parry::triangulate_rectified(rectification, left, left - Eigen::Vector2d(10.0, 0.0)).z();
    return 0;
}
