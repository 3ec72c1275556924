// The table loader of include/parry/table_loader.hpp: validation, mapping and the A/B slots.
#include "parry/table_loader.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>

#include "parry/crc32c.hpp"

namespace parry {

const char* load_status_name(LoadStatus status) {
    switch (status) {
        case LoadStatus::kOk: return "ok";
        case LoadStatus::kOpenFailed: return "open-failed";
        case LoadStatus::kTooSmall: return "too-small";
        case LoadStatus::kBadMagic: return "bad-magic";
        case LoadStatus::kBadVersion: return "bad-version";
        case LoadStatus::kBadHeader: return "bad-header";
        case LoadStatus::kBadSize: return "bad-size";
        case LoadStatus::kBadHeaderCrc: return "bad-header-crc";
        case LoadStatus::kBadSections: return "bad-sections";
        case LoadStatus::kBadPayloadCrc: return "bad-payload-crc";
        case LoadStatus::kCellMismatch: return "cell-mismatch";
        case LoadStatus::kBadContent: return "bad-content";
        case LoadStatus::kUnsigned: return "unsigned";
        case LoadStatus::kBadSignature: return "bad-signature";
    }
    return "unknown";
}

const char* section_name(int section) {
    constexpr const char* kNames[table::kSectionCount] = {"dome", "tunnels", "trajectories", "control-points"};
    return (section >= 0 && section < table::kSectionCount) ? kNames[section] : "?";
}

void TableView::take(TableView& other) {
    data_ = other.data_;
    size_ = other.size_;
    mapped_ = other.mapped_;
    other.data_ = nullptr;
    other.size_ = 0;
    other.mapped_ = false;
}

const table::TableHeader& TableView::empty_header() {
    static constexpr table::TableHeader kEmpty{};
    return kEmpty;
}

const table::DomeSection& TableView::empty_dome() {
    static constexpr table::DomeSection kEmpty{};
    return kEmpty;
}

[[nodiscard]] table::DomeRecord make_dome_record(const DomeGrid& grid) {
    table::DomeRecord record{};
    for (int i = 0; i < 3; ++i) {
        record.center[i] = grid.center[i];
        record.half[i] = grid.half[i];
    }
    for (int f = 0; f < kFaceCount; ++f) {
        record.nu[f] = grid.nu[f];
        record.nv[f] = grid.nv[f];
        record.first_cell[f] = grid.first_cell[f];
    }
    record.cell_count = grid.cell_count;
    record.faces = grid.faces;
    return record;
}

[[nodiscard]] DomeGrid make_dome_grid(const table::DomeRecord& record) {
    DomeGrid grid;
    grid.center = Eigen::Vector3d(record.center[0], record.center[1], record.center[2]);
    grid.half = Eigen::Vector3d(record.half[0], record.half[1], record.half[2]);
    grid.faces = static_cast<std::uint8_t>(record.faces & kAllFaces);
    for (int f = 0; f < kFaceCount; ++f) {
        grid.nu[f] = record.nu[f];
        grid.nv[f] = record.nv[f];
        grid.first_cell[f] = record.first_cell[f];
    }
    grid.cell_count = record.cell_count;
    return grid;
}

namespace {

bool all_finite(const double* values, int count) {
    for (int i = 0; i < count; ++i) {
        if (!std::isfinite(values[i])) return false;
    }
    return true;
}

bool all_zero(const unsigned char* bytes, std::uint64_t count) {
    for (std::uint64_t i = 0; i < count; ++i) {
        if (bytes[i] != 0) return false;
    }
    return true;
}

bool check_dome_record(const table::DomeRecord& dome, const char* which, const char* name, ErrorText& error) {
    if ((dome.faces & ~static_cast<std::uint32_t>(kAllFaces)) != 0) {
        error.set("%s: bad content: %s dome face bits 0x%x outside 0..5", name, which, dome.faces);
        return false;
    }
    if (dome.faces == 0) {
        error.set("%s: bad content: %s dome has no cut face", name, which);
        return false;
    }
    for (int i = 0; i < 3; ++i) {
        if (!std::isfinite(dome.center[i]) || !std::isfinite(dome.half[i]) || !(dome.half[i] > 0.0)) {
            error.set("%s: bad content: %s dome centre/half-size not finite and positive", name, which);
            return false;
        }
    }
    std::int64_t next = 0;
    for (int f = 0; f < kFaceCount; ++f) {
        if (dome.first_cell[f] != next) {
            error.set("%s: bad content: %s dome face %d first_cell %d, expected %lld", name, which, f,
                      dome.first_cell[f], static_cast<long long>(next));
            return false;
        }
        const bool cut = (dome.faces & (1u << f)) != 0;
        if (cut) {
            if (dome.nu[f] < 1 || dome.nv[f] < 1) {
                error.set("%s: bad content: %s dome face %d is cut but has %d x %d cells", name, which, f, dome.nu[f],
                          dome.nv[f]);
                return false;
            }
            next += static_cast<std::int64_t>(dome.nu[f]) * dome.nv[f];
            if (next > INT32_MAX) {
                error.set("%s: bad content: %s dome cell count overflows", name, which);
                return false;
            }
        } else if (dome.nu[f] != 0 || dome.nv[f] != 0) {
            error.set("%s: bad content: %s dome face %d is not cut but has %d x %d cells", name, which, f, dome.nu[f],
                      dome.nv[f]);
            return false;
        }
    }
    if (dome.cell_count != next) {
        error.set("%s: bad content: %s dome cell_count %d != %lld (sum of nu*nv)", name, which, dome.cell_count,
                  static_cast<long long>(next));
        return false;
    }
    return true;
}

// The steps of validate_table(), in its order: each reports the first problem it finds, as
// validate_table() does.
[[nodiscard]] LoadStatus check_image(const unsigned char* data, std::size_t size, const char* name, ErrorText& error) {
    using namespace table;
    if (data == nullptr && size != 0) {
        error.set("%s: open failed: no data", name);
        return LoadStatus::kOpenFailed;
    }
    if (reinterpret_cast<std::uintptr_t>(data) % alignof(TableHeader) != 0) {
        error.set("%s: open failed: image not %zu-byte aligned", name, alignof(TableHeader));
        return LoadStatus::kOpenFailed;
    }
    if (size < sizeof(TableHeader)) {
        error.set("%s: too small: %zu bytes, a header needs %zu", name, size, sizeof(TableHeader));
        return LoadStatus::kTooSmall;
    }
    return LoadStatus::kOk;
}

// Magic, version, sizes and the header's own CRC.
[[nodiscard]] LoadStatus check_header(const table::TableHeader& header, std::size_t size, const char* name,
                                      ErrorText& error) {
    using namespace table;
    if (std::memcmp(header.magic, kMagic, sizeof kMagic) != 0) {
        error.set("%s: bad magic: not a parry table", name);
        return LoadStatus::kBadMagic;
    }
    if (header.format_version != kFormatVersion) {
        error.set("%s: bad version: format_version %u, this build reads %u", name, header.format_version,
                  kFormatVersion);
        return LoadStatus::kBadVersion;
    }
    if (header.header_size != sizeof(TableHeader)) {
        error.set("%s: bad header: header_size %u, expected %zu", name, header.header_size, sizeof(TableHeader));
        return LoadStatus::kBadHeader;
    }
    if (header.file_size != size) {
        error.set("%s: bad size: header says %llu bytes, file has %zu (truncated or padded?)", name,
                  static_cast<unsigned long long>(header.file_size), size);
        return LoadStatus::kBadSize;
    }
    TableHeader zeroed = header;
    zeroed.header_crc = 0;
    const std::uint32_t crc = crc32c(&zeroed, sizeof zeroed);
    if (crc != header.header_crc) {
        error.set("%s: bad header CRC: stored 0x%08x, computed 0x%08x", name, header.header_crc, crc);
        return LoadStatus::kBadHeaderCrc;
    }
    return LoadStatus::kOk;
}

// Sections packed in Section order, each aligned, the file ending right after the last; the
// record counts agree with the dome.
[[nodiscard]] LoadStatus check_section_layout(const unsigned char* data, std::size_t size,
                                              const table::TableHeader& header, const char* name, ErrorText& error) {
    using namespace table;
    std::uint64_t expected_offset = align_to_section(header.header_size);
    for (int s = 0; s < kSectionCount; ++s) {
        const SectionRef& ref = header.sections[s];
        const char* section = section_name(s);
        if (ref.stride != kSectionStride[s]) {
            error.set("%s: bad sections: %s stride %u, expected %u", name, section, ref.stride, kSectionStride[s]);
            return LoadStatus::kBadSections;
        }
        if (ref.size != static_cast<std::uint64_t>(ref.count) * ref.stride) {
            error.set("%s: bad sections: %s size %llu != count %u * stride %u", name, section,
                      static_cast<unsigned long long>(ref.size), ref.count, ref.stride);
            return LoadStatus::kBadSections;
        }
        if (ref.offset % kSectionAlignment != 0) {
            error.set("%s: bad sections: %s offset %llu not aligned to %u", name, section,
                      static_cast<unsigned long long>(ref.offset), kSectionAlignment);
            return LoadStatus::kBadSections;
        }
        if (ref.offset != expected_offset) {
            error.set("%s: bad sections: %s offset %llu, expected %llu (out of order, overlapping or gapped)", name,
                      section, static_cast<unsigned long long>(ref.offset),
                      static_cast<unsigned long long>(expected_offset));
            return LoadStatus::kBadSections;
        }
        if (ref.offset > size || ref.size > size - ref.offset) {
            error.set("%s: bad sections: %s [%llu, +%llu) outside the %zu-byte file", name, section,
                      static_cast<unsigned long long>(ref.offset), static_cast<unsigned long long>(ref.size), size);
            return LoadStatus::kBadSections;
        }
        expected_offset = align_to_section(ref.offset + ref.size);
    }
    if (expected_offset != size) {
        error.set("%s: bad sections: file is %zu bytes, sections end at %llu", name, size,
                  static_cast<unsigned long long>(expected_offset));
        return LoadStatus::kBadSections;
    }
    const SectionRef& dome_ref = header.sections[static_cast<int>(Section::kDome)];
    const SectionRef& tunnel_ref = header.sections[static_cast<int>(Section::kTunnels)];
    const SectionRef& traj_ref = header.sections[static_cast<int>(Section::kTrajectories)];
    if (dome_ref.count != 1) {
        error.set("%s: bad sections: %u dome records, expected 1", name, dome_ref.count);
        return LoadStatus::kBadSections;
    }
    const auto* dome = reinterpret_cast<const DomeSection*>(data + dome_ref.offset);
    const std::int64_t tunnels = static_cast<std::int64_t>(dome->outer.cell_count) * dome->inner.cell_count;
    if (dome->outer.cell_count < 0 || dome->inner.cell_count < 0 || tunnels != tunnel_ref.count) {
        error.set("%s: bad sections: %u tunnel entries, dome says %d outer x %d inner cells", name, tunnel_ref.count,
                  dome->outer.cell_count, dome->inner.cell_count);
        return LoadStatus::kBadSections;
    }
    if (traj_ref.count >= kNoTrajectory) {
        error.set("%s: bad sections: %u trajectories, ids must stay below 0x%08x", name, traj_ref.count, kNoTrajectory);
        return LoadStatus::kBadSections;
    }
    return LoadStatus::kOk;
}

// The payload's CRC, then the cell the table was built for.
[[nodiscard]] LoadStatus check_payload(const unsigned char* data, std::size_t size, const table::TableHeader& header,
                                       std::uint64_t expected_cell_hash, HashCheck hash_check, const char* name,
                                       ErrorText& error) {
    const std::uint32_t crc = crc32c(data + header.header_size, size - header.header_size);
    if (crc != header.payload_crc) {
        error.set("%s: bad payload CRC: stored 0x%08x, computed 0x%08x", name, header.payload_crc, crc);
        return LoadStatus::kBadPayloadCrc;
    }
    if (hash_check == HashCheck::kVerify && header.cell_hash != expected_cell_hash) {
        error.set("%s: cell mismatch: built for cell hash %016llx, this cell is %016llx", name,
                  static_cast<unsigned long long>(header.cell_hash),
                  static_cast<unsigned long long>(expected_cell_hash));
        return LoadStatus::kCellMismatch;
    }
    return LoadStatus::kOk;
}

// The header's own fields and the zero padding between sections.
[[nodiscard]] LoadStatus check_header_content(const unsigned char* data, std::size_t size,
                                              const table::TableHeader& header, ShardPolicy shard_policy,
                                              const char* name, ErrorText& error) {
    using namespace table;
    if (std::memchr(header.tool_version, '\0', sizeof header.tool_version) == nullptr) {
        error.set("%s: bad content: tool_version not NUL-terminated", name);
        return LoadStatus::kBadContent;
    }
    if (header.shard_count < 1 || header.shard_index >= header.shard_count) {
        error.set("%s: bad content: shard %u of %u", name, header.shard_index, header.shard_count);
        return LoadStatus::kBadContent;
    }
    if (shard_policy == ShardPolicy::kRequireComplete && header.shard_count != 1) {
        error.set("%s: bad content: shard %u of %u, not a complete table (merge the shards first)", name,
                  header.shard_index, header.shard_count);
        return LoadStatus::kBadContent;
    }
    {
        std::uint64_t end = header.header_size;
        for (int s = 0; s <= kSectionCount; ++s) {
            const std::uint64_t begin = s < kSectionCount ? header.sections[s].offset : size;
            if (!all_zero(data + end, begin - end)) {
                error.set("%s: bad content: non-zero padding before byte %llu", name,
                          static_cast<unsigned long long>(begin));
                return LoadStatus::kBadContent;
            }
            if (s < kSectionCount) end = header.sections[s].offset + header.sections[s].size;
        }
    }
    return LoadStatus::kOk;
}

[[nodiscard]] LoadStatus check_dome_section(const table::DomeSection& dome, const char* name, ErrorText& error) {
    if (!check_dome_record(dome.inner, "inner", name, error) || !check_dome_record(dome.outer, "outer", name, error)) {
        return LoadStatus::kBadContent;
    }
    if (!all_finite(dome.T_world_base, 12) || !all_finite(dome.home, 6) || !std::isfinite(dome.cell_size) ||
        !(dome.cell_size > 0.0) || !std::isfinite(dome.shield_side) || !(dome.shield_side > 0.0) ||
        !std::isfinite(dome.ball_radius) || !(dome.ball_radius >= 0.0)) {
        error.set("%s: bad content: dome section has a non-finite or non-positive value", name);
        return LoadStatus::kBadContent;
    }
    return LoadStatus::kOk;
}

// Every tunnel names a stored trajectory or a known reason.
[[nodiscard]] LoadStatus check_tunnel_entries(const unsigned char* data, const table::TableHeader& header,
                                              const char* name, ErrorText& error) {
    using namespace table;
    const SectionRef& tunnel_ref = header.sections[static_cast<int>(Section::kTunnels)];
    const SectionRef& traj_ref = header.sections[static_cast<int>(Section::kTrajectories)];
    const auto* entries = reinterpret_cast<const std::uint32_t*>(data + tunnel_ref.offset);
    for (std::uint32_t t = 0; t < tunnel_ref.count; ++t) {
        const std::uint32_t entry = entries[t];
        if (is_trajectory(entry)) {
            if (entry >= traj_ref.count) {
                error.set("%s: bad content: tunnel %u names trajectory %u of %u", name, t, entry, traj_ref.count);
                return LoadStatus::kBadContent;
            }
            continue;
        }
        const std::uint32_t reason = entry & 0xFFu;
        const bool known = reason >= static_cast<std::uint32_t>(Unreachable::kPinched) &&
                           reason <= static_cast<std::uint32_t>(Unreachable::kOtherShard);
        if (!known) {
            error.set("%s: bad content: tunnel %u has unknown entry 0x%08x", name, t, entry);
            return LoadStatus::kBadContent;
        }
        if (reason == static_cast<std::uint32_t>(Unreachable::kOtherShard) && header.shard_count == 1) {
            error.set("%s: bad content: tunnel %u marked other-shard in a complete table", name, t);
            return LoadStatus::kBadContent;
        }
    }
    return LoadStatus::kOk;
}

// Every trajectory record and the control points it names.
[[nodiscard]] LoadStatus check_trajectories(const unsigned char* data, const table::TableHeader& header,
                                            const char* name, ErrorText& error) {
    using namespace table;
    const SectionRef& traj_ref = header.sections[static_cast<int>(Section::kTrajectories)];
    const SectionRef& cp_ref = header.sections[static_cast<int>(Section::kControlPoints)];
    const auto* trajectories = reinterpret_cast<const TrajectoryRecord*>(data + traj_ref.offset);
    for (std::uint32_t i = 0; i < traj_ref.count; ++i) {
        const TrajectoryRecord& r = trajectories[i];
        if (r.degree < 1 || r.degree > kMaxDegree) {
            error.set("%s: bad content: trajectory %u degree %u outside 1..%u", name, i, r.degree, kMaxDegree);
            return LoadStatus::kBadContent;
        }
        if (r.control_point_count < r.degree + 1u || r.control_point_count > kMaxControlPoints) {
            error.set("%s: bad content: trajectory %u has %u control points, degree %u needs %u..%u", name, i,
                      r.control_point_count, r.degree, r.degree + 1u, kMaxControlPoints);
            return LoadStatus::kBadContent;
        }
        if (static_cast<std::uint64_t>(r.first_control_point) + r.control_point_count > cp_ref.count) {
            error.set("%s: bad content: trajectory %u control points [%u, +%u) outside the %u stored", name, i,
                      r.first_control_point, r.control_point_count, cp_ref.count);
            return LoadStatus::kBadContent;
        }
        if (r.reserved0 != 0) {
            error.set("%s: bad content: trajectory %u reserved byte not zero", name, i);
            return LoadStatus::kBadContent;
        }
        if (!std::isfinite(r.duration) || !(r.duration >= 0.0) || !std::isfinite(r.block_time) ||
            !(r.block_time >= 0.0) || !(r.block_time <= r.duration)) {
            error.set("%s: bad content: trajectory %u duration/block time not finite, >= 0 and block time <= duration",
                      name, i);
            return LoadStatus::kBadContent;
        }
        if (!std::isfinite(r.centerline_distance) || !all_finite(r.shield_position, 3) ||
            !all_finite(r.shield_normal, 3) || !all_finite(r.goal, 6)) {
            error.set("%s: bad content: trajectory %u has a non-finite value", name, i);
            return LoadStatus::kBadContent;
        }
    }
    const auto* points = reinterpret_cast<const ControlPoint*>(data + cp_ref.offset);
    for (std::uint32_t i = 0; i < cp_ref.count; ++i) {
        if (!all_finite(points[i].q, 6)) {
            error.set("%s: bad content: control point %u not finite", name, i);
            return LoadStatus::kBadContent;
        }
    }
    return LoadStatus::kOk;
}

}  // namespace

LoadStatus validate_table(const unsigned char* data, std::size_t size, const char* name,
                          std::uint64_t expected_cell_hash, HashCheck hash_check, ShardPolicy shard_policy,
                          ErrorText& error) {
    using namespace table;
    LoadStatus status = check_image(data, size, name, error);
    if (status != LoadStatus::kOk) return status;
    TableHeader header;
    std::memcpy(&header, data, sizeof header);
    if ((status = check_header(header, size, name, error)) != LoadStatus::kOk) return status;
    if ((status = check_section_layout(data, size, header, name, error)) != LoadStatus::kOk) return status;
    if ((status = check_payload(data, size, header, expected_cell_hash, hash_check, name, error)) != LoadStatus::kOk)
        return status;
    if ((status = check_header_content(data, size, header, shard_policy, name, error)) != LoadStatus::kOk)
        return status;
    const std::uint64_t dome_offset = header.sections[static_cast<int>(Section::kDome)].offset;
    const auto* dome = reinterpret_cast<const DomeSection*>(data + dome_offset);
    if ((status = check_dome_section(*dome, name, error)) != LoadStatus::kOk) return status;
    if ((status = check_tunnel_entries(data, header, name, error)) != LoadStatus::kOk) return status;
    return check_trajectories(data, header, name, error);
}

LoadStatus TableView::open(const char* path, std::uint64_t expected_cell_hash, ErrorText& error, HashCheck hash_check,
                           ShardPolicy shard_policy, const TableAuthenticator* authenticator) {
    const int fd = ::open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0) {
        error.set("%s: open failed: %s", path, std::strerror(errno));
        return LoadStatus::kOpenFailed;
    }
    struct stat st {};
    if (::fstat(fd, &st) != 0) {
        error.set("%s: open failed: fstat: %s", path, std::strerror(errno));
        ::close(fd);
        return LoadStatus::kOpenFailed;
    }
    if (!S_ISREG(st.st_mode)) {
        error.set("%s: open failed: not a regular file", path);
        ::close(fd);
        return LoadStatus::kOpenFailed;
    }
    const auto size = static_cast<std::size_t>(st.st_size);
    if (st.st_size < 0 || size < sizeof(table::TableHeader)) {
        error.set("%s: too small: %lld bytes, a header needs %zu", path, static_cast<long long>(st.st_size),
                  sizeof(table::TableHeader));
        ::close(fd);
        return LoadStatus::kTooSmall;
    }
    void* map = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE, fd, 0);
    const int map_errno = errno;
    ::close(fd);
    if (map == MAP_FAILED) {
        error.set("%s: open failed: mmap: %s", path, std::strerror(map_errno));
        return LoadStatus::kOpenFailed;
    }
    const auto* bytes = static_cast<const unsigned char*>(map);
    LoadStatus status = validate_table(bytes, size, path, expected_cell_hash, hash_check, shard_policy, error);
    if (status == LoadStatus::kOk && authenticator != nullptr) {
        status = authenticator->authenticate(path, bytes, size, error);
    }
    if (status != LoadStatus::kOk) {
        ::munmap(map, size);
        return status;
    }
    close();
    data_ = bytes;
    size_ = size;
    mapped_ = true;
    return LoadStatus::kOk;
}

