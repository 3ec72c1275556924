#include "parry/hand_eye_file.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include "core/toml_text.hpp"

namespace parry {

namespace {

[[nodiscard]] bool numbers(const toml::table& t, const char* path, const char* key, int count, double limit,
                           double* out, ErrorText& error) {
    const toml::node* node = t.get(key);
    const toml::array* array = node != nullptr ? node->as_array() : nullptr;
    if (array == nullptr || static_cast<int>(array->size()) != count) {
        error.set("%s: %s must be an array of %d numbers", path, key, count);
        return false;
    }
    for (int i = 0; i < count; ++i) {
        const toml::node* e = array->get(static_cast<std::size_t>(i));
        double v = 0.0;
        if (e == nullptr) {
            error.set("%s: %s[%d] is missing", path, key, i);
            return false;
        }
        if (const auto* f = e->as_floating_point()) {
            v = f->get();
        } else if (const auto* n = e->as_integer()) {
            v = static_cast<double>(n->get());
        } else {
            error.set("%s: %s[%d] must be a number", path, key, i);
            return false;
        }
        if (!std::isfinite(v) || std::abs(v) > limit) {
            error.set("%s: %s[%d] = %g is out of range: must be finite and within +-%g", path, key, i, v, limit);
            return false;
        }
        out[i] = v;
    }
    return true;
}

[[nodiscard]] const toml::table* section(const toml::table& root, const char* path, const char* name,
                                         ErrorText& error) {
    const toml::node* node = root.get(name);
    const toml::table* t = node != nullptr ? node->as_table() : nullptr;
    if (t == nullptr) error.set("%s: missing table [%s]", path, name);
    return t;
}

}  // namespace

// Parses the text of a calibration file; `path` names it in messages.
bool parse_hand_eye(std::string_view text, const char* path, HandEyeCalibration& out, ErrorText& error) {
    toml::parse_result parsed;
    if (!parse_toml_text(text, path, parsed, error)) return false;
    const toml::table& root = parsed.table();
    const toml::node* format = root.get("format");
    if (format == nullptr || format->as_integer() == nullptr || format->as_integer()->get() != kHandEyeFormat) {
        error.set("%s: format must be %lld (a parry hand-eye calibration file)", path,
                  static_cast<long long>(kHandEyeFormat));
        return false;
    }
    const toml::table* pose = section(root, path, "T_base_camera", error);
    const toml::table* residuals = pose != nullptr ? section(root, path, "residuals", error) : nullptr;
    if (residuals == nullptr) return false;
    double r[9], t[3], stats[4];
    if (!numbers(*pose, path, "rotation", 9, 1.0 + 1e-6, r, error) ||
        !numbers(*pose, path, "translation", 3, 10.0, t, error)) {
        return false;
    }
    const char* stat_keys[4] = {"position_rms", "position_max", "angle_rms", "angle_max"};
    for (int i = 0; i < 4; ++i) {
        const toml::node* node = residuals->get(stat_keys[i]);
        double v = -1.0;
        if (node != nullptr) {
            if (const auto* f = node->as_floating_point()) v = f->get();
            if (const auto* n = node->as_integer()) v = static_cast<double>(n->get());
        }
        if (!std::isfinite(v) || v < 0.0) {
            error.set("%s: residuals.%s must be a number >= 0", path, stat_keys[i]);
            return false;
        }
        stats[i] = v;
    }
    const toml::node* count = residuals->get("samples");
    if (count == nullptr || count->as_integer() == nullptr || count->as_integer()->get() < 3 ||
        count->as_integer()->get() > kMaxHandEyeSamples) {
        error.set("%s: residuals.samples must be an integer 3..%d", path, kMaxHandEyeSamples);
        return false;
    }
    Eigen::Matrix3d R;
    R << r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8];
    if (!(R * R.transpose()).isApprox(Eigen::Matrix3d::Identity(), 1e-6) || !(R.determinant() > 0.0)) {
        error.set("%s: T_base_camera.rotation is not a rotation (orthonormal to 1e-6, determinant +1)", path);
        return false;
    }
    HandEyeCalibration c;
    c.T_base_camera.linear() = Eigen::Quaterniond(R).normalized().toRotationMatrix();
    c.T_base_camera.translation() = Eigen::Vector3d(t[0], t[1], t[2]);
    c.samples = static_cast<int>(count->as_integer()->get());
    c.position_rms = stats[0];
    c.position_max = stats[1];
    c.angle_rms = stats[2];
    c.angle_max = stats[3];
    out = c;
    return true;
}

bool load_hand_eye(const char* path, HandEyeCalibration& out, ErrorText& error) {
    std::string text;
    if (!read_text_file(path, kMaxHandEyeFileBytes, text, error)) return false;
    return parse_hand_eye(text, path, out, error);
}

// [camera] hand_eye: loads the file into `camera` (T_base_camera() is then the file's); a no-op
// for a cell without one. The error names the key and the file.
bool load_camera_hand_eye(CameraConfig& camera, HandEyeCalibration& out, ErrorText& error) {
    camera.hand_eye_loaded = false;
    if (camera.hand_eye_path[0] == '\0') return true;
    ErrorText detail;
    if (!load_hand_eye(camera.hand_eye_path, out, detail)) {
        error.set("camera.hand_eye: %s", detail.c_str());
        return false;
    }
    camera.hand_eye_T_base_camera = out.T_base_camera;
    camera.hand_eye_loaded = true;
    return true;
}

}  // namespace parry
