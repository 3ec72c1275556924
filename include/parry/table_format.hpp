#pragma once
// The flashed table, byte for byte. Little-endian, fixed layout, no pointers: the firmware maps
// the file read-only and uses these structs in place. tables/FORMAT.md documents the same layout
// for humans; a change here is a format_version bump.
//
//   [TableHeader][DomeSection][tunnel index: u32 x outer*inner][TrajectoryRecord x n][ControlPoint x m]
//
// Every section starts on a kSectionAlignment boundary (zero padding in between), the sections
// are packed in this order (each at the first aligned offset after the previous one), and the
// file is zero-padded to a multiple of kSectionAlignment. Tunnel t = outer_cell *
// inner.cell_count + inner_cell (outer-major). table_loader.hpp validates all of it.
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace parry::table {

inline constexpr char kMagic[8] = {'P', 'A', 'R', 'R', 'Y', 'T', 'B', 'L'};
inline constexpr std::uint32_t kFormatVersion = 1;
inline constexpr std::uint32_t kSectionAlignment = 64;
inline constexpr std::uint32_t kMaxControlPoints = 64;  // per trajectory
inline constexpr std::uint32_t kMaxDegree = 7;

enum class Section : std::uint32_t { kDome = 0, kTunnels = 1, kTrajectories = 2, kControlPoints = 3 };
inline constexpr int kSectionCount = 4;

struct SectionRef {
    std::uint64_t offset;  // bytes from the start of the file
    std::uint64_t size;    // bytes, == count * stride
    std::uint32_t count;
    std::uint32_t stride;  // bytes per element
};

struct TableHeader {
    char magic[8];
    std::uint32_t format_version;
    std::uint32_t header_size;  // sizeof(TableHeader)
    std::uint64_t file_size;    // bytes, the whole file
    std::uint64_t cell_hash;    // parry::cell_hash() of the config and URDF it was built from
    std::uint32_t payload_crc;  // CRC-32C of bytes [header_size, file_size)
    std::uint32_t header_crc;   // CRC-32C of this header with header_crc = 0
    char tool_version[32];      // NUL-terminated, e.g. "parry-table 0.1.0"
    std::uint32_t shard_index;  // 0 for a complete table
    std::uint32_t shard_count;  // 1 for a complete table
    SectionRef sections[kSectionCount];
};

// One dome (inner or outer): an axis-aligned cuboid in world and its cell grid (dome.hpp).
struct DomeRecord {
    double center[3];
    double half[3];
    std::int32_t nu[6];
    std::int32_t nv[6];
    std::int32_t first_cell[6];
    std::int32_t cell_count;
    std::uint32_t faces;  // bit f: face f (DomeFace order) is cut
};

struct DomeSection {
    double T_world_base[12];  // row-major 3x3 rotation then translation (m)
    DomeRecord inner;
    DomeRecord outer;
    double cell_size;    // m, the configured upper bound on a cell's side
    double shield_side;  // m
    double ball_radius;  // m
    double home[6];      // rad, where every trajectory starts
};

// Tunnel index entries: a trajectory id (< kNoTrajectory), or kNoTrajectory | reason.
inline constexpr std::uint32_t kNoTrajectory = 0xFFFFFF00u;
enum class Unreachable : std::uint8_t {
    kPinched = 1,       // no straight line through both cells reaches the inner cell first
    kNotCovered = 2,    // no target pose along the centerline lets the shield cover the tunnel
    kNoIk = 3,          // no covering target has an IK solution within joint limits
    kAllColliding = 4,  // every candidate trajectory collides
    kTooSlow = 5,       // every collision-free candidate takes longer than planner.max_duration
    kOtherShard = 6,    // not built in this shard (only in shard files); keep it the last code
};
[[nodiscard]] constexpr std::uint32_t unreachable_entry(Unreachable why) {
    return kNoTrajectory | static_cast<std::uint32_t>(why);
}
[[nodiscard]] constexpr bool is_trajectory(std::uint32_t entry) { return entry < kNoTrajectory; }
[[nodiscard]] constexpr Unreachable unreachable_reason(std::uint32_t entry) {
    return static_cast<Unreachable>(entry & 0xFFu);
}
[[nodiscard]] const char* unreachable_name(Unreachable why);

// A clamped B-spline with uniform interior knots over [0, duration]: degree p and n control
// points give knots 0 (p+1 times), i/(n-p) for i = 1..n-p-1, 1 (p+1 times), scaled by duration.
struct TrajectoryRecord {
    std::uint32_t first_control_point;  // index into the control point section
    std::uint16_t control_point_count;
    std::uint8_t degree;
    std::uint8_t reserved0;
    double duration;             // s, rest to rest
    double block_time;           // s after start when the shield holds its blocking pose
    double centerline_distance;  // m, from the outer cell centre to the shield plane
    double shield_position[3];   // world, centre of the plate's front face at the blocking pose
    double shield_normal[3];     // world, unit, pointing toward the thrower (against the ball)
    double goal[6];              // rad, the final joint configuration
};

struct ControlPoint {
    double q[6];  // rad
};

static_assert(std::is_trivially_copyable_v<TableHeader> && std::is_standard_layout_v<TableHeader>);
static_assert(sizeof(SectionRef) == 24);
static_assert(sizeof(TableHeader) == 8 + 4 + 4 + 8 + 8 + 4 + 4 + 32 + 4 + 4 + kSectionCount * 24);
static_assert(sizeof(DomeRecord) == 6 * 8 + 18 * 4 + 8);
static_assert(sizeof(DomeSection) == 12 * 8 + 2 * sizeof(DomeRecord) + 3 * 8 + 6 * 8);  // no padding
static_assert(sizeof(TrajectoryRecord) == 8 + 8 * 3 + 8 * 6 + 8 * 6);
static_assert(sizeof(ControlPoint) == 48);
static_assert(alignof(TableHeader) == 8 && alignof(TrajectoryRecord) == 8);

}  // namespace parry::table
