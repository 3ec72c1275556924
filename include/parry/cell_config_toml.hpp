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
// No exceptions, no RTTI: the loader lives in the core library (src/core/cell_toml_*.cpp, one
// file per group of sections, toml++ in its noexcept mode), shared by firmware and host tools. It
// does allocate (toml++ builds a DOM, the file is read into a string): call it at start-up, before
// the real-time loop locks its memory.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "parry/cell_config.hpp"
#include "parry/error_text.hpp"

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

[[nodiscard]] const char* config_status_name(ConfigStatus status);

inline constexpr std::size_t kMaxCellTomlBytes = 1024 * 1024;

// Values the schema accepts for the enumerated keys, in the order of their enums.
inline constexpr const char* kInertialSetNames[] = {"paper-model", "estimate-250kg"};
inline constexpr const char* kObstacleKindNames[] = {"cylinder", "box"};
inline constexpr const char* kCameraSourceNames[] = {"v4l2", "replay", "shm"};
inline constexpr const char* kCalibrationFormatNames[] = {"nominal", "opencv-yaml", "zed-conf"};
inline constexpr const char* kRobotVariants[] = {"6/1.2", "10/1.2", "6/1.45", "8/1.45", "10/1.45"};
// Parses and validates the text of a cell config; `path` names it in messages and anchors its
// relative paths (robot.urdf, [camera] calibration). Same results as load_cell_config.
[[nodiscard]] ConfigStatus parse_cell_config(std::string_view text, const char* path, CellConfig& out,
                                             ErrorText& error);

// Parses and validates `path` (a board/<cell>/cell.toml). On kOk, `out` holds the cell and
// `error` is empty; otherwise `out` is untouched and `error` says what is wrong and where.
[[nodiscard]] ConfigStatus load_cell_config(const char* path, CellConfig& out, ErrorText& error);

}  // namespace parry