LoadStatus TableView::attach(const void* data, std::size_t size, const char* name, std::uint64_t expected_cell_hash,
                             ErrorText& error, HashCheck hash_check, ShardPolicy shard_policy) {
    const auto* bytes = static_cast<const unsigned char*>(data);
    const LoadStatus status = validate_table(bytes, size, name, expected_cell_hash, hash_check, shard_policy, error);
    if (status != LoadStatus::kOk) return status;
    close();
    data_ = bytes;
    size_ = size;
    mapped_ = false;
    return LoadStatus::kOk;
}

void TableView::close() {
    if (mapped_ && data_ != nullptr) {
        ::munmap(const_cast<unsigned char*>(data_), size_);
    }
    data_ = nullptr;
    size_ = 0;
    mapped_ = false;
}

// "<dir>/slot-<slot>.parry" (slot 'a' or 'b'); false if it does not fit.
bool slot_file_path(const char* dir, char slot, char* out, std::size_t capacity) {
    const int n = std::snprintf(out, capacity, "%s/slot-%c.parry", dir, slot);
    return n > 0 && static_cast<std::size_t>(n) < capacity;
}

bool active_file_path(const char* dir, char* out, std::size_t capacity) {
    const int n = std::snprintf(out, capacity, "%s/active", dir);
    return n > 0 && static_cast<std::size_t>(n) < capacity;
}

