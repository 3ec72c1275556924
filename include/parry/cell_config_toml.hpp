#pragma once
// Loads board/<cell>/cell.toml into a CellConfig (cell_config.hpp) and validates every value.
// board/README.md is the reference for the file: every key, its unit, default and range.
//
//   ErrorText error;
//   CellConfig cell;
//   if (load_cell_config("board/sim/cell.toml", cell, error) != ConfigStatus::kOk) {
//       std::fprintf(stderr, "%s\n", error.c_str());   // names the file, the key and the rule
//   }
//
// The rules, briefly (the first violation found is reported; `out` is written only on kOk):
//   * the file must be TOML; syntax errors come with line and column;
//   * every table takes a fixed set of keys: an unknown key is an error (a typo must never pass
//     silently);
//   * every key is required except those with a default ([robot.drives] but its torque, [ball] but its radius,
//   [collision], [planner], [egm], [perception],
//     [camera], [can], [realtime] and [table] keys, [[obstacles]]); types are checked (an integer is accepted where a
//     number is expected, not the other way round);
//   * numbers must be finite and in range; arrays must have their exact length;
//   * cross-checks: robot.limits.lower < upper, robot.home within the limits, the inner dome
//     strictly inside the outer one along each axis, the protected object inside the inner dome,
//     domes.cell_size < shield.side, the planner's position tolerance small enough for the
//     shield to still cover a cell, obstacle names unique, at most kMaxObstacles obstacles;
//   * robot.urdf is resolved relative to the cell.toml's folder and must be a readable,
//     non-empty file of at most kMaxUrdfBytes.
//
// Messages look like
//   board/sim/cell.toml: domes.cell_size = 0.4 is out of range: must be > 0 and < shield.side (0.3) (line 61)
// with the key as a dotted path (`robot.limits.velocity[2]`, `obstacles[0].radius`).
//
// No exceptions, no RTTI: toml++ is used header-only in its noexcept mode, so firmware and host
// tools share this loader. It does allocate (toml++ builds a DOM, the file is read into a
// string): call it at start-up, before the real-time loop locks its memory.
#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <string_view>

#include "parry/cell_config.hpp"
#include "parry/cell_hash.hpp"
#include "parry/dome.hpp"
#include "parry/error_text.hpp"
#include "parry/joints.hpp"

#ifndef TOML_EXCEPTIONS
#define TOML_EXCEPTIONS 0
#endif
// toml++'s implementation is compiled once per build tree (the Makefile's toml_impl.o, in both
// libraries: TOML_IMPLEMENTATION before this header), not in every including translation unit
// (that cost each of them ~6 s). Define TOML_HEADER_ONLY 1 for a standalone program.
#ifndef TOML_HEADER_ONLY
#define TOML_HEADER_ONLY 0
#endif
#if TOML_EXCEPTIONS
#error "parry uses toml++ in noexcept mode: define TOML_EXCEPTIONS 0 (or leave it undefined)"
#endif
#if TOML_SHARED_LIB
#error "parry compiles toml++ itself in noexcept mode (Debian's libtomlplusplus is built with exceptions)"
#endif
// toml++ 3.3's parser asserts preconditions its own code then handles as input errors: a table
// header "[" followed by a newline, '=', '#', '.' or ',' (tests/fuzz/regressions/) trips
// `assert(is_bare_key_character(*cp) || ...)` in parse_key(), whose next lines report exactly
// that input as "expected bare key starting character". An assert there aborts the reader of a
// bad file (parryd at start-up) and under NDEBUG it becomes an assumption, i.e. undefined
// behaviour. So its assertions are off (the parser's error paths stay) and NDEBUG is refused.
#if defined(NDEBUG)
#error "parry keeps assertions on (no NDEBUG): toml++ would turn its parser's assertions into assumptions"
#endif
#ifndef TOML_ASSERT
#define TOML_ASSERT(expr) static_assert(true)
#endif
#include <toml++/toml.h>

namespace parry {

enum class ConfigStatus : std::uint8_t {
    kOk = 0,
    kFileError,     // cell.toml cannot be opened or read, or is larger than kMaxCellTomlBytes
    kSyntaxError,   // not valid TOML
    kUnknownKey,    // a key or section the schema does not have
    kMissingKey,    // a required key is absent
    kWrongType,     // e.g. a string where a number belongs, or an array of the wrong length
    kOutOfRange,    // a value outside its allowed range or set of values
    kInconsistent,  // values fine one by one but not together (limits order, dome nesting, ...)
    kUrdfError,     // robot.urdf cannot be read, is empty or too large
};

[[nodiscard]] constexpr const char* config_status_name(ConfigStatus status) {
    switch (status) {
        case ConfigStatus::kOk: return "ok";
        case ConfigStatus::kFileError: return "file-error";
        case ConfigStatus::kSyntaxError: return "syntax-error";
        case ConfigStatus::kUnknownKey: return "unknown-key";
        case ConfigStatus::kMissingKey: return "missing-key";
        case ConfigStatus::kWrongType: return "wrong-type";
        case ConfigStatus::kOutOfRange: return "out-of-range";
        case ConfigStatus::kInconsistent: return "inconsistent";
        case ConfigStatus::kUrdfError: return "urdf-error";
    }
    return "?";
}

inline constexpr std::size_t kMaxCellTomlBytes = 1024 * 1024;

// Values the schema accepts for the enumerated keys, in the order of their enums.
inline constexpr const char* kInertialSetNames[] = {"paper-model", "estimate-250kg"};
inline constexpr const char* kObstacleKindNames[] = {"cylinder", "box"};
inline constexpr const char* kCameraSourceNames[] = {"v4l2", "replay", "shm"};
inline constexpr const char* kCalibrationFormatNames[] = {"nominal", "opencv-yaml", "zed-conf"};
inline constexpr const char* kRobotVariants[] = {"6/1.2", "10/1.2", "6/1.45", "8/1.45", "10/1.45"};

namespace cell_toml_detail {

inline constexpr double kPi = 3.14159265358979323846;

// lo/hi with open or closed ends; `unit` is printed after the range.
struct Range {
    double lo;
    double hi;
    bool lo_open;
    bool hi_open;
    const char* unit;

