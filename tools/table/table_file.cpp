#include "table_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <unordered_map>

#include "parry/crc32c.hpp"
#include "parry/table_loader.hpp"

namespace parry {

namespace {

using table::ControlPoint;
using table::DomeSection;
using table::Section;
using table::TableHeader;
using table::TrajectoryRecord;
using table::Unreachable;

constexpr std::uint32_t kFirstReason = static_cast<std::uint32_t>(Unreachable::kPinched);
constexpr std::uint32_t kLastReason = static_cast<std::uint32_t>(Unreachable::kOtherShard);
constexpr std::uint32_t kOtherShardReason = static_cast<std::uint32_t>(Unreachable::kOtherShard);

std::string errno_text() { return std::strerror(errno); }

std::string tunnel_text(std::size_t t) { return "tunnel " + std::to_string(t); }

// The record as stored, first_control_point left 0 (the dedupe key ignores where points live).
bool make_record(const TrajectoryData& data, std::size_t tunnel, TrajectoryRecord& record, std::string& error) {
    if (data.degree < 1 || data.degree > static_cast<int>(table::kMaxDegree)) {
        error = tunnel_text(tunnel) + ": trajectory degree " + std::to_string(data.degree) + " outside 1.." +
                std::to_string(table::kMaxDegree);
        return false;
    }
    const std::size_t n = data.control_points.size();
    if (n < static_cast<std::size_t>(data.degree) + 1 || n > table::kMaxControlPoints) {
        error = tunnel_text(tunnel) + ": trajectory has " + std::to_string(n) + " control points, degree " +
                std::to_string(data.degree) + " needs " + std::to_string(data.degree + 1) + ".." +
                std::to_string(table::kMaxControlPoints);
        return false;
    }
    record = TrajectoryRecord{};
    record.first_control_point = 0;
    record.control_point_count = static_cast<std::uint16_t>(n);
    record.degree = static_cast<std::uint8_t>(data.degree);
    record.reserved0 = 0;
    record.duration = data.duration;
    record.block_time = data.block_time;
    record.centerline_distance = data.centerline_distance;
    for (int i = 0; i < 3; ++i) {
        record.shield_position[i] = data.shield_position[i];
        record.shield_normal[i] = data.shield_normal[i];
    }
    for (int j = 0; j < kJointCount; ++j) record.goal[j] = data.goal[j];
    return true;
}

ControlPoint make_point(const JointVector& q) {
    ControlPoint point{};
    for (int j = 0; j < kJointCount; ++j) point.q[j] = q[j];
    return point;
}

TrajectoryData make_data(const TrajectoryRecord& record, const ControlPoint* points) {
    TrajectoryData data;
    data.degree = record.degree;
    data.control_points.resize(record.control_point_count);
    for (std::size_t i = 0; i < data.control_points.size(); ++i) {
        for (int j = 0; j < kJointCount; ++j) data.control_points[i][j] = points[i].q[j];
    }
    data.duration = record.duration;
    data.block_time = record.block_time;
    data.centerline_distance = record.centerline_distance;
    for (int i = 0; i < 3; ++i) {
        data.shield_position[i] = record.shield_position[i];
        data.shield_normal[i] = record.shield_normal[i];
    }
    for (int j = 0; j < kJointCount; ++j) data.goal[j] = record.goal[j];
    return data;
}

template <typename T>
void append_bytes(std::string& key, const T& value) {
    key.append(reinterpret_cast<const char*>(&value), sizeof value);
}

bool decode_view(const TableView& view, TableContent& content, std::string& error) {
    const TableHeader& header = view.header();
    TableContent out;
    out.dome = view.dome();
    out.cell_hash = header.cell_hash;
    out.shard_index = header.shard_index;
    out.shard_count = header.shard_count;
    out.tool_version.assign(header.tool_version, strnlen(header.tool_version, sizeof header.tool_version));

    std::vector<TrajectoryData> trajectories(view.trajectory_count());
    for (std::uint32_t id = 0; id < view.trajectory_count(); ++id) {
        const TrajectoryRecord* record = view.trajectory(id);
        const ControlPoint* points = record != nullptr ? view.control_points(*record) : nullptr;
        if (points == nullptr) {
            error = "trajectory " + std::to_string(id) + " unreadable";  // validation rules this out
            return false;
        }
        trajectories[id] = make_data(*record, points);
    }
    const std::uint32_t* entries = view.tunnel_entries();
    const std::size_t tunnels = view.tunnel_count();
    out.tunnel_reason.assign(tunnels, 0);
    out.tunnel_trajectory.assign(tunnels, std::nullopt);
    for (std::size_t t = 0; t < tunnels; ++t) {
        if (table::is_trajectory(entries[t])) {
            out.tunnel_trajectory[t] = trajectories[entries[t]];
        } else {
            out.tunnel_reason[t] = static_cast<std::uint32_t>(table::unreachable_reason(entries[t]));
        }
    }
    content = std::move(out);
    return true;
}

bool fsync_directory_of(const std::string& path, std::string& error) {
    const std::size_t slash = path.find_last_of('/');
    const std::string dir = slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
    const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0) {
        error = dir + ": cannot open directory to fsync: " + errno_text();
        return false;
    }
    const bool ok = ::fsync(fd) == 0;
    if (!ok) error = dir + ": fsync: " + errno_text();
    ::close(fd);
    return ok;
}

}  // namespace

