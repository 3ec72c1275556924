#pragma once
// The cell config's reader, private to the core library: the value rules (Range and the limits of
// each section), key paths for messages, and the Reader whose section methods live one group per
// file: cell_toml_robot.cpp, cell_toml_workspace.cpp (domes, obstacles, collision, planner),
// cell_toml_camera.cpp, cell_toml_runtime.cpp (egm, can, realtime, perception, table) and the
// typed value readers in cell_toml_reader.cpp. Each records the first error only (Reader::fail).
#include <Eigen/Core>
#include <cstdarg>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string_view>

#include "core/toml_text.hpp"
#include "parry/cell_config.hpp"
#include "parry/cell_config_toml.hpp"
#include "parry/cell_hash.hpp"
#include "parry/dome.hpp"
#include "parry/error_text.hpp"
#include "parry/joints.hpp"

namespace parry::cell_toml_detail {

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
                    const char* label);

    bool missing(const toml::table& table, const char* table_path, const char* key);

    // `out` = the sub-table, or nullptr if it is optional and absent.
    bool table(const toml::table& parent, const char* parent_path, const char* key, Need need, const toml::table*& out);

    // ---- scalars ----

    bool number_value(const toml::node& node, const char* key, const Range& range, double& out);

    bool number(const toml::table& table, const char* table_path, const char* key, const Range& range, double& out,
                Need need = Need::kRequired);

    // A fixed-length array of numbers.
    bool numbers(const toml::table& table, const char* table_path, const char* key, std::size_t count,
                 const Range& range, double* out);

    bool integer(const toml::table& table, const char* table_path, const char* key, std::int64_t lo, std::int64_t hi,
                 int& out, Need need = Need::kRequired);

    bool boolean(const toml::table& table, const char* table_path, const char* key, bool& out, Need need);

    bool string(const toml::table& table, const char* table_path, const char* key, std::string_view& out,
                std::uint32_t& line);

    // A string that must be one of `choices`; `index` = its position.
    bool choice(const toml::table& table, const char* table_path, const char* key, const char* const* choices,
                int count, int& index);

    // A short identifier copied into a fixed buffer: 1..capacity-1 characters of [A-Za-z0-9._-].
    bool identifier(const toml::table& table, const char* table_path, const char* key, char* out, std::size_t capacity);

    // An IPv4 address in dotted-decimal text ("192.168.125.1"), copied into `out` (NUL-ended).
    // Unicast host addresses only; "0.0.0.0" (every interface) only where `allow_any`.
    bool ipv4_address(const toml::table& table, const char* table_path, const char* key, bool allow_any,
                      char (&out)[kIpv4TextCapacity], Need need);

    // Four decimal octets 0..255 separated by dots, no leading zeros (they read as octal elsewhere).
    [[nodiscard]] static bool parse_ipv4(std::string_view text, std::uint32_t& address);

    // A non-empty list of distinct face names ("+x", "-x", "+y", "-y", "+z", "-z").
    bool faces(const toml::table& table, const char* table_path, const char* key, FaceMask& out);

    // ---- sections ----

    bool read_cell(const toml::table& root, CellConfig& cell);

    // [camera]: optional, and so is each key (defaults in CameraConfig). Not part of cell_hash().
    bool read_camera(const toml::table& root, CameraConfig& camera);

    // Cross-checks of [camera] values that are fine one by one.
    bool check_camera(const toml::table& t, const CameraConfig& camera);

    // A calibration file's format from its name when the cell does not say: *.yaml/*.yml are
    // OpenCV's, *.conf the ZED's; anything else stays kNominal (and is then refused).
    [[nodiscard]] static CalibrationFormat format_from_name(const char* path);

    // An optional enumerated string; `index` keeps its default when absent.
    bool optional_choice(const toml::table& table, const char* table_path, const char* key, const char* const* choices,
                         int count, int& index);

    // An optional non-empty string copied into a fixed buffer.
    bool optional_text(const toml::table& table, const char* table_path, const char* key, char* out,
                       std::size_t capacity);

    // An optional file name, resolved relative to the folder of the cell.toml.
    bool optional_path(const toml::table& table, const char* table_path, const char* key, char (&out)[kPathCapacity]);

    bool optional_numbers(const toml::table& table, const char* table_path, const char* key, const Range (&ranges)[3],
                          double (&out)[3]);

    bool optional_vector(const toml::table& table, const char* table_path, const char* key, const Range& range,
                         Eigen::Vector3d& out);

    // [egm]: optional, and so is each key (defaults in EgmConfig). Not part of cell_hash().
    bool read_egm(const toml::table& root, EgmConfig& egm);

    // [can]: optional, every key too (defaults in CanConfig). Not part of cell_hash().
    bool read_can(const toml::table& root, CanConfig& can);

    // [realtime]: optional, every key too (defaults in RealtimeConfig). Not part of cell_hash().
    bool read_realtime(const toml::table& root, RealtimeConfig& rt);

    // [table]: optional, and so is its key. Not part of cell_hash().
    bool read_table_signing(const toml::table& root, TableSigningConfig& signing);

    // [perception]: optional, and so is each key (defaults in PerceptionConfig). Not part of cell_hash().
    bool read_perception(const toml::table& root, PerceptionConfig& perception);

    bool read_robot(const toml::table& root, RobotConfig& robot);

    bool read_limits(const toml::table& robot, JointLimits& limits);

    // [robot.drives]: optional; inside it only `torque` is required. Not part of cell_hash().
    bool read_drives(const toml::table& robot, DriveConfig& drives);

    bool read_shield(const toml::table& root, ShieldConfig& shield);

    // [ball]: radius required; restitution and friction (the simulator's contacts, not hashed) optional.
    bool read_ball(const toml::table& root, CellConfig& cell);

    bool read_protected_object(const toml::table& root, AxisBox& box);

    bool read_domes(const toml::table& root, CellConfig& cell);

    bool read_obstacles(const toml::table& root, CellConfig& cell);

    bool read_collision(const toml::table& root, CollisionConfig& collision);

    bool read_planner(const toml::table& root, CellConfig& cell);

private:
    template <typename T, std::size_t N>
    static constexpr int count_of(const T (&)[N]) {
        return static_cast<int>(N);
    }

    // `value` relative to the folder of the cell.toml (absolute paths are kept).
    bool resolve_relative(const char* key, std::string_view value, std::uint32_t line, char (&out)[kPathCapacity]);

    // robot.urdf relative to the folder of the cell.toml, and a readable file.
    bool resolve_urdf(std::string_view urdf, std::uint32_t line, char (&out)[kPathCapacity]);

    const char* path_;
    ErrorText& error_;
    ConfigStatus status_ = ConfigStatus::kOk;
};

}  // namespace parry::cell_toml_detail