    [[nodiscard]] bool contains(double v) const { return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi); }
};

inline constexpr Range kCoordinate{-100.0, 100.0, false, false, "m"};
inline constexpr Range kYaw{-kPi, kPi, false, false, "rad, not degrees"};
inline constexpr Range kJointAngle{-4.0 * kPi, 4.0 * kPi, false, false, "rad, not degrees"};
inline constexpr Range kJointVelocity{0.0, 20.0, true, false, "rad/s"};
inline constexpr Range kJointAcceleration{0.0, 1000.0, true, false, "rad/s^2"};
inline constexpr Range kJointJerk{0.0, 100000.0, true, false, "rad/s^3"};
inline constexpr Range kDriveTorque{0.0, 100000.0, true, false, "Nm"};
inline constexpr Range kTorqueFraction{0.0, 1.0, true, false, "fraction of the torque at rest"};
inline constexpr Range kFrictionViscous{0.0, 10000.0, false, false, "Nm s/rad"};
inline constexpr Range kFrictionCoulomb{0.0, 10000.0, false, false, "Nm"};
inline constexpr Range kArmature{0.0, 1000.0, false, false, "kg m^2"};
inline constexpr Range kServoBandwidth{0.0, 200.0, true, false, "Hz"};
inline constexpr Range kTrackingLimit{0.0, 3.2, true, false, "rad"};
inline constexpr Range kPedestalHeight{0.0, 3.0, false, false, "m"};
inline constexpr Range kPedestalHalf{0.0, 2.0, false, false, "m"};
inline constexpr Range kShieldSide{0.0, 1.0, true, false, "m"};
inline constexpr Range kShieldThickness{0.0, 0.1, true, false, "m"};
inline constexpr Range kShieldOffset{0.0, 0.5, false, false, "m"};
inline constexpr Range kShieldMass{0.0, 10.0, true, false, "kg"};
inline constexpr Range kBoxHalf{0.0, 10.0, true, false, "m"};
inline constexpr Range kBallRadius{0.0, 0.5, true, false, "m"};
// A spring-dashpot contact rebounds with at least e^-2 (critical damping, ball_contact.hpp).
inline constexpr Range kBallRestitution{0.2, 1.0, false, false, "coefficient of restitution"};
inline constexpr Range kBallFriction{0.0, 2.0, false, false, "Coulomb coefficient"};
inline constexpr Range kObstacleRadius{0.0, 10.0, true, false, "m"};
inline constexpr Range kObstacleHeight{0.0, 100.0, true, false, "m"};
inline constexpr Range kObstacleHalf{0.0, 50.0, true, false, "m"};
inline constexpr Range kMargin{0.0, 0.2, false, false, "m"};
inline constexpr Range kJointStep{0.0, 0.2, true, false, "rad"};
inline constexpr Range kPositionTolerance{0.0, 0.1, true, false, "m"};
inline constexpr Range kAngleTolerance{0.0, 0.5, true, false, "rad"};
inline constexpr Range kMaxDuration{0.0, 10.0, true, false, "s"};
inline constexpr int kMaxTargetsPerTunnel = 64;
// [camera]
inline constexpr Range kAnyNumber{-1e300, 1e300, false, false, "number"};  // type and finiteness only
inline constexpr int kMinCameraSide = 16;
inline constexpr int kMaxCameraWidth = 2208;  // px per eye, the ZED 2i's 2K mode
inline constexpr int kMaxCameraHeight = 1242;
inline constexpr int kMaxMinPixels = 100000;
inline constexpr int kMaxSimDistractors = 32;
inline constexpr Range kCameraFps{0.0, 200.0, true, false, "frames/s"};
inline constexpr Range kCameraDepth{0.0, 100.0, true, false, "m"};
inline constexpr Range kCameraExposure{0.0, 0.1, true, false, "s"};
inline constexpr Range kCameraGain{-1.0, 65535.0, false, false, "device units, -1: the camera's own"};
inline constexpr Range kCameraLatency{0.0, 1.0, false, false, "s"};
inline constexpr Range kCentroidSigma{0.0, 20.0, true, false, "px"};
inline constexpr Range kEpipolarTolerance{0.0, 100.0, true, false, "px"};
inline constexpr Range kMountAngle{-kPi, kPi, false, false, "rad, not degrees"};
inline constexpr Range kSimNoise{0.0, 64.0, false, false, "8-bit counts"};

// RGB 0..255 to HSV on OpenCV's 8-bit scales (H 0..180, S and V 0..255), as cv::cvtColor does.
inline void rgb_to_opencv_hsv(const double (&rgb)[3], double (&hsv)[3]) {
    const double r = rgb[0], g = rgb[1], b = rgb[2];
    const double v = r > g ? (r > b ? r : b) : (g > b ? g : b);
    const double m = r < g ? (r < b ? r : b) : (g < b ? g : b);
    const double delta = v - m;
    double h = 0.0;
    if (delta > 0.0) {
        if (v == r)
            h = 60.0 * (g - b) / delta;
        else if (v == g)
            h = 120.0 + 60.0 * (b - r) / delta;
        else
            h = 240.0 + 60.0 * (r - g) / delta;
        if (h < 0.0) h += 360.0;
    }
    hsv[0] = h / 2.0;
    hsv[1] = v > 0.0 ? 255.0 * delta / v : 0.0;
    hsv[2] = v;
}

// Inside [lower, upper] per channel; a hue band with lower > upper wraps through 180 = 0.
[[nodiscard]] inline bool hsv_in_band(const double (&hsv)[3], const double (&lower)[3], const double (&upper)[3]) {
    const bool hue =
        lower[0] <= upper[0] ? (hsv[0] >= lower[0] && hsv[0] <= upper[0]) : (hsv[0] >= lower[0] || hsv[0] <= upper[0]);
    return hue && hsv[1] >= lower[1] && hsv[1] <= upper[1] && hsv[2] >= lower[2] && hsv[2] <= upper[2];
}
// [egm]: the controller lags 10-20 ms (egm.md §2.2); 0.2 s would already be a visible delay.
inline constexpr Range kEgmLookahead{0.0, 0.2, false, false, "s"};
// 250 cycles of 4 ms = 1 s, the controller's own \CommTimeout (egm.md §2.6): ours must trip first.
inline constexpr int kMaxEgmWatchdogCycles = 250;
// [can]: the PLC sends its command every 20 ms (board/parry.dbc); 1 s without one is far too long.
inline constexpr Range kCanEnableTimeout{0.02, 1.0, false, false, "s"};
// [realtime]
inline constexpr const char* kRunModeNames[] = {"production", "development"};
inline constexpr int kMaxCpuIndex = 1023;
// A cycle's work must fit in the 4 ms EGM period.
inline constexpr Range kCycleBudget{0.0, 0.004, true, false, "s"};
inline constexpr Range kPerceptionTimeout{0.0, 1.0, true, false, "s"};
inline constexpr Range kTableCheckPeriod{0.0, 3600.0, true, false, "s"};
// [perception]
inline constexpr int kMaxGaussNewtonIterations = 20;
inline constexpr int kMaxIntegratorSteps = 16;
inline constexpr Range kPredictionStep{0.0, 0.05, true, false, "s"};
inline constexpr Range kPredictionHorizon{0.0, 5.0, true, false, "s"};
inline constexpr Range kRobustScale{0.5, 100.0, false, false, "sigmas"};
inline constexpr Range kCommitProbability{0.0, 1.0, true, false, "probability"};
inline constexpr Range kDeadlineMargin{0.0, 1.0, false, false, "s"};
inline constexpr Range kDragCoefficient{0.0, 1.0, false, false, "1/m"};
inline constexpr const char* kRobustLossNames[] = {"huber", "cauchy"};
inline constexpr Range kReaimThreshold{0.0, 1.0, true, false, "rad"};

enum class Need : std::uint8_t { kRequired, kOptional };

// A dotted key path, e.g. "robot.limits.velocity[2]".
struct Key {
    char text[128] = {};
};

[[nodiscard]] inline Key join(const char* table, std::string_view key) {
    Key k;
    if (table[0] == '\0') {
        std::snprintf(k.text, sizeof k.text, "%.*s", static_cast<int>(key.size()), key.data());
    } else {
        std::snprintf(k.text, sizeof k.text, "%s.%.*s", table, static_cast<int>(key.size()), key.data());
    }
    return k;
}

[[nodiscard]] inline Key indexed(const char* base, std::size_t index) {
    Key k;
    std::snprintf(k.text, sizeof k.text, "%s[%zu]", base, index);
    return k;
}

[[nodiscard]] inline std::uint32_t line_of(const toml::node& node) { return node.source().begin.line; }
[[nodiscard]] inline std::uint32_t line_of(const toml::node* node) { return node != nullptr ? line_of(*node) : 0; }
// The line of table[key][index] (of table[key] if it is no array that long; 0 if absent).
[[nodiscard]] inline std::uint32_t element_line(const toml::table& table, const char* key, std::size_t index) {
    const toml::node* node = table.get(key);
    const toml::array* array = node != nullptr ? node->as_array() : nullptr;
    const toml::node* element = array != nullptr ? array->get(index) : nullptr;
    return line_of(element != nullptr ? element : node);
}

[[nodiscard]] inline const char* type_phrase(const toml::node& node) {
    switch (node.type()) {
        case toml::node_type::none: return "nothing";
        case toml::node_type::table: return "a table";
        case toml::node_type::array: return "an array";
        case toml::node_type::string: return "a string";
        case toml::node_type::integer: return "an integer";
        case toml::node_type::floating_point: return "a float";
        case toml::node_type::boolean: return "a boolean";
        case toml::node_type::date: return "a date";
        case toml::node_type::time: return "a time";
        case toml::node_type::date_time: return "a date-time";
    }
    return "a value";
}

// "must be > 0 and <= 20 (rad/s)"
inline void describe_range(const Range& r, char* out, std::size_t size) {
    std::snprintf(out, size, "must be %s %.10g and %s %.10g (%s)", r.lo_open ? ">" : ">=", r.lo,
                  r.hi_open ? "<" : "<=", r.hi, r.unit);
}

class Reader {
public:
    Reader(const char* path, ErrorText& error) : path_(path), error_(error) {}

    [[nodiscard]] ConfigStatus status() const { return status_; }

    // Records the first error only; always returns false so callers can `return fail(...)`.
    [[gnu::format(printf, 4, 5)]] bool fail(ConfigStatus status, std::uint32_t line, const char* format, ...) {
        if (status_ != ConfigStatus::kOk) return false;
        va_list args;
        va_start(args, format);
        error_.set_at(path_, line, format, args);
        va_end(args);
        status_ = status;
        return false;
    }

    // ---- structure ----

    // Every key of `table` must be in `allowed`. Reports the unknown key that comes first in
    // the file, and what the table takes.
    bool check_keys(const toml::table& table, const char* table_path, const char* const* allowed, int count,
                    const char* label) {
        const toml::key* first = nullptr;
        std::uint32_t first_line = 0;
        int unknown = 0;
        for (auto&& [key, value] : table) {
            bool known = false;
            for (int i = 0; i < count && !known; ++i) known = key.str() == allowed[i];
            if (known) continue;
            ++unknown;
            const std::uint32_t line = key.source().begin.line > 0 ? key.source().begin.line : line_of(value);
            if (first == nullptr || line < first_line) {
                first = &key;
                first_line = line;
            }
        }
        if (first == nullptr) return true;
        char takes[256] = {};
        std::size_t used = 0;
        for (int i = 0; i < count && used < sizeof takes; ++i) {
            const int n = std::snprintf(takes + used, sizeof takes - used, "%s%s", i == 0 ? "" : ", ", allowed[i]);
            if (n < 0) break;
            used += static_cast<std::size_t>(n);
        }
        const Key full = join(table_path, first->str());
        if (unknown > 1) {
            return fail(ConfigStatus::kUnknownKey, first_line, "unknown key %s (and %d more): %s takes %s", full.text,
                        unknown - 1, label, takes);
        }
        return fail(ConfigStatus::kUnknownKey, first_line, "unknown key %s: %s takes %s", full.text, label, takes);
    }