std::size_t TableContent::expected_tunnel_count() const {
    if (dome.outer.cell_count < 0 || dome.inner.cell_count < 0) return 0;
    return static_cast<std::size_t>(dome.outer.cell_count) * static_cast<std::size_t>(dome.inner.cell_count);
}

void TableContent::reset_tunnels() {
    const std::size_t n = expected_tunnel_count();
    tunnel_reason.assign(n, 0);
    tunnel_trajectory.assign(n, std::nullopt);
}

void TableContent::set_unreachable(std::size_t tunnel, table::Unreachable why) {
    tunnel_reason.at(tunnel) = static_cast<std::uint32_t>(why);
    tunnel_trajectory.at(tunnel).reset();
}

void TableContent::set_trajectory(std::size_t tunnel, TrajectoryData trajectory) {
    tunnel_reason.at(tunnel) = 0;
    tunnel_trajectory.at(tunnel) = std::move(trajectory);
}

table::DomeSection make_dome_section(const DomeGrid& inner, const DomeGrid& outer,
                                     const Eigen::Isometry3d& T_world_base, double cell_size, double shield_side,
                                     double ball_radius, const JointVector& home) {
    DomeSection dome{};
    const Eigen::Matrix3d R = T_world_base.linear();
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) dome.T_world_base[r * 3 + c] = R(r, c);
        dome.T_world_base[9 + r] = T_world_base.translation()[r];
    }
    dome.inner = make_dome_record(inner);
    dome.outer = make_dome_record(outer);
    dome.cell_size = cell_size;
    dome.shield_side = shield_side;
    dome.ball_radius = ball_radius;
    for (int j = 0; j < kJointCount; ++j) dome.home[j] = home[j];
    return dome;
}

