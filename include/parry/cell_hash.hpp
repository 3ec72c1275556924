#pragma once
// The identity of a cell as far as a flashed table is concerned.
//
// A table (table_format.hpp) is only valid for the robot, limits, home, domes, obstacles and
// tolerances it was planned for. parry-table writes cell_hash() of its inputs into the table
// header; the firmware recomputes it from the cell.toml it booted with and refuses a table that
// does not match (table_loader.hpp, kCellMismatch).
//
// What goes in, and why:
//   * every value that shapes a trajectory or the dome grid: robot variant, inertial set, base
//     pose, pedestal, home, joint limits (position, velocity, acceleration, jerk), the shield,
//     the protected object, both domes (centre, halves, cut faces, cell size, targets per
//     tunnel), the ball radius, every obstacle's kind and geometry (in file order), the
//     collision margin, step and floor flag, the planner pose tolerances;
//   * then the URDF's bytes (kinematics, collision primitives and inertials all live there).
// What stays out, on purpose:
//   * the text of cell.toml itself: editing a comment, re-ordering keys or writing 0.5 as 5e-1
//     must not invalidate a table that took hours to build;
//   * names (the cell's, the obstacles') and the URDF's path: renaming or moving files changes
//     no trajectory;
//   * the [egm], [perception], [camera], [can] and [realtime] sections: network, perception, bus
//     and scheduling settings are
//     online concerns. Retuning them must not force a 5-hour rebuild.
//   * [robot.drives] and [ball] restitution and friction: only the simulator's physics reads them.
// Changing any geometry value changes the hash (tests/unit/cell_config_test.cpp checks each).
//
// The serialisation is canonical: a version tag, then fixed-width little-endian fields in the
// order below (doubles as their IEEE-754 bit patterns, -0.0 folded onto +0.0, every NaN onto
// one quiet NaN), strings length-prefixed. Changing that order or the field set is a
// kCellHashVersion bump, which deliberately invalidates every table built before.
//
// Firmware-grade: no exceptions, no RTTI, no heap.
#include <cstddef>
#include <cstdint>

#include "parry/cell_config.hpp"
#include "parry/joints.hpp"

namespace parry {

inline constexpr std::uint32_t kCellHashVersion = 1;
// A URDF larger than this is refused by the cell loader, so firmware can hash it from a static
// buffer of this size. The 6/1.2 model with collision primitives is about 8 KB.
inline constexpr std::size_t kMaxUrdfBytes = 256 * 1024;

// The hash of the table-relevant part of `cell` followed by the URDF's bytes (see the top of
// this file): FNV-1a, 64-bit, which detects accidental mismatches, not forgeries. `urdf_bytes`
// may be null when `urdf_size` is 0.
[[nodiscard]] std::uint64_t cell_hash(const CellConfig& cell, const unsigned char* urdf_bytes, std::size_t urdf_size);

enum class FileStatus : std::uint8_t {
    kOk = 0,
    kOpenFailed,  // missing, no permission, ...
    kReadError,   // opened but reading failed (e.g. a directory)
    kTooLarge,    // more bytes than the caller's buffer holds
};

[[nodiscard]] const char* file_status_name(FileStatus status);

// Reads the whole file at `path` into buffer[0, capacity) and sets `size`. kTooLarge if the file
// has more than `capacity` bytes (the buffer then holds the first `capacity`). On failure errno
// is left as the C library set it, for the caller's message. No heap: the caller owns the buffer
// (firmware: a static one of kMaxUrdfBytes).
[[nodiscard]] FileStatus read_small_file(const char* path, unsigned char* buffer, std::size_t capacity,
                                         std::size_t& size);

// cell_hash() with the URDF read from cell.robot.urdf_path into the caller's scratch buffer.
// `hash` is set only when the status is kOk.
[[nodiscard]] FileStatus cell_hash_from_urdf_file(const CellConfig& cell, unsigned char* scratch, std::size_t capacity,
                                                  std::uint64_t& hash);

}  // namespace parry