    bool missing(const toml::table& table, const char* table_path, const char* key) {
        const Key full = join(table_path, key);
        if (table_path[0] == '\0') {
            return fail(ConfigStatus::kMissingKey, 0, "missing required key %s (top level)", full.text);
        }
        return fail(ConfigStatus::kMissingKey, line_of(table), "missing required key %s in [%s]", full.text,
                    table_path);
    }

    // `out` = the sub-table, or nullptr if it is optional and absent.
    bool table(const toml::table& parent, const char* parent_path, const char* key, Need need,
               const toml::table*& out) {
        out = nullptr;
        const toml::node* node = parent.get(key);
        if (node == nullptr) return need == Need::kOptional || missing(parent, parent_path, key);
        const Key full = join(parent_path, key);
        out = node->as_table();
        if (out == nullptr) {
            return fail(ConfigStatus::kWrongType, line_of(*node), "%s is %s: must be a table ([%s])", full.text,
                        type_phrase(*node), full.text);
        }
        return true;
    }

    // ---- scalars ----

    bool number_value(const toml::node& node, const char* key, const Range& range, double& out) {
        double v = 0.0;
        if (const auto* f = node.as_floating_point()) {
            v = f->get();
        } else if (const auto* i = node.as_integer()) {
            v = static_cast<double>(i->get());
        } else {
            return fail(ConfigStatus::kWrongType, line_of(node), "%s is %s: must be a number (%s)", key,
                        type_phrase(node), range.unit);
        }
        if (!std::isfinite(v)) {
            return fail(ConfigStatus::kOutOfRange, line_of(node), "%s = %g is out of range: must be finite", key, v);
        }
        if (!range.contains(v)) {
            char rule[128];
            describe_range(range, rule, sizeof rule);
            return fail(ConfigStatus::kOutOfRange, line_of(node), "%s = %.10g is out of range: %s", key, v, rule);
        }
        out = v;
        return true;
    }

    bool number(const toml::table& table, const char* table_path, const char* key, const Range& range, double& out,
                Need need = Need::kRequired) {
        const toml::node* node = table.get(key);
        if (node == nullptr) return need == Need::kOptional || missing(table, table_path, key);
        return number_value(*node, join(table_path, key).text, range, out);
    }

    // A fixed-length array of numbers.
    bool numbers(const toml::table& table, const char* table_path, const char* key, std::size_t count,
                 const Range& range, double* out) {
        const toml::node* node = table.get(key);
        if (node == nullptr) return missing(table, table_path, key);
        const Key full = join(table_path, key);
        const toml::array* array = node->as_array();
        if (array == nullptr) {
            return fail(ConfigStatus::kWrongType, line_of(*node), "%s is %s: must be an array of %zu numbers (%s)",
                        full.text, type_phrase(*node), count, range.unit);
        }
        if (array->size() != count) {
            return fail(ConfigStatus::kWrongType, line_of(*node), "%s has %zu elements: must have exactly %zu",
                        full.text, array->size(), count);
        }
        for (std::size_t i = 0; i < count; ++i) {
            if (!number_value(*array->get(i), indexed(full.text, i).text, range, out[i])) return false;
        }
        return true;
    }

    bool integer(const toml::table& table, const char* table_path, const char* key, std::int64_t lo, std::int64_t hi,
                 int& out, Need need = Need::kRequired) {
        const toml::node* node = table.get(key);
        if (node == nullptr) return need == Need::kOptional || missing(table, table_path, key);
        const Key full = join(table_path, key);
        const auto* value = node->as_integer();
        if (value == nullptr) {
            return fail(ConfigStatus::kWrongType, line_of(*node), "%s is %s: must be an integer", full.text,
                        type_phrase(*node));
        }
        const std::int64_t v = value->get();
        if (v < lo || v > hi) {
            return fail(ConfigStatus::kOutOfRange, line_of(*node),
                        "%s = %lld is out of range: must be >= %lld and <= %lld", full.text, static_cast<long long>(v),
                        static_cast<long long>(lo), static_cast<long long>(hi));
        }
        out = static_cast<int>(v);
        return true;
    }

    bool boolean(const toml::table& table, const char* table_path, const char* key, bool& out, Need need) {
        const toml::node* node = table.get(key);
        if (node == nullptr) return need == Need::kOptional || missing(table, table_path, key);
        const auto* value = node->as_boolean();
        if (value == nullptr) {
            return fail(ConfigStatus::kWrongType, line_of(*node), "%s is %s: must be true or false",
                        join(table_path, key).text, type_phrase(*node));
        }
        out = value->get();
        return true;
    }

    bool string(const toml::table& table, const char* table_path, const char* key, std::string_view& out,
                std::uint32_t& line) {
        const toml::node* node = table.get(key);
        if (node == nullptr) return missing(table, table_path, key);
        const auto* value = node->as_string();
        if (value == nullptr) {
            return fail(ConfigStatus::kWrongType, line_of(*node), "%s is %s: must be a string",
                        join(table_path, key).text, type_phrase(*node));
        }
        out = value->get();
        line = line_of(*node);
        if (out.find('\0') != std::string_view::npos) {
            return fail(ConfigStatus::kOutOfRange, line, "%s contains a NUL character", join(table_path, key).text);
        }
        return true;
    }

    // A string that must be one of `choices`; `index` = its position.
    bool choice(const toml::table& table, const char* table_path, const char* key, const char* const* choices,
                int count, int& index) {
        std::string_view value;
        std::uint32_t line = 0;
        if (!string(table, table_path, key, value, line)) return false;
        for (int i = 0; i < count; ++i) {
            if (value == choices[i]) {
                index = i;
                return true;
            }
        }
        char allowed[160] = {};
        std::size_t used = 0;
        for (int i = 0; i < count && used < sizeof allowed; ++i) {
            const int n =
                std::snprintf(allowed + used, sizeof allowed - used, "%s\"%s\"", i == 0 ? "" : ", ", choices[i]);
            if (n < 0) break;
            used += static_cast<std::size_t>(n);
        }
        return fail(ConfigStatus::kOutOfRange, line, "%s = \"%.*s\" is not allowed: allowed values are %s",
                    join(table_path, key).text, static_cast<int>(value.size() > 64 ? 64 : value.size()), value.data(),
                    allowed);
    }

    // A short identifier copied into a fixed buffer: 1..capacity-1 characters of [A-Za-z0-9._-].
    bool identifier(const toml::table& table, const char* table_path, const char* key, char* out,
                    std::size_t capacity) {
        std::string_view value;
        std::uint32_t line = 0;
        if (!string(table, table_path, key, value, line)) return false;
        const Key full = join(table_path, key);
        if (value.empty() || value.size() >= capacity) {
            return fail(ConfigStatus::kOutOfRange, line, "%s is %zu characters long: must be 1 to %zu", full.text,
                        value.size(), capacity - 1);
        }
        for (const char c : value) {
            const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
                            c == '_' || c == '-';
            if (!ok) {
                return fail(ConfigStatus::kOutOfRange, line,
                            "%s = \"%.*s\" is not allowed: only letters, digits, '.', '_' and '-'", full.text,
                            static_cast<int>(value.size()), value.data());
            }
        }
        std::memcpy(out, value.data(), value.size());
        out[value.size()] = '\0';
        return true;
    }

    // An IPv4 address in dotted-decimal text ("192.168.125.1"), copied into `out` (NUL-ended).
    // Unicast host addresses only; "0.0.0.0" (every interface) only where `allow_any`.
    bool ipv4_address(const toml::table& table, const char* table_path, const char* key, bool allow_any,
                      char (&out)[kIpv4TextCapacity], Need need) {
        if (table.get(key) == nullptr) return need == Need::kOptional || missing(table, table_path, key);
        std::string_view value;
        std::uint32_t line = 0;
        if (!string(table, table_path, key, value, line)) return false;
        const Key full = join(table_path, key);
        const int shown = static_cast<int>(value.size() > 40 ? 40 : value.size());
        std::uint32_t address = 0;
        if (!parse_ipv4(value, address)) {
            return fail(ConfigStatus::kOutOfRange, line,
                        "%s = \"%.*s\" is not allowed: must be an IPv4 address in dotted-decimal form, e.g. "
                        "\"192.168.125.1\"",
                        full.text, shown, value.data());
        }
        const std::uint32_t first_octet = address >> 24;
        if (address == 0xffffffffu || (first_octet >= 224 && first_octet <= 239)) {
            return fail(ConfigStatus::kOutOfRange, line,
                        "%s = \"%.*s\" is not allowed: must be a unicast address (not broadcast or multicast)",
                        full.text, shown, value.data());
        }
        if (address == 0 && !allow_any) {
            return fail(ConfigStatus::kOutOfRange, line,
                        "%s = \"%.*s\" is not allowed: must be the robot controller's own address", full.text, shown,
                        value.data());
        }
        std::memcpy(out, value.data(), value.size());
        out[value.size()] = '\0';
        return true;
    }