// Reads <dir>/active. kValid sets `slot` to 'a' or 'b'; otherwise `error` says what is wrong
// and `slot` is left alone.
ActiveFile read_active_file(const char* dir, char& slot, ErrorText& error) {
    char path[kSlotPathCapacity];
    if (!active_file_path(dir, path, sizeof path)) {
        error.set("%s/active: path too long", dir);
        return ActiveFile::kMissing;
    }
    const int fd = ::open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0) {
        error.set("%s: cannot open: %s", path, std::strerror(errno));
        return ActiveFile::kMissing;
    }
    char buffer[8] = {};
    std::size_t got = 0;
    while (got < sizeof buffer) {
        const ssize_t n = ::read(fd, buffer + got, sizeof buffer - got);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) break;
        got += static_cast<std::size_t>(n);
    }
    ::close(fd);
    if (got == 2 && (buffer[0] == 'a' || buffer[0] == 'b') && buffer[1] == '\n') {
        slot = buffer[0];
        return ActiveFile::kValid;
    }
    error.set("%s: garbage (%zu bytes), expected \"a\\n\" or \"b\\n\"", path, got);
    return ActiveFile::kGarbage;
}

// Opens the table the slot directory says is active; if that fails (or `active` is missing or
// garbage, in which case slot a counts as named), opens the other slot instead. Returns kOk if
// either loaded; `which_slot_used` (may be null) gets 'a' or 'b', or '\0' if none did. On a
// fallback `error` holds a note saying why (a log line, not a failure); after a clean load it
// is empty. If both fail the result is the first slot's status and `error` names both files
// and both failed checks; `view` is then left as it was. With an `authenticator`, a slot whose
// table it refuses counts as failed like any other check.
LoadStatus open_active_slot(const char* dir, std::uint64_t expected_cell_hash, TableView& view, ErrorText& error,
                            char* which_slot_used, HashCheck hash_check, const TableAuthenticator* authenticator) {
    if (which_slot_used != nullptr) *which_slot_used = '\0';
    error.text[0] = '\0';
    ErrorText active_error;
    char first = 'a';
    const ActiveFile active = read_active_file(dir, first, active_error);

    char path[kSlotPathCapacity];
    ErrorText first_error;
    LoadStatus first_status = LoadStatus::kOpenFailed;
    if (!slot_file_path(dir, first, path, sizeof path)) {
        first_error.set("%s/slot-%c.parry: open failed: path too long", dir, first);
    } else {
        first_status =
            view.open(path, expected_cell_hash, first_error, hash_check, ShardPolicy::kRequireComplete, authenticator);
    }
    if (first_status == LoadStatus::kOk && active == ActiveFile::kValid) {
        if (which_slot_used != nullptr) *which_slot_used = first;
        return LoadStatus::kOk;
    }
    if (first_status == LoadStatus::kOk) {
        // No valid `active`, slot a loaded: say so, it is worth a log line.
        if (which_slot_used != nullptr) *which_slot_used = first;
        error.set("loaded slot %c without a valid active file (%s)", first, active_error.c_str());
        return LoadStatus::kOk;
    }

    const char second = other_slot(first);
    ErrorText second_error;
    LoadStatus second_status = LoadStatus::kOpenFailed;
    if (!slot_file_path(dir, second, path, sizeof path)) {
        second_error.set("%s/slot-%c.parry: open failed: path too long", dir, second);
    } else {
        second_status =
            view.open(path, expected_cell_hash, second_error, hash_check, ShardPolicy::kRequireComplete, authenticator);
    }
    const char* why_first = active == ActiveFile::kValid ? "active slot" : "default slot (active unusable)";
    if (second_status == LoadStatus::kOk) {
        if (which_slot_used != nullptr) *which_slot_used = second;
        if (active == ActiveFile::kValid) {
            error.set("fell back to slot %c: %s %c failed: %s", second, why_first, first, first_error.c_str());
        } else {
            error.set("fell back to slot %c: %s; slot %c failed: %s", second, active_error.c_str(), first,
                      first_error.c_str());
        }
        return LoadStatus::kOk;
    }
    if (active == ActiveFile::kValid) {
        error.set("both slots failed: %s; %s", first_error.c_str(), second_error.c_str());
    } else {
        error.set("both slots failed (%s): %s; %s", active_error.c_str(), first_error.c_str(), second_error.c_str());
    }
    return first_status;
}

}  // namespace parry
