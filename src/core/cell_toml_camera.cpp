// [camera]
#include "core/cell_toml_reader.hpp"
#include "parry/hsv_color.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>

namespace parry::cell_toml_detail {

// [camera]: optional, and so is each key (defaults in CameraConfig). Not part of cell_hash().
bool Reader::read_camera(const toml::table& root, CameraConfig& camera) {
    camera = CameraConfig{};
    const toml::table* t = nullptr;
    if (!table(root, "", "camera", Need::kOptional, t)) return false;
    if (t == nullptr) return true;
    static constexpr const char* kKeys[] = {"source",
                                            "device",
                                            "replay_path",
                                            "shm_name",
                                            "lockstep",
                                            "width",
                                            "height",
                                            "fps",
                                            "calibration",
                                            "calibration_format",
                                            "hsv_lower",
                                            "hsv_upper",
                                            "ball_rgb",
                                            "min_pixels",
                                            "depth_min",
                                            "depth_max",
                                            "bounds_min",
                                            "bounds_max",
                                            "exposure",
                                            "gain",
                                            "capture_latency",
                                            "search_window_px",
                                            "centroid_sigma_px",
                                            "epipolar_tolerance_px",
                                            "T_base_camera",
                                            "hand_eye",
                                            "sim"};
    if (!check_keys(*t, "camera", kKeys, count_of(kKeys), "[camera]")) return false;
    int source = static_cast<int>(camera.source);
    int format = static_cast<int>(camera.calibration_format);
    if (!optional_choice(*t, "camera", "source", kCameraSourceNames, count_of(kCameraSourceNames), source) ||
        !optional_text(*t, "camera", "device", camera.device, sizeof camera.device) ||
        !optional_path(*t, "camera", "replay_path", camera.replay_path) ||
        !optional_text(*t, "camera", "shm_name", camera.shm_name, sizeof camera.shm_name) ||
        !boolean(*t, "camera", "lockstep", camera.lockstep, Need::kOptional) ||
        !integer(*t, "camera", "width", kMinCameraSide, kMaxCameraWidth, camera.width, Need::kOptional) ||
        !integer(*t, "camera", "height", kMinCameraSide, kMaxCameraHeight, camera.height, Need::kOptional) ||
        !number(*t, "camera", "fps", kCameraFps, camera.fps, Need::kOptional) ||
        !optional_path(*t, "camera", "calibration", camera.calibration_path) ||
        !optional_path(*t, "camera", "hand_eye", camera.hand_eye_path) ||
        !optional_choice(*t, "camera", "calibration_format", kCalibrationFormatNames, count_of(kCalibrationFormatNames),
                         format)) {
        return false;
    }
    camera.source = static_cast<CameraSourceKind>(source);
    camera.calibration_format = static_cast<CalibrationFormat>(format);
    if (t->get("calibration_format") == nullptr) camera.calibration_format = format_from_name(camera.calibration_path);
    static constexpr Range kHsv[3] = {{0.0, 180.0, false, false, "OpenCV hue, 0..180"},
                                      {0.0, 255.0, false, false, "saturation, 0..255"},
                                      {0.0, 255.0, false, false, "value, 0..255"}};
    static constexpr Range kRgb[3] = {{0.0, 255.0, false, false, "0..255"},
                                      {0.0, 255.0, false, false, "0..255"},
                                      {0.0, 255.0, false, false, "0..255"}};
    if (!optional_numbers(*t, "camera", "hsv_lower", kHsv, camera.hsv_lower) ||
        !optional_numbers(*t, "camera", "hsv_upper", kHsv, camera.hsv_upper) ||
        !optional_numbers(*t, "camera", "ball_rgb", kRgb, camera.ball_rgb) ||
        !integer(*t, "camera", "min_pixels", 1, kMaxMinPixels, camera.min_pixels, Need::kOptional) ||
        !number(*t, "camera", "depth_min", kCameraDepth, camera.depth_min, Need::kOptional) ||
        !number(*t, "camera", "depth_max", kCameraDepth, camera.depth_max, Need::kOptional) ||
        !optional_vector(*t, "camera", "bounds_min", kCoordinate, camera.bounds_min) ||
        !optional_vector(*t, "camera", "bounds_max", kCoordinate, camera.bounds_max) ||
        !number(*t, "camera", "exposure", kCameraExposure, camera.exposure, Need::kOptional) ||
        !number(*t, "camera", "gain", kCameraGain, camera.gain, Need::kOptional) ||
        !number(*t, "camera", "capture_latency", kCameraLatency, camera.capture_latency, Need::kOptional) ||
        !integer(*t, "camera", "search_window_px", 4, kMaxCameraWidth, camera.search_window_px, Need::kOptional) ||
        !number(*t, "camera", "centroid_sigma_px", kCentroidSigma, camera.centroid_sigma_px, Need::kOptional) ||
        !number(*t, "camera", "epipolar_tolerance_px", kEpipolarTolerance, camera.epipolar_tolerance_px,
                Need::kOptional)) {
        return false;
    }
    const toml::table* mount = nullptr;
    if (!table(*t, "camera", "T_base_camera", Need::kOptional, mount)) return false;
    if (mount != nullptr) {
        static constexpr const char* kMountKeys[] = {"translation", "rpy"};
        if (!check_keys(*mount, "camera.T_base_camera", kMountKeys, count_of(kMountKeys), "[camera.T_base_camera]") ||
            !optional_vector(*mount, "camera.T_base_camera", "translation", kCoordinate,
                             camera.base_camera_translation) ||
            !optional_vector(*mount, "camera.T_base_camera", "rpy", kMountAngle, camera.base_camera_rpy)) {
            return false;
        }
    }
    const toml::table* sim = nullptr;
    if (!table(*t, "camera", "sim", Need::kOptional, sim)) return false;
    if (sim != nullptr) {
        static constexpr const char* kSimKeys[] = {"noise", "distractors", "distractor_rgb"};
        if (!check_keys(*sim, "camera.sim", kSimKeys, count_of(kSimKeys), "[camera.sim]") ||
            !number(*sim, "camera.sim", "noise", kSimNoise, camera.sim_noise, Need::kOptional) ||
            !optional_numbers(*sim, "camera.sim", "distractor_rgb", kRgb, camera.sim_distractor_rgb) ||
            !integer(*sim, "camera.sim", "distractors", 0, kMaxSimDistractors, camera.sim_distractors,
                     Need::kOptional)) {
            return false;
        }
    }
    return check_camera(*t, camera);
}

// Cross-checks of [camera] values that are fine one by one.
bool Reader::check_camera(const toml::table& t, const CameraConfig& camera) {
    if (camera.width % 2 != 0) {
        return fail(ConfigStatus::kOutOfRange, line_of(t.get("width")),
                    "camera.width = %d is out of range: must be even (YUYV pairs pixels)", camera.width);
    }
    if (camera.source == CameraSourceKind::kReplay && camera.replay_path[0] == '\0') {
        return fail(ConfigStatus::kInconsistent, line_of(t.get("source")),
                    "camera.source = \"replay\" needs camera.replay_path (the recording to play)");
    }
    const bool has_file = camera.calibration_path[0] != '\0';
    if (has_file == (camera.calibration_format == CalibrationFormat::kNominal)) {
        return fail(ConfigStatus::kInconsistent, line_of(t.get(has_file ? "calibration" : "calibration_format")),
                    "camera.calibration and camera.calibration_format go together: a file needs a format "
                    "(\"opencv-yaml\" or \"zed-conf\"), \"nominal\" takes no file");
    }
    if (camera.hand_eye_path[0] != '\0' && t.get("T_base_camera") != nullptr) {
        return fail(ConfigStatus::kInconsistent, line_of(t.get("hand_eye")),
                    "camera.hand_eye and [camera.T_base_camera] both place the camera: give one (the "
                    "hand-eye file from parry-calib handeye, or the inline mount)");
    }
    if (!(camera.depth_min < camera.depth_max)) {
        return fail(ConfigStatus::kInconsistent, line_of(t.get("depth_max")),
                    "camera.depth_max = %.10g is out of range: must be > camera.depth_min (%.10g)", camera.depth_max,
                    camera.depth_min);
    }
    for (int i = 0; i < 3; ++i) {
        if (camera.bounds_min[i] < camera.bounds_max[i]) continue;
        return fail(ConfigStatus::kInconsistent, element_line(t, "bounds_max", static_cast<std::size_t>(i)),
                    "camera.bounds_max[%d] = %.10g is out of range: must be > camera.bounds_min[%d] (%.10g)", i,
                    camera.bounds_max[i], i, camera.bounds_min[i]);
    }
    for (int i = 1; i < 3; ++i) {  // hue may wrap, saturation and value may not
        if (camera.hsv_lower[i] <= camera.hsv_upper[i]) continue;
        return fail(ConfigStatus::kInconsistent, element_line(t, "hsv_upper", static_cast<std::size_t>(i)),
                    "camera.hsv_upper[%d] = %.10g is out of range: must be >= camera.hsv_lower[%d] (%.10g)", i,
                    camera.hsv_upper[i], i, camera.hsv_lower[i]);
    }
    double hsv[3];
    rgb_to_opencv_hsv(camera.ball_rgb, hsv);
    if (!hsv_in_band(hsv, camera.hsv_lower, camera.hsv_upper)) {
        return fail(ConfigStatus::kInconsistent, line_of(t.get("ball_rgb")),
                    "camera.ball_rgb = [%g, %g, %g] is HSV (%.1f, %.1f, %.1f), outside camera.hsv_lower .. "
                    "camera.hsv_upper: the detector would never see the ball",
                    camera.ball_rgb[0], camera.ball_rgb[1], camera.ball_rgb[2], hsv[0], hsv[1], hsv[2]);
    }
    return true;
}

// A calibration file's format from its name when the cell does not say: *.yaml/*.yml are
// OpenCV's, *.conf the ZED's; anything else stays kNominal (and is then refused).
CalibrationFormat Reader::format_from_name(const char* path) {
    const std::string_view name(path);
    auto ends_with = [&](std::string_view tail) {
        return name.size() >= tail.size() && name.substr(name.size() - tail.size()) == tail;
    };
    if (ends_with(".yaml") || ends_with(".yml")) return CalibrationFormat::kOpenCvYaml;
    if (ends_with(".conf")) return CalibrationFormat::kZedConf;
    return CalibrationFormat::kNominal;
}

}  // namespace parry::cell_toml_detail
