// The hand-eye calibration file parser (parry-calib's output, read by parryd at start-up) on
// arbitrary text. A file it accepts holds a proper rigid transform.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "parry/hand_eye_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    parry::HandEyeCalibration calibration;
    parry::ErrorText error;
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    if (!parry::parse_hand_eye(text, "fuzz-hand-eye.toml", calibration, error)) return 0;
    const Eigen::Matrix3d R = calibration.T_base_camera.linear();
    if (!calibration.T_base_camera.matrix().allFinite() ||
        !(R * R.transpose()).isApprox(Eigen::Matrix3d::Identity(), 1e-9) || !(R.determinant() > 0.0) ||
        calibration.samples < 3) {
        std::abort();
    }
    return 0;
}