    // Four decimal octets 0..255 separated by dots, no leading zeros (they read as octal elsewhere).
    [[nodiscard]] static bool parse_ipv4(std::string_view text, std::uint32_t& address) {
        if (text.empty() || text.size() >= static_cast<std::size_t>(kIpv4TextCapacity)) return false;
        std::uint32_t result = 0;
        int octets = 0;
        std::size_t i = 0;
        while (octets < 4) {
            if (i >= text.size() || text[i] < '0' || text[i] > '9') return false;
            const std::size_t start = i;
            std::uint32_t octet = 0;
            while (i < text.size() && text[i] >= '0' && text[i] <= '9' && i - start < 3) {
                octet = octet * 10 + static_cast<std::uint32_t>(text[i] - '0');
                ++i;
            }
            if (octet > 255 || (i - start > 1 && text[start] == '0')) return false;
            result = (result << 8) | octet;
            ++octets;
            if (octets < 4) {
                if (i >= text.size() || text[i] != '.') return false;
                ++i;
            }
        }
        if (i != text.size()) return false;
        address = result;
        return true;
    }

    // A non-empty list of distinct face names ("+x", "-x", "+y", "-y", "+z", "-z").
    bool faces(const toml::table& table, const char* table_path, const char* key, FaceMask& out) {
        const toml::node* node = table.get(key);
        if (node == nullptr) return missing(table, table_path, key);
        const Key full = join(table_path, key);
        const toml::array* array = node->as_array();
        if (array == nullptr) {
            return fail(ConfigStatus::kWrongType, line_of(*node),
                        "%s is %s: must be an array of face names, e.g. [\"+x\", \"+z\"]", full.text,
                        type_phrase(*node));
        }
        if (array->empty()) {
            return fail(ConfigStatus::kOutOfRange, line_of(*node),
                        "%s is empty: must list at least one of \"+x\", \"-x\", \"+y\", \"-y\", \"+z\", \"-z\"",
                        full.text);
        }
        FaceMask mask = 0;
        for (std::size_t i = 0; i < array->size(); ++i) {
            const toml::node& element = *array->get(i);
            const Key item = indexed(full.text, i);
            const auto* name = element.as_string();
            if (name == nullptr) {
                return fail(ConfigStatus::kWrongType, line_of(element), "%s is %s: must be a face name string",
                            item.text, type_phrase(element));
            }
            const std::string_view value = name->get();
            int face = -1;
            for (int f = 0; f < kFaceCount; ++f) {
                if (value == face_name(f)) face = f;
            }
            if (face < 0) {
                return fail(ConfigStatus::kOutOfRange, line_of(element),
                            "%s = \"%.*s\" is not a face: allowed values are \"+x\", \"-x\", \"+y\", \"-y\", \"+z\", "
                            "\"-z\"",
                            item.text, static_cast<int>(value.size() > 16 ? 16 : value.size()), value.data());
            }
            const auto bit = static_cast<FaceMask>(1u << face);
            if ((mask & bit) != 0) {
                return fail(ConfigStatus::kOutOfRange, line_of(element), "%s = \"%s\" is listed twice", item.text,
                            face_name(face));
            }
            mask = static_cast<FaceMask>(mask | bit);
        }
        out = mask;
        return true;
    }

    // ---- sections ----

    bool read_cell(const toml::table& root, CellConfig& cell) {
        static constexpr const char* kKeys[] = {"name",   "robot",     "shield",    "protected_object", "domes",
                                                "ball",   "obstacles", "collision", "planner",          "egm",
                                                "camera", "can",       "realtime",  "perception",       "table"};
        if (!check_keys(root, "", kKeys, count_of(kKeys), "the top level")) return false;
        if (!identifier(root, "", "name", cell.name, sizeof cell.name)) return false;
        // Reserved for a later issue: accepted, must be a table, not read yet.
        return read_robot(root, cell.robot) && read_shield(root, cell.shield) && read_ball(root, cell) &&
               read_protected_object(root, cell.protected_object) && read_domes(root, cell) &&
               read_obstacles(root, cell) && read_collision(root, cell.collision) && read_planner(root, cell) &&
               read_egm(root, cell.egm) && read_camera(root, cell.camera) && read_can(root, cell.can) &&
               read_realtime(root, cell.realtime) && read_perception(root, cell.perception) &&
               read_table_signing(root, cell.table_signing);
    }