bool encode_table(const TableContent& content, std::vector<unsigned char>& bytes, std::string& error) {
    if (content.dome.outer.cell_count < 0 || content.dome.inner.cell_count < 0) {
        error = "dome cell counts are negative";
        return false;
    }
    const std::size_t tunnels = content.expected_tunnel_count();
    if (tunnels > UINT32_MAX) {
        error = "too many tunnels: " + std::to_string(tunnels);
        return false;
    }
    if (content.tunnel_reason.size() != tunnels || content.tunnel_trajectory.size() != tunnels) {
        error = "content has " + std::to_string(content.tunnel_reason.size()) + " reasons and " +
                std::to_string(content.tunnel_trajectory.size()) + " trajectory slots, the domes need " +
                std::to_string(tunnels) + " tunnels";
        return false;
    }
    if (content.shard_count < 1 || content.shard_index >= content.shard_count) {
        error = "bad shard " + std::to_string(content.shard_index) + " of " + std::to_string(content.shard_count);
        return false;
    }
    if (content.tool_version.size() >= sizeof(TableHeader::tool_version) ||
        content.tool_version.find('\0') != std::string::npos) {
        error = "tool_version \"" + content.tool_version + "\" longer than 31 bytes or contains NUL";
        return false;
    }

    std::vector<std::uint32_t> entries(tunnels);
    std::vector<TrajectoryRecord> records;
    std::vector<ControlPoint> points;
    std::unordered_map<std::string, std::uint32_t> ids;
    std::string key;
    for (std::size_t t = 0; t < tunnels; ++t) {
        const std::uint32_t reason = content.tunnel_reason[t];
        const std::optional<TrajectoryData>& trajectory = content.tunnel_trajectory[t];
        if (trajectory.has_value()) {
            if (reason != 0) {
                error = tunnel_text(t) + " has both a trajectory and reason " + std::to_string(reason);
                return false;
            }
            TrajectoryRecord record;
            if (!make_record(*trajectory, t, record, error)) return false;
            key.clear();
            append_bytes(key, record);
            for (const JointVector& q : trajectory->control_points) append_bytes(key, make_point(q));
            const auto [it, inserted] = ids.try_emplace(key, static_cast<std::uint32_t>(records.size()));
            if (inserted) {
                if (records.size() + 1 >= table::kNoTrajectory ||
                    points.size() + trajectory->control_points.size() > UINT32_MAX) {
                    error = "too many trajectories or control points";
                    return false;
                }
                record.first_control_point = static_cast<std::uint32_t>(points.size());
                records.push_back(record);
                for (const JointVector& q : trajectory->control_points) points.push_back(make_point(q));
            }
            entries[t] = it->second;
        } else {
            if (reason == 0) {
                error = tunnel_text(t) + " has neither a trajectory nor a reason";
                return false;
            }
            if (reason < kFirstReason || reason > kLastReason) {
                error = tunnel_text(t) + " has unknown reason " + std::to_string(reason);
                return false;
            }
            if (reason == kOtherShardReason && content.shard_count == 1) {
                error = tunnel_text(t) + " is other-shard in a complete table";
                return false;
            }
            entries[t] = table::unreachable_entry(static_cast<Unreachable>(reason));
        }
    }

    TableHeader header{};
    std::memcpy(header.magic, table::kMagic, sizeof header.magic);
    header.format_version = table::kFormatVersion;
    header.header_size = sizeof(TableHeader);
    header.cell_hash = content.cell_hash;
    std::memcpy(header.tool_version, content.tool_version.data(), content.tool_version.size());
    header.shard_index = content.shard_index;
    header.shard_count = content.shard_count;
    const std::uint32_t counts[table::kSectionCount] = {1, static_cast<std::uint32_t>(tunnels),
                                                        static_cast<std::uint32_t>(records.size()),
                                                        static_cast<std::uint32_t>(points.size())};
    const void* sources[table::kSectionCount] = {&content.dome, entries.data(), records.data(), points.data()};
    std::uint64_t offset = align_to_section(sizeof(TableHeader));
    for (int s = 0; s < table::kSectionCount; ++s) {
        table::SectionRef& ref = header.sections[s];
        ref.offset = offset;
        ref.count = counts[s];
        ref.stride = kSectionStride[s];
        ref.size = static_cast<std::uint64_t>(ref.count) * ref.stride;
        offset = align_to_section(ref.offset + ref.size);
    }
    header.file_size = offset;

    bytes.assign(static_cast<std::size_t>(header.file_size), 0);
    for (int s = 0; s < table::kSectionCount; ++s) {
        if (header.sections[s].size != 0) {
            std::memcpy(bytes.data() + header.sections[s].offset, sources[s], header.sections[s].size);
        }
    }
    header.payload_crc = crc32c(bytes.data() + sizeof(TableHeader), bytes.size() - sizeof(TableHeader));
    header.header_crc = 0;
    header.header_crc = crc32c(&header, sizeof header);
    std::memcpy(bytes.data(), &header, sizeof header);

    ErrorText check;
    const LoadStatus status =
        validate_table(bytes.data(), bytes.size(), "table image", 0, HashCheck::kSkip, ShardPolicy::kAllowShard, check);
    if (status != LoadStatus::kOk) {
        error = std::string("refusing to write a table the loader rejects: ") + check.c_str();
        bytes.clear();
        return false;
    }
    return true;
}

