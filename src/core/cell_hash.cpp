// The cell hash of include/parry/cell_hash.hpp and the small-file reader it hashes the URDF with.
#include "parry/cell_hash.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace parry {

namespace {

// FNV-1a, 64-bit. Not cryptographic: it detects accidental mismatches, not forgeries.
class Fnv1a64 {
public:
    static constexpr std::uint64_t kOffsetBasis = 14695981039346656037ull;
    static constexpr std::uint64_t kPrime = 1099511628211ull;

    void bytes(const unsigned char* data, std::size_t size) {
        for (std::size_t i = 0; i < size; ++i) {
            state_ ^= data[i];
            state_ *= kPrime;
        }
    }
    void u8(std::uint8_t v) { bytes(&v, 1); }
    void u32(std::uint32_t v) {
        unsigned char b[4];
        for (int i = 0; i < 4; ++i) b[i] = static_cast<unsigned char>(v >> (8 * i));
        bytes(b, sizeof b);
    }
    void u64(std::uint64_t v) {
        unsigned char b[8];
        for (int i = 0; i < 8; ++i) b[i] = static_cast<unsigned char>(v >> (8 * i));
        bytes(b, sizeof b);
    }
    void i32(std::int32_t v) { u32(static_cast<std::uint32_t>(v)); }
    void f64(double v) {
        if (v == 0.0) v = 0.0;  // -0.0 == 0.0: one bit pattern for both
        std::uint64_t bits = 0;
        if (v != v) {
            bits = 0x7ff8000000000000ull;  // every NaN the same
        } else {
            std::memcpy(&bits, &v, sizeof bits);
        }
        u64(bits);
    }
    template <typename Derived>
    void vec(const Derived& v) {
        u32(static_cast<std::uint32_t>(v.size()));
        for (Eigen::Index i = 0; i < v.size(); ++i) f64(v[i]);
    }
    void str(const char* s, std::size_t capacity) {
        std::size_t n = 0;
        while (n < capacity && s[n] != '\0') ++n;
        u32(static_cast<std::uint32_t>(n));
        bytes(reinterpret_cast<const unsigned char*>(s), n);
    }
    void tag(const char* section) { str(section, 64); }

    [[nodiscard]] std::uint64_t value() const { return state_; }

private:
    std::uint64_t state_ = kOffsetBasis;
};

}  // namespace

const char* file_status_name(FileStatus status) {
    switch (status) {
        case FileStatus::kOk: return "ok";
        case FileStatus::kOpenFailed: return "open-failed";
        case FileStatus::kReadError: return "read-error";
        case FileStatus::kTooLarge: return "too-large";
    }
    return "?";
}

std::uint64_t cell_hash(const CellConfig& cell, const unsigned char* urdf_bytes, std::size_t urdf_size) {
    Fnv1a64 h;
    h.tag("parry-cell-hash");
    h.u32(kCellHashVersion);

    h.tag("robot");
    h.str(cell.robot.variant, sizeof cell.robot.variant);
    h.u8(static_cast<std::uint8_t>(cell.robot.inertials));
    h.vec(cell.robot.base_xy);
    h.f64(cell.robot.base_yaw);
    h.f64(cell.robot.pedestal_height);
    h.vec(cell.robot.pedestal_half_xy);
    h.vec(cell.robot.home);
    h.vec(cell.robot.limits.lower);
    h.vec(cell.robot.limits.upper);
    h.vec(cell.robot.limits.velocity);
    h.vec(cell.robot.limits.acceleration);
    h.vec(cell.robot.limits.jerk);

    h.tag("shield");
    h.f64(cell.shield.side);
    h.f64(cell.shield.thickness);
    h.f64(cell.shield.offset);
    h.f64(cell.shield.mass);

    h.tag("protected_object");
    h.vec(cell.protected_object.center);
    h.vec(cell.protected_object.half);

    h.tag("domes");
    h.vec(cell.domes.center);
    h.vec(cell.domes.inner_half);
    h.vec(cell.domes.outer_half);
    h.u8(cell.domes.inner_faces);
    h.u8(cell.domes.outer_faces);
    h.f64(cell.domes.cell_size);
    h.i32(cell.domes.targets_per_tunnel);

    h.tag("ball");
    h.f64(cell.ball_radius);

    h.tag("obstacles");
    const int count = (cell.obstacle_count < 0)               ? 0
                      : (cell.obstacle_count > kMaxObstacles) ? kMaxObstacles
                                                              : cell.obstacle_count;
    h.i32(count);
    for (int i = 0; i < count; ++i) {
        const Obstacle& o = cell.obstacles[i];
        h.u8(static_cast<std::uint8_t>(o.kind));
        h.vec(o.center);
        if (o.kind == ObstacleKind::kCylinder) {  // only the fields the kind uses
            h.f64(o.radius);
            h.f64(o.height);
        } else {
            h.vec(o.half);
        }
    }

    h.tag("collision");
    h.f64(cell.collision.margin);
    h.f64(cell.collision.self_margin);
    h.f64(cell.collision.max_joint_step);
    h.u8(cell.collision.floor ? 1 : 0);

    h.tag("planner");
    h.f64(cell.planner.pose_tolerance_position);
    h.f64(cell.planner.pose_tolerance_angle);
    h.f64(cell.planner.max_duration);

    h.tag("urdf");
    h.u64(static_cast<std::uint64_t>(urdf_size));
    if (urdf_bytes != nullptr) h.bytes(urdf_bytes, urdf_size);
    return h.value();
}

FileStatus read_small_file(const char* path, unsigned char* buffer, std::size_t capacity, std::size_t& size) {
    size = 0;
    std::FILE* file = std::fopen(path, "rb");
    if (file == nullptr) return FileStatus::kOpenFailed;
    FileStatus status = FileStatus::kOk;
    while (size < capacity) {
        const std::size_t got = std::fread(buffer + size, 1, capacity - size, file);
        size += got;
        if (got == 0) break;
    }
    if (std::ferror(file) != 0) {
        status = FileStatus::kReadError;
    } else if (size == capacity) {
        unsigned char extra = 0;
        if (std::fread(&extra, 1, 1, file) == 1)
            status = FileStatus::kTooLarge;
        else if (std::ferror(file) != 0)
            status = FileStatus::kReadError;
    }
    const int saved_errno = errno;
    std::fclose(file);
    errno = saved_errno;
    return status;
}

FileStatus cell_hash_from_urdf_file(const CellConfig& cell, unsigned char* scratch, std::size_t capacity,
                                    std::uint64_t& hash) {
    std::size_t size = 0;
    const FileStatus status = read_small_file(cell.robot.urdf_path, scratch, capacity, size);
    if (status != FileStatus::kOk) return status;
    hash = cell_hash(cell, scratch, size);
    return FileStatus::kOk;
}

}  // namespace parry