    // [camera]: optional, and so is each key (defaults in CameraConfig). Not part of cell_hash().
    bool read_camera(const toml::table& root, CameraConfig& camera) {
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
            !optional_choice(*t, "camera", "calibration_format", kCalibrationFormatNames,
                             count_of(kCalibrationFormatNames), format)) {
            return false;
        }
        camera.source = static_cast<CameraSourceKind>(source);
        camera.calibration_format = static_cast<CalibrationFormat>(format);
        if (t->get("calibration_format") == nullptr)
            camera.calibration_format = format_from_name(camera.calibration_path);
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
            if (!check_keys(*mount, "camera.T_base_camera", kMountKeys, count_of(kMountKeys),
                            "[camera.T_base_camera]") ||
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
    bool check_camera(const toml::table& t, const CameraConfig& camera) {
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
                        "camera.depth_max = %.10g is out of range: must be > camera.depth_min (%.10g)",
                        camera.depth_max, camera.depth_min);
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
    [[nodiscard]] static CalibrationFormat format_from_name(const char* path) {
        const std::string_view name(path);
        auto ends_with = [&](std::string_view tail) {
            return name.size() >= tail.size() && name.substr(name.size() - tail.size()) == tail;
        };
        if (ends_with(".yaml") || ends_with(".yml")) return CalibrationFormat::kOpenCvYaml;
        if (ends_with(".conf")) return CalibrationFormat::kZedConf;
        return CalibrationFormat::kNominal;
    }

    // An optional enumerated string; `index` keeps its default when absent.
    bool optional_choice(const toml::table& table, const char* table_path, const char* key, const char* const* choices,
                         int count, int& index) {
        return table.get(key) == nullptr || choice(table, table_path, key, choices, count, index);
    }

    // An optional non-empty string copied into a fixed buffer.
    bool optional_text(const toml::table& table, const char* table_path, const char* key, char* out,
                       std::size_t capacity) {
        if (table.get(key) == nullptr) return true;
        std::string_view value;
        std::uint32_t line = 0;
        if (!string(table, table_path, key, value, line)) return false;
        if (value.empty() || value.size() >= capacity) {
            return fail(ConfigStatus::kOutOfRange, line, "%s is %zu characters long: must be 1 to %zu",
                        join(table_path, key).text, value.size(), capacity - 1);
        }
        std::memcpy(out, value.data(), value.size());
        out[value.size()] = '\0';
        return true;
    }

    // An optional file name, resolved relative to the folder of the cell.toml.
    bool optional_path(const toml::table& table, const char* table_path, const char* key, char (&out)[kPathCapacity]) {
        if (table.get(key) == nullptr) return true;
        std::string_view value;
        std::uint32_t line = 0;
        if (!string(table, table_path, key, value, line)) return false;
        const Key full = join(table_path, key);
        if (value.empty()) {
            return fail(ConfigStatus::kOutOfRange, line,
                        "%s is empty: must name a file (relative to the folder of "
                        "this file)",
                        full.text);
        }
        return resolve_relative(full.text, value, line, out);
    }

    bool optional_numbers(const toml::table& table, const char* table_path, const char* key, const Range (&ranges)[3],
                          double (&out)[3]) {
        if (table.get(key) == nullptr) return true;
        double values[3];
        if (!numbers(table, table_path, key, 3, kAnyNumber, values)) return false;
        for (std::size_t i = 0; i < 3; ++i) {
            if (!number_value(*table.get(key)->as_array()->get(i), indexed(join(table_path, key).text, i).text,
                              ranges[i], out[i])) {
                return false;
            }
        }
        return true;
    }

    bool optional_vector(const toml::table& table, const char* table_path, const char* key, const Range& range,
                         Eigen::Vector3d& out) {
        if (table.get(key) == nullptr) return true;
        double values[3];
        if (!numbers(table, table_path, key, 3, range, values)) return false;
        out = Eigen::Vector3d(values[0], values[1], values[2]);
        return true;
    }

    // [egm]: optional, and so is each key (defaults in EgmConfig). Not part of cell_hash().
    bool read_egm(const toml::table& root, EgmConfig& egm) {
        egm = EgmConfig{};
        const toml::table* t = nullptr;
        if (!table(root, "", "egm", Need::kOptional, t)) return false;
        if (t == nullptr) return true;
        static constexpr const char* kKeys[] = {"listen_address",      "port",      "robot_address",
                                                "robot_port",          "lookahead", "watchdog_cycles",
                                                "receive_buffer_bytes"};
        return check_keys(*t, "egm", kKeys, count_of(kKeys), "[egm]") &&
               ipv4_address(*t, "egm", "listen_address", true, egm.listen_address, Need::kOptional) &&
               integer(*t, "egm", "port", 1, 65535, egm.port, Need::kOptional) &&
               ipv4_address(*t, "egm", "robot_address", false, egm.robot_address, Need::kOptional) &&
               integer(*t, "egm", "robot_port", 0, 65535, egm.robot_port, Need::kOptional) &&
               number(*t, "egm", "lookahead", kEgmLookahead, egm.lookahead, Need::kOptional) &&
               integer(*t, "egm", "watchdog_cycles", 1, kMaxEgmWatchdogCycles, egm.watchdog_cycles, Need::kOptional) &&
               integer(*t, "egm", "receive_buffer_bytes", kEgmMinReceiveBufferBytes, kEgmMaxReceiveBufferBytes,
                       egm.receive_buffer_bytes, Need::kOptional);
    }

    // [can]: optional, every key too (defaults in CanConfig). Not part of cell_hash().
    bool read_can(const toml::table& root, CanConfig& can) {
        can = CanConfig{};
        const toml::table* t = nullptr;
        if (!table(root, "", "can", Need::kOptional, t)) return false;
        if (t == nullptr) return true;
        static constexpr const char* kKeys[] = {"interface", "required", "enable_timeout"};
        if (!check_keys(*t, "can", kKeys, count_of(kKeys), "[can]")) return false;
        if (t->get("interface") != nullptr) {
            std::string_view name;
            std::uint32_t line = 0;
            if (!string(*t, "can", "interface", name, line)) return false;
            const bool test_bus = name.substr(0, 5) == "unix:";
            // A kernel interface name is at most IFNAMSIZ - 1 = 15 characters.
            const std::size_t limit = test_bus ? sizeof can.interface - 1 : 15;
            if (name.size() <= (test_bus ? 5u : 0u) || name.size() > limit) {
                return fail(ConfigStatus::kOutOfRange, line,
                            "can.interface = \"%.*s\" is not an interface name (1 to 15 characters, e.g. \"can0\") "
                            "or \"unix:PATH\" (a test bus, PATH up to %zu characters)",
                            static_cast<int>(name.size() > 64 ? 64 : name.size()), name.data(),
                            sizeof can.interface - 6);
            }
            std::memcpy(can.interface, name.data(), name.size());
            can.interface[name.size()] = '\0';
        }
        return boolean(*t, "can", "required", can.required, Need::kOptional) &&
               number(*t, "can", "enable_timeout", kCanEnableTimeout, can.enable_timeout, Need::kOptional);
    }

    // [realtime]: optional, every key too (defaults in RealtimeConfig). Not part of cell_hash().
    bool read_realtime(const toml::table& root, RealtimeConfig& rt) {
        rt = RealtimeConfig{};
        const toml::table* t = nullptr;
        if (!table(root, "", "realtime", Need::kOptional, t)) return false;
        if (t == nullptr) return true;
        static constexpr const char* kKeys[] = {"mode",         "control_priority",   "perception_priority",
                                                "control_cpu",  "perception_cpu",     "logger_cpu",
                                                "cycle_budget", "perception_timeout", "table_check_period"};
        if (!check_keys(*t, "realtime", kKeys, count_of(kKeys), "[realtime]")) return false;
        if (t->get("mode") != nullptr) {
            int mode = 0;
            if (!choice(*t, "realtime", "mode", kRunModeNames, count_of(kRunModeNames), mode)) return false;
            rt.mode = static_cast<RunMode>(mode);
        }
        return integer(*t, "realtime", "control_priority", 1, 99, rt.control_priority, Need::kOptional) &&
               integer(*t, "realtime", "perception_priority", 1, 99, rt.perception_priority, Need::kOptional) &&
               integer(*t, "realtime", "control_cpu", -1, kMaxCpuIndex, rt.control_cpu, Need::kOptional) &&
               integer(*t, "realtime", "perception_cpu", -1, kMaxCpuIndex, rt.perception_cpu, Need::kOptional) &&
               integer(*t, "realtime", "logger_cpu", -1, kMaxCpuIndex, rt.logger_cpu, Need::kOptional) &&
               number(*t, "realtime", "cycle_budget", kCycleBudget, rt.cycle_budget, Need::kOptional) &&
               number(*t, "realtime", "perception_timeout", kPerceptionTimeout, rt.perception_timeout,
                      Need::kOptional) &&
               number(*t, "realtime", "table_check_period", kTableCheckPeriod, rt.table_check_period, Need::kOptional);
    }

    // [table]: optional, and so is its key. Not part of cell_hash().
    bool read_table_signing(const toml::table& root, TableSigningConfig& signing) {
        signing = TableSigningConfig{};
        const toml::table* t = nullptr;
        if (!table(root, "", "table", Need::kOptional, t)) return false;
        if (t == nullptr) return true;
        static constexpr const char* kKeys[] = {"public_key"};
        return check_keys(*t, "table", kKeys, count_of(kKeys), "[table]") &&
               optional_path(*t, "table", "public_key", signing.public_key_path);
    }

    // [perception]: optional, and so is each key (defaults in PerceptionConfig). Not part of cell_hash().
    bool read_perception(const toml::table& root, PerceptionConfig& perception) {
        perception = PerceptionConfig{};
        const toml::table* t = nullptr;
        if (!table(root, "", "perception", Need::kOptional, t)) return false;
        if (t == nullptr) return true;
        static constexpr const char* kKeys[] = {"gauss_newton_iterations",
                                                "integrator_steps",
                                                "prediction_step",
                                                "prediction_horizon",
                                                "robust_loss",
                                                "robust_scale",
                                                "commit_probability",
                                                "deadline_margin",
                                                "min_observations",
                                                "drag",
                                                "drag_prior",
                                                "drag_prior_sigma",
                                                "commit_covers",
                                                "mode",
                                                "reaim_threshold"};
        PerceptionConfig& p = perception;
        if (!check_keys(*t, "perception", kKeys, count_of(kKeys), "[perception]") ||
            !integer(*t, "perception", "gauss_newton_iterations", 1, kMaxGaussNewtonIterations,
                     p.gauss_newton_iterations, Need::kOptional) ||
            !integer(*t, "perception", "integrator_steps", 1, kMaxIntegratorSteps, p.integrator_steps,
                     Need::kOptional) ||
            !number(*t, "perception", "prediction_step", kPredictionStep, p.prediction_step, Need::kOptional) ||
            !number(*t, "perception", "prediction_horizon", kPredictionHorizon, p.prediction_horizon,
                    Need::kOptional) ||
            !number(*t, "perception", "robust_scale", kRobustScale, p.robust_scale, Need::kOptional) ||
            !number(*t, "perception", "commit_probability", kCommitProbability, p.commit_probability,
                    Need::kOptional) ||
            !number(*t, "perception", "deadline_margin", kDeadlineMargin, p.deadline_margin, Need::kOptional) ||
            !integer(*t, "perception", "min_observations", 3, kPerceptionWindowCapacity, p.min_observations,
                     Need::kOptional) ||
            !boolean(*t, "perception", "drag", p.drag, Need::kOptional) ||
            !boolean(*t, "perception", "commit_covers", p.commit_covers, Need::kOptional) ||
            !number(*t, "perception", "drag_prior", kDragCoefficient, p.drag_prior, Need::kOptional) ||
            !number(*t, "perception", "drag_prior_sigma", kDragCoefficient, p.drag_prior_sigma, Need::kOptional) ||
            !number(*t, "perception", "reaim_threshold", kReaimThreshold, p.reaim_threshold, Need::kOptional)) {
            return false;
        }
        if (t->get("mode") != nullptr) {
            int mode = 0;
            if (!choice(*t, "perception", "mode", kInterceptModeNames, count_of(kInterceptModeNames), mode))
                return false;
            p.mode = static_cast<InterceptMode>(mode);
        }
        if (t->get("robust_loss") != nullptr) {
            int loss = 0;
            if (!choice(*t, "perception", "robust_loss", kRobustLossNames, count_of(kRobustLossNames), loss)) {
                return false;
            }
            p.robust_loss = static_cast<RobustLoss>(loss);
        }
        if (p.prediction_step >= p.prediction_horizon) {
            return fail(ConfigStatus::kInconsistent, line_of(t->get("prediction_step")),
                        "perception.prediction_step = %g must be smaller than perception.prediction_horizon = %g",
                        p.prediction_step, p.prediction_horizon);
        }
        return true;
    }

    bool read_robot(const toml::table& root, RobotConfig& robot) {
        const toml::table* t = nullptr;
        if (!table(root, "", "robot", Need::kRequired, t)) return false;
        static constexpr const char* kKeys[] = {"urdf",     "variant",         "inertials",        "base_xy",
                                                "base_yaw", "pedestal_height", "pedestal_half_xy", "home",
                                                "limits",   "drives"};
        if (!check_keys(*t, "robot", kKeys, count_of(kKeys), "[robot]")) return false;

        std::string_view urdf;
        std::uint32_t urdf_line = 0;
        if (!string(*t, "robot", "urdf", urdf, urdf_line)) return false;
        if (!resolve_urdf(urdf, urdf_line, robot.urdf_path)) return false;

        int variant = 0;
        if (!choice(*t, "robot", "variant", kRobotVariants, count_of(kRobotVariants), variant)) return false;
        std::snprintf(robot.variant, sizeof robot.variant, "%s", kRobotVariants[variant]);

        int inertials = 0;
        if (!choice(*t, "robot", "inertials", kInertialSetNames, count_of(kInertialSetNames), inertials)) return false;
        robot.inertials = static_cast<InertialSet>(inertials);

        if (!numbers(*t, "robot", "base_xy", 2, kCoordinate, robot.base_xy.data())) return false;
        if (!number(*t, "robot", "base_yaw", kYaw, robot.base_yaw)) return false;
        if (!number(*t, "robot", "pedestal_height", kPedestalHeight, robot.pedestal_height)) return false;
        if (!numbers(*t, "robot", "pedestal_half_xy", 2, kPedestalHalf, robot.pedestal_half_xy.data())) return false;
        if (robot.pedestal_height > 0.0) {
            for (int i = 0; i < 2; ++i) {
                if (robot.pedestal_half_xy[i] > 0.0) continue;
                return fail(ConfigStatus::kInconsistent,
                            element_line(*t, "pedestal_half_xy", static_cast<std::size_t>(i)),
                            "robot.pedestal_half_xy[%d] = 0 is out of range: must be > 0 when robot.pedestal_height "
                            "(%.10g) > 0",
                            i, robot.pedestal_height);
            }
        }

        if (!read_limits(*t, robot.limits) || !read_drives(*t, robot.drives)) return false;

        if (!numbers(*t, "robot", "home", kJointCount, kJointAngle, robot.home.data())) return false;
        for (int i = 0; i < kJointCount; ++i) {
            if (robot.home[i] >= robot.limits.lower[i] && robot.home[i] <= robot.limits.upper[i]) continue;
            return fail(ConfigStatus::kOutOfRange, element_line(*t, "home", static_cast<std::size_t>(i)),
                        "robot.home[%d] = %.10g is out of range: must be within robot.limits.lower[%d] .. "
                        "robot.limits.upper[%d] (%.10g .. %.10g rad)",
                        i, robot.home[i], i, i, robot.limits.lower[i], robot.limits.upper[i]);
        }
        return true;
    }

    bool read_limits(const toml::table& robot, JointLimits& limits) {
        const toml::table* t = nullptr;
        if (!table(robot, "robot", "limits", Need::kRequired, t)) return false;
        static constexpr const char* kKeys[] = {"lower", "upper", "velocity", "acceleration", "jerk"};
        if (!check_keys(*t, "robot.limits", kKeys, count_of(kKeys), "[robot.limits]")) return false;
        if (!numbers(*t, "robot.limits", "lower", kJointCount, kJointAngle, limits.lower.data())) return false;
        if (!numbers(*t, "robot.limits", "upper", kJointCount, kJointAngle, limits.upper.data())) return false;
        for (int i = 0; i < kJointCount; ++i) {
            if (limits.lower[i] < limits.upper[i]) continue;
            return fail(ConfigStatus::kInconsistent, element_line(*t, "upper", static_cast<std::size_t>(i)),
                        "robot.limits.upper[%d] = %.10g is out of range: must be > robot.limits.lower[%d] (%.10g)", i,
                        limits.upper[i], i, limits.lower[i]);
        }
        return numbers(*t, "robot.limits", "velocity", kJointCount, kJointVelocity, limits.velocity.data()) &&
               numbers(*t, "robot.limits", "acceleration", kJointCount, kJointAcceleration,
                       limits.acceleration.data()) &&
               numbers(*t, "robot.limits", "jerk", kJointCount, kJointJerk, limits.jerk.data());
    }

    // [robot.drives]: optional; inside it only `torque` is required. Not part of cell_hash().
    bool read_drives(const toml::table& robot, DriveConfig& drives) {
        drives = DriveConfig{};
        const toml::table* t = nullptr;
        if (!table(robot, "robot", "drives", Need::kOptional, t)) return false;
        if (t == nullptr) return true;
        static constexpr const char* kKeys[] = {"torque",   "torque_at_max_speed", "viscous",       "coulomb",
                                                "armature", "servo_bandwidth",     "tracking_limit"};
        auto optional_joints = [&](const char* key, const Range& range, JointVector& out) {
            return t->get(key) == nullptr || numbers(*t, "robot.drives", key, kJointCount, range, out.data());
        };
        drives.present = true;
        return check_keys(*t, "robot.drives", kKeys, count_of(kKeys), "[robot.drives]") &&
               numbers(*t, "robot.drives", "torque", kJointCount, kDriveTorque, drives.torque.data()) &&
               optional_joints("torque_at_max_speed", kTorqueFraction, drives.torque_at_max_speed) &&
               optional_joints("viscous", kFrictionViscous, drives.viscous) &&
               optional_joints("coulomb", kFrictionCoulomb, drives.coulomb) &&
               optional_joints("armature", kArmature, drives.armature) &&
               number(*t, "robot.drives", "servo_bandwidth", kServoBandwidth, drives.servo_bandwidth,
                      Need::kOptional) &&
               optional_joints("tracking_limit", kTrackingLimit, drives.tracking_limit);
    }

    bool read_shield(const toml::table& root, ShieldConfig& shield) {
        const toml::table* t = nullptr;
        if (!table(root, "", "shield", Need::kRequired, t)) return false;
        static constexpr const char* kKeys[] = {"side", "thickness", "offset", "mass"};
        return check_keys(*t, "shield", kKeys, count_of(kKeys), "[shield]") &&
               number(*t, "shield", "side", kShieldSide, shield.side) &&
               number(*t, "shield", "thickness", kShieldThickness, shield.thickness) &&
               number(*t, "shield", "offset", kShieldOffset, shield.offset) &&
               number(*t, "shield", "mass", kShieldMass, shield.mass);
    }

    // [ball]: radius required; restitution and friction (the simulator's contacts, not hashed) optional.
    bool read_ball(const toml::table& root, CellConfig& cell) {
        const toml::table* t = nullptr;
        if (!table(root, "", "ball", Need::kRequired, t)) return false;
        static constexpr const char* kKeys[] = {"radius", "restitution", "friction"};
        cell.ball_contact = BallContactConfig{};
        return check_keys(*t, "ball", kKeys, count_of(kKeys), "[ball]") &&
               number(*t, "ball", "radius", kBallRadius, cell.ball_radius) &&
               number(*t, "ball", "restitution", kBallRestitution, cell.ball_contact.restitution, Need::kOptional) &&
               number(*t, "ball", "friction", kBallFriction, cell.ball_contact.friction, Need::kOptional);
    }

    bool read_protected_object(const toml::table& root, AxisBox& box) {
        const toml::table* t = nullptr;
        if (!table(root, "", "protected_object", Need::kRequired, t)) return false;
        static constexpr const char* kKeys[] = {"center", "half"};
        return check_keys(*t, "protected_object", kKeys, count_of(kKeys), "[protected_object]") &&
               numbers(*t, "protected_object", "center", 3, kCoordinate, box.center.data()) &&
               numbers(*t, "protected_object", "half", 3, kBoxHalf, box.half.data());
    }

    bool read_domes(const toml::table& root, CellConfig& cell) {
        DomeConfig& domes = cell.domes;
        const toml::table* t = nullptr;
        if (!table(root, "", "domes", Need::kRequired, t)) return false;
        static constexpr const char* kKeys[] = {"center",      "inner_half", "outer_half",        "inner_faces",
                                                "outer_faces", "cell_size",  "targets_per_tunnel"};
        if (!check_keys(*t, "domes", kKeys, count_of(kKeys), "[domes]")) return false;
        if (!numbers(*t, "domes", "center", 3, kCoordinate, domes.center.data())) return false;
        if (!numbers(*t, "domes", "inner_half", 3, kBoxHalf, domes.inner_half.data())) return false;
        if (!numbers(*t, "domes", "outer_half", 3, kBoxHalf, domes.outer_half.data())) return false;
        static constexpr const char* kAxis = "xyz";
        for (int i = 0; i < 3; ++i) {
            if (domes.inner_half[i] < domes.outer_half[i]) continue;
            return fail(ConfigStatus::kInconsistent, element_line(*t, "inner_half", static_cast<std::size_t>(i)),
                        "domes.inner_half[%d] = %.10g is out of range: the inner dome must lie strictly inside the "
                        "outer one, so it must be < domes.outer_half[%d] (%.10g) along %c",
                        i, domes.inner_half[i], i, domes.outer_half[i], kAxis[i]);
        }
        // The protected object must fit inside the inner dome (which approximates it).
        const AxisBox& object = cell.protected_object;
        const toml::node* po_node = root.get("protected_object");
        const toml::table* po = po_node != nullptr ? po_node->as_table() : nullptr;
        for (int i = 0; i < 3; ++i) {
            const double lo = object.center[i] - object.half[i];
            const double hi = object.center[i] + object.half[i];
            const double dlo = domes.center[i] - domes.inner_half[i];
            const double dhi = domes.center[i] + domes.inner_half[i];
            constexpr double kSlack = 1e-9;  // m, rounding of values written to 3 decimals
            if (lo >= dlo - kSlack && hi <= dhi + kSlack) continue;
            return fail(ConfigStatus::kInconsistent,
                        po != nullptr ? element_line(*po, "half", static_cast<std::size_t>(i)) : 0,
                        "protected_object.half[%d]: the protected object spans %.10g .. %.10g along %c, outside the "
                        "inner dome (domes.center[%d] +- domes.inner_half[%d] = %.10g .. %.10g); the inner dome must "
                        "enclose it",
                        i, lo, hi, kAxis[i], i, i, dlo, dhi);
        }
        if (!faces(*t, "domes", "inner_faces", domes.inner_faces)) return false;
        if (!faces(*t, "domes", "outer_faces", domes.outer_faces)) return false;

        const toml::node* size = t->get("cell_size");
        if (size == nullptr) return missing(*t, "domes", "cell_size");
        constexpr Range kAnyLength{-1e300, 1e300, false, false, "m"};  // type and finiteness only
        double cell_size = 0.0;
        if (!number_value(*size, "domes.cell_size", kAnyLength, cell_size)) return false;
        if (!(cell_size > 0.0 && cell_size < cell.shield.side)) {
            return fail(ConfigStatus::kOutOfRange, line_of(*size),
                        "domes.cell_size = %.10g is out of range: must be > 0 and < shield.side (%.10g)", cell_size,
                        cell.shield.side);
        }
        domes.cell_size = cell_size;
        return integer(*t, "domes", "targets_per_tunnel", 1, kMaxTargetsPerTunnel, domes.targets_per_tunnel);
    }

    bool read_obstacles(const toml::table& root, CellConfig& cell) {
        cell.obstacle_count = 0;
        const toml::node* node = root.get("obstacles");
        if (node == nullptr) return true;
        const toml::array* array = node->as_array();
        if (array == nullptr) {
            return fail(ConfigStatus::kWrongType, line_of(*node),
                        "obstacles is %s: must be an array of tables, written [[obstacles]]", type_phrase(*node));
        }
        if (array->size() > static_cast<std::size_t>(kMaxObstacles)) {
            return fail(ConfigStatus::kOutOfRange, line_of(array->get(static_cast<std::size_t>(kMaxObstacles))),
                        "obstacles has %zu entries: at most %d are allowed (kMaxObstacles)", array->size(),
                        kMaxObstacles);
        }
        for (std::size_t i = 0; i < array->size(); ++i) {
            const toml::node& element = *array->get(i);
            const Key base = indexed("obstacles", i);
            const toml::table* t = element.as_table();
            if (t == nullptr) {
                return fail(ConfigStatus::kWrongType, line_of(element), "%s is %s: must be a table ([[obstacles]])",
                            base.text, type_phrase(element));
            }
            Obstacle& o = cell.obstacles[i];
            o = Obstacle{};
            // The kind first: which other keys are allowed depends on it.
            if (t->get("kind") == nullptr) return missing(*t, base.text, "kind");
            int kind = 0;
            if (!choice(*t, base.text, "kind", kObstacleKindNames, count_of(kObstacleKindNames), kind)) return false;
            o.kind = static_cast<ObstacleKind>(kind);
            if (o.kind == ObstacleKind::kCylinder) {
                static constexpr const char* kKeys[] = {"kind", "name", "foot", "radius", "height"};
                if (!check_keys(*t, base.text, kKeys, count_of(kKeys), "an obstacle of kind \"cylinder\"")) {
                    return false;
                }
            } else {
                static constexpr const char* kKeys[] = {"kind", "name", "center", "half"};
                if (!check_keys(*t, base.text, kKeys, count_of(kKeys), "an obstacle of kind \"box\"")) return false;
            }
            if (!identifier(*t, base.text, "name", o.name, sizeof o.name)) return false;
            for (std::size_t j = 0; j < i; ++j) {
                if (std::strcmp(cell.obstacles[j].name, o.name) != 0) continue;
                return fail(ConfigStatus::kInconsistent, line_of(t->get("name")),
                            "%s.name = \"%s\" is already the name of obstacles[%zu]: names must be unique", base.text,
                            o.name, j);
            }
            if (o.kind == ObstacleKind::kCylinder) {
                if (!numbers(*t, base.text, "foot", 3, kCoordinate, o.center.data()) ||
                    !number(*t, base.text, "radius", kObstacleRadius, o.radius) ||
                    !number(*t, base.text, "height", kObstacleHeight, o.height)) {
                    return false;
                }
            } else {
                if (!numbers(*t, base.text, "center", 3, kCoordinate, o.center.data()) ||
                    !numbers(*t, base.text, "half", 3, kObstacleHalf, o.half.data())) {
                    return false;
                }
            }
            cell.obstacle_count = static_cast<int>(i) + 1;
        }
        return true;
    }

    bool read_collision(const toml::table& root, CollisionConfig& collision) {
        collision = CollisionConfig{};
        const toml::table* t = nullptr;
        if (!table(root, "", "collision", Need::kOptional, t)) return false;
        if (t == nullptr) return true;
        static constexpr const char* kKeys[] = {"margin", "self_margin", "max_joint_step", "floor"};
        return check_keys(*t, "collision", kKeys, count_of(kKeys), "[collision]") &&
               number(*t, "collision", "margin", kMargin, collision.margin, Need::kOptional) &&
               number(*t, "collision", "self_margin", kMargin, collision.self_margin, Need::kOptional) &&
               number(*t, "collision", "max_joint_step", kJointStep, collision.max_joint_step, Need::kOptional) &&
               boolean(*t, "collision", "floor", collision.floor, Need::kOptional);
    }

    bool read_planner(const toml::table& root, CellConfig& cell) {
        PlannerConfig& planner = cell.planner;
        planner = PlannerConfig{};
        const toml::table* t = nullptr;
        if (!table(root, "", "planner", Need::kOptional, t)) return false;
        if (t != nullptr) {
            static constexpr const char* kKeys[] = {"pose_tolerance_position", "pose_tolerance_angle", "max_duration"};
            if (!check_keys(*t, "planner", kKeys, count_of(kKeys), "[planner]") ||
                !number(*t, "planner", "pose_tolerance_position", kPositionTolerance, planner.pose_tolerance_position,
                        Need::kOptional) ||
                !number(*t, "planner", "pose_tolerance_angle", kAngleTolerance, planner.pose_tolerance_angle,
                        Need::kOptional) ||
                !number(*t, "planner", "max_duration", kMaxDuration, planner.max_duration, Need::kOptional)) {
                return false;
            }
        }
        // Whether a shield this far off still covers a tunnel is decided tunnel by tunnel, target
        // by target, by the coverage analysis (tables/CELL-SIZE.md), not by a rule of thumb here.
        return true;
    }

private:
    template <typename T, std::size_t N>
    static constexpr int count_of(const T (&)[N]) {
        return static_cast<int>(N);
    }

    // `value` relative to the folder of the cell.toml (absolute paths are kept).
    bool resolve_relative(const char* key, std::string_view value, std::uint32_t line, char (&out)[kPathCapacity]) {
        const int shown = static_cast<int>(value.size() > 96 ? 96 : value.size());
        std::size_t dir_length = 0;
        if (value.front() != '/') {
            const char* slash = std::strrchr(path_, '/');
            dir_length = slash == nullptr ? 0 : static_cast<std::size_t>(slash - path_) + 1;
        }
        if (dir_length + value.size() >= sizeof out) {
            return fail(ConfigStatus::kOutOfRange, line,
                        "%s = \"%.*s\" resolves to a path of %zu characters: at most %zu are allowed", key, shown,
                        value.data(), dir_length + value.size(), sizeof out - 1);
        }
        std::memcpy(out, path_, dir_length);
        std::memcpy(out + dir_length, value.data(), value.size());
        out[dir_length + value.size()] = '\0';
        return true;
    }

    // robot.urdf relative to the folder of the cell.toml, and a readable file.
    bool resolve_urdf(std::string_view urdf, std::uint32_t line, char (&out)[kPathCapacity]) {
        const int shown = static_cast<int>(urdf.size() > 96 ? 96 : urdf.size());
        if (urdf.empty()) {
            return fail(ConfigStatus::kOutOfRange, line,
                        "robot.urdf is empty: must name the robot's URDF file (relative to the folder of this file)");
        }
        if (!resolve_relative("robot.urdf", urdf, line, out)) return false;

        std::FILE* file = std::fopen(out, "rb");
        if (file == nullptr) {
            return fail(ConfigStatus::kUrdfError, line, "robot.urdf = \"%.*s\": cannot open %s: %s", shown, urdf.data(),
                        out, std::strerror(errno));
        }
        unsigned char chunk[4096];
        std::size_t total = 0;
        std::size_t got = 0;
        while ((got = std::fread(chunk, 1, sizeof chunk, file)) > 0 && total <= kMaxUrdfBytes) total += got;
        const bool read_error = std::ferror(file) != 0;
        const int saved_errno = errno;
        std::fclose(file);
        if (read_error) {
            return fail(ConfigStatus::kUrdfError, line, "robot.urdf = \"%.*s\": cannot read %s: %s", shown, urdf.data(),
                        out, std::strerror(saved_errno));
        }
        if (total == 0) {
            return fail(ConfigStatus::kUrdfError, line, "robot.urdf = \"%.*s\": %s is empty", shown, urdf.data(), out);
        }
        if (total > kMaxUrdfBytes) {
            return fail(ConfigStatus::kUrdfError, line, "robot.urdf = \"%.*s\": %s is larger than %zu bytes", shown,
                        urdf.data(), out, kMaxUrdfBytes);
        }
        return true;
    }

    const char* path_;
    ErrorText& error_;
    ConfigStatus status_ = ConfigStatus::kOk;
};

}  // namespace cell_toml_detail

// A TOML syntax error as a message naming the file, line and column (every TOML file we read).
inline void set_toml_syntax_error(const toml::parse_error& e, const char* path, ErrorText& error) {
    const std::string_view what = e.description();
    error.set("%s: TOML syntax error at line %u, column %u: %.*s", path, static_cast<unsigned>(e.source().begin.line),
              static_cast<unsigned>(e.source().begin.column), static_cast<int>(what.size()), what.data());
}

// Where a byte >= 0x80 stands outside a comment: line and column (1-based; the column counts
// bytes), or line 0 when there is none. toml++ 3.3 (Debian 12) reaches __builtin_unreachable on
// most non-ASCII characters it tests for whitespace (is_non_ascii_horizontal_whitespace: found by
// the cell_config and hand_eye fuzz targets; upstream marzer/tomlplusplus #190 and #295, fixed
// after 3.3). It tests them in bare keys, in values it scans ahead (a quote right after a number
// does not open a string there) and after a line-ending backslash in a multi-line string, but
// never inside a comment. So parry's TOML files are ASCII but for their comments, and every
// TOML text we read is checked here first. Strings are followed only to tell a comment's '#'
// from one inside a string: a quote this takes for an opening one, wrongly or not, can only
// make it refuse more.
struct TextPosition {
    unsigned line = 0;
    unsigned column = 0;
};
[[nodiscard]] inline TextPosition toml_non_ascii_outside_comments(std::string_view text) {
    const auto opens = [&](std::size_t i, char quote) {
        return i + 2 < text.size() && text[i] == quote && text[i + 1] == quote && text[i + 2] == quote;
    };
    // A closing triple quote may follow up to two quotes of the string: the run's last three close it.
    const auto run_end = [&](std::size_t i, char quote) {
        while (i + 1 < text.size() && text[i + 1] == quote) ++i;
        return i;
    };
    enum class Mode { kCode, kComment, kBasic, kLiteral, kMultilineBasic, kMultilineLiteral };
    Mode mode = Mode::kCode;
    TextPosition at{1, 1};
    for (std::size_t i = 0; i < text.size(); ++i) {
        const char c = text[i];
        if (static_cast<unsigned char>(c) >= 0x80 && mode != Mode::kComment) return at;
        std::size_t last = i;  // the last byte of this token
        switch (mode) {
            case Mode::kCode:
                if (c == '#') {
                    mode = Mode::kComment;
                } else if (opens(i, '"') || opens(i, '\'')) {
                    mode = c == '"' ? Mode::kMultilineBasic : Mode::kMultilineLiteral;
                    last = i + 2;
                } else if (c == '"') {
                    mode = Mode::kBasic;
                } else if (c == '\'') {
                    mode = Mode::kLiteral;
                }
                break;
            case Mode::kComment:
                if (c == '\n') mode = Mode::kCode;
                break;
            case Mode::kBasic:  // a newline ends it too: unterminated, toml++ says so
                if (c == '\\' && i + 1 < text.size() && text[i + 1] == '"')
                    last = i + 1;
                else if (c == '\\' && i + 1 < text.size() && text[i + 1] == '\\')
                    last = i + 1;
                else if (c == '"' || c == '\n')
                    mode = Mode::kCode;
                break;
            case Mode::kLiteral:
                if (c == '\'' || c == '\n') mode = Mode::kCode;
                break;
            case Mode::kMultilineBasic:
                if (c == '\\' && i + 1 < text.size() && (text[i + 1] == '"' || text[i + 1] == '\\')) {
                    last = i + 1;
                } else if (opens(i, '"')) {
                    last = run_end(i, '"');
                    mode = Mode::kCode;
                }
                break;
            case Mode::kMultilineLiteral:
                if (opens(i, '\'')) {
                    last = run_end(i, '\'');
                    mode = Mode::kCode;
                }
                break;
        }
        for (; i <= last; ++i) {  // the token's bytes are ASCII: quotes, backslashes, a newline
            if (text[i] == '\n') {
                ++at.line;
                at.column = 1;
            } else {
                ++at.column;
            }
        }
        --i;
    }
    return {};
}

// toml::parse with the guard above; false with `error` set ("<path>: TOML syntax error at line L,
// column C: ...") when the text is not TOML.
[[nodiscard]] inline bool parse_toml_text(std::string_view text, const char* path, toml::parse_result& out,
                                          ErrorText& error) {
    const TextPosition bad = toml_non_ascii_outside_comments(text);
    if (bad.line != 0) {
        error.set(
            "%s: line %u, column %u: a non-ASCII character outside a comment (parry's TOML files are ASCII "
            "but for their comments)",
            path, bad.line, bad.column);
        return false;
    }
    out = toml::parse(text, std::string_view(path));
    if (!out) {
        set_toml_syntax_error(out.error(), path, error);
        return false;
    }
    return true;
}

// Parses and validates the text of a cell config; `path` names it in messages and anchors its
// relative paths (robot.urdf, [camera] calibration). Same results as load_cell_config.
[[nodiscard]] inline ConfigStatus parse_cell_config(std::string_view text, const char* path, CellConfig& out,
                                                    ErrorText& error) {
    error = ErrorText{};
    toml::parse_result parsed;
    if (!parse_toml_text(text, path, parsed, error)) return ConfigStatus::kSyntaxError;

    cell_toml_detail::Reader reader(path, error);
    CellConfig cell;
    if (!reader.read_cell(parsed.table(), cell)) return reader.status();
    out = cell;
    return ConfigStatus::kOk;
}

// Parses and validates `path` (a board/<cell>/cell.toml). On kOk, `out` holds the cell and
// `error` is empty; otherwise `out` is untouched and `error` says what is wrong and where.
[[nodiscard]] inline ConfigStatus load_cell_config(const char* path, CellConfig& out, ErrorText& error) {
    error = ErrorText{};
    if (path == nullptr || path[0] == '\0') {
        error.set("cell config: no path given");
        return ConfigStatus::kFileError;
    }
    std::FILE* file = std::fopen(path, "rb");
    if (file == nullptr) {
        error.set("%s: cannot open: %s", path, std::strerror(errno));
        return ConfigStatus::kFileError;
    }
    std::string text;
    char chunk[4096];
    std::size_t got = 0;
    while ((got = std::fread(chunk, 1, sizeof chunk, file)) > 0 && text.size() <= kMaxCellTomlBytes) {
        text.append(chunk, got);
    }
    const bool read_error = std::ferror(file) != 0;
    const int saved_errno = errno;
    std::fclose(file);
    if (read_error) {
        error.set("%s: cannot read: %s", path, std::strerror(saved_errno));
        return ConfigStatus::kFileError;
    }
    if (text.size() > kMaxCellTomlBytes) {
        error.set("%s: larger than %zu bytes; a cell.toml is a few kilobytes", path, kMaxCellTomlBytes);
        return ConfigStatus::kFileError;
    }
    return parse_cell_config(text, path, out, error);
}

}  // namespace parry