bool write_file_atomically(const std::string& path, const unsigned char* data, std::size_t size, std::string& error) {
    std::string temp = path + ".tmp.XXXXXX";
    const int fd = ::mkstemp(temp.data());
    if (fd < 0) {
        error = temp + ": cannot create: " + errno_text();
        return false;
    }
    auto fail = [&](const std::string& what) {
        error = what;
        ::close(fd);
        ::unlink(temp.c_str());
        return false;
    };
    if (::fchmod(fd, 0644) != 0) return fail(temp + ": fchmod: " + errno_text());
    std::size_t done = 0;
    while (done < size) {
        const ssize_t n = ::write(fd, data + done, size - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) return fail(temp + ": write: " + errno_text());
        done += static_cast<std::size_t>(n);
    }
    if (::fsync(fd) != 0) return fail(temp + ": fsync: " + errno_text());
    if (::close(fd) != 0) {
        error = temp + ": close: " + errno_text();
        ::unlink(temp.c_str());
        return false;
    }
    if (::rename(temp.c_str(), path.c_str()) != 0) {
        error = temp + " -> " + path + ": rename: " + errno_text();
        ::unlink(temp.c_str());
        return false;
    }
    return fsync_directory_of(path, error);
}

bool write_table(const TableContent& content, const std::string& path, std::string& error) {
    std::vector<unsigned char> bytes;
    if (!encode_table(content, bytes, error)) {
        error = path + ": " + error;
        return false;
    }
    return write_file_atomically(path, bytes.data(), bytes.size(), error);
}

bool read_table(const std::string& path, TableContent& content, std::string& error,
                std::optional<std::uint64_t> expected_cell_hash) {
    TableView view;
    ErrorText text;
    const LoadStatus status =
        view.open(path.c_str(), expected_cell_hash.value_or(0), text,
                  expected_cell_hash.has_value() ? HashCheck::kVerify : HashCheck::kSkip, ShardPolicy::kAllowShard);
    if (status != LoadStatus::kOk) {
        error = text.c_str();
        return false;
    }
    if (!decode_view(view, content, error)) {
        error = path + ": " + error;
        return false;
    }
    return true;
}

bool decode_table_image(const std::vector<unsigned char>& bytes, TableContent& content, std::string& error) {
    TableView view;
    ErrorText text;
    const LoadStatus status =
        view.attach(bytes.data(), bytes.size(), "table image", 0, text, HashCheck::kSkip, ShardPolicy::kAllowShard);
    if (status != LoadStatus::kOk) {
        error = text.c_str();
        return false;
    }
    return decode_view(view, content, error);
}

std::pair<std::size_t, std::size_t> shard_tunnel_range(std::size_t tunnel_count, std::uint32_t index,
                                                       std::uint32_t count) {
    if (count == 0 || index >= count) return {0, 0};
    const std::size_t base = tunnel_count / count;
    const std::size_t extra = tunnel_count % count;
    const std::size_t first = index * base + std::min<std::size_t>(index, extra);
    return {first, first + base + (index < extra ? 1 : 0)};
}

bool extract_shard(const TableContent& full, std::uint32_t index, std::uint32_t count, TableContent& shard,
                   std::string& error) {
    if (count < 1 || index >= count) {
        error = "bad shard " + std::to_string(index) + " of " + std::to_string(count);
        return false;
    }
    if (full.shard_count != 1) {
        error = "extract_shard needs a complete table";
        return false;
    }
    const auto [first, last] = shard_tunnel_range(full.tunnel_count(), index, count);
    shard = full;
    shard.shard_index = index;
    shard.shard_count = count;
    for (std::size_t t = 0; t < shard.tunnel_count(); ++t) {
        if (t < first || t >= last) {
            shard.tunnel_reason[t] = kOtherShardReason;
            shard.tunnel_trajectory[t].reset();
        }
    }
    return true;
}

bool merge_shards(const std::vector<TableContent>& shards, TableContent& out, std::string& error) {
    if (shards.empty()) {
        error = "merge: no shards";
        return false;
    }
    const TableContent& first = shards.front();
    const std::uint32_t count = first.shard_count;
    if (count < 1 || shards.size() != count) {
        error =
            "merge: " + std::to_string(shards.size()) + " shards given, they say shard_count " + std::to_string(count);
        return false;
    }
    const std::size_t tunnels = first.expected_tunnel_count();
    std::vector<bool> seen(count, false);
    for (std::size_t k = 0; k < shards.size(); ++k) {
        const TableContent& shard = shards[k];
        const std::string which =
            "merge: shard #" + std::to_string(k) + " (index " + std::to_string(shard.shard_index) + ")";
        if (std::memcmp(&shard.dome, &first.dome, sizeof(DomeSection)) != 0) {
            error = which + ": dome section differs from the first shard's";
            return false;
        }
        if (shard.cell_hash != first.cell_hash) {
            error = which + ": cell hash differs from the first shard's";
            return false;
        }
        if (shard.tool_version != first.tool_version) {
            error = which + ": tool version \"" + shard.tool_version + "\" differs from \"" + first.tool_version + "\"";
            return false;
        }
        if (shard.shard_count != count || shard.shard_index >= count) {
            error = which + ": shard " + std::to_string(shard.shard_index) + " of " +
                    std::to_string(shard.shard_count) + ", expected one of " + std::to_string(count);
            return false;
        }
        if (seen[shard.shard_index]) {
            error = which + ": shard index given twice";
            return false;
        }
        seen[shard.shard_index] = true;
        if (shard.tunnel_reason.size() != tunnels || shard.tunnel_trajectory.size() != tunnels) {
            error = which + ": wrong number of tunnels";
            return false;
        }
    }

    TableContent merged;
    merged.dome = first.dome;
    merged.cell_hash = first.cell_hash;
    merged.tool_version = first.tool_version;
    merged.shard_index = 0;
    merged.shard_count = 1;
    merged.reset_tunnels();
    std::vector<std::uint32_t> owner(tunnels, UINT32_MAX);
    for (std::size_t k = 0; k < shards.size(); ++k) {
        const TableContent& shard = shards[k];
        for (std::size_t t = 0; t < tunnels; ++t) {
            if (shard.tunnel_reason[t] == kOtherShardReason) continue;
            if (owner[t] != UINT32_MAX) {
                error = "merge: " + tunnel_text(t) + " owned by shards " + std::to_string(owner[t]) + " and " +
                        std::to_string(shard.shard_index);
                return false;
            }
            owner[t] = shard.shard_index;
            merged.tunnel_reason[t] = shard.tunnel_reason[t];
            merged.tunnel_trajectory[t] = shard.tunnel_trajectory[t];
        }
    }
    for (std::size_t t = 0; t < tunnels; ++t) {
        if (owner[t] == UINT32_MAX) {
            error = "merge: " + tunnel_text(t) + " owned by no shard";
            return false;
        }
    }
    out = std::move(merged);
    return true;
}

}  // namespace parry
