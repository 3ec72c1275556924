#pragma once
// Host side of the table file (include/parry/table_format.hpp): the table as plain in-memory
// content, its deterministic serialisation, reading it back through the firmware's validating
// TableView, and merging shards built separately.
//
// Determinism: the bytes written depend only on the content. Trajectories are stored once per
// distinct (byte-identical) record + control points and numbered in order of first use by
// increasing tunnel index; every padding byte is zero. A merged set of shards therefore writes
// exactly the bytes the unsharded build would have written.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "parry/dome.hpp"
#include "parry/joints.hpp"
#include "parry/table_format.hpp"
#include "plan/trajectory_data.hpp"

namespace parry {

struct TableContent {
    table::DomeSection dome{};
    std::uint64_t cell_hash = 0;
    std::uint32_t shard_index = 0;  // 0 and 1 for a complete table
    std::uint32_t shard_count = 1;
    // Per tunnel (tunnel_index(): outer-major), both of size outer.cell_count * inner.cell_count.
    // tunnel_reason[t] is 0 when tunnel t has a trajectory, else static_cast<uint32_t> of its
    // table::Unreachable reason (kOtherShard: another shard owns it; only in shard files).
    std::vector<std::uint32_t> tunnel_reason;
    std::vector<std::optional<TrajectoryData>> tunnel_trajectory;
    std::string tool_version;  // < 32 bytes, e.g. "parry-table 0.1.0"

    [[nodiscard]] std::size_t tunnel_count() const { return tunnel_reason.size(); }
    // outer.cell_count * inner.cell_count from `dome` (0 if either is negative).
    [[nodiscard]] std::size_t expected_tunnel_count() const;
    // Sizes both per-tunnel vectors for `dome` with every tunnel unset (reason 0, no trajectory).
    void reset_tunnels();
    void set_unreachable(std::size_t tunnel, table::Unreachable why);
    void set_trajectory(std::size_t tunnel, TrajectoryData trajectory);
};

// A DomeSection from the grids and cell values the builder has.
[[nodiscard]] table::DomeSection make_dome_section(const DomeGrid& inner, const DomeGrid& outer,
                                                   const Eigen::Isometry3d& T_world_base, double cell_size,
                                                   double shield_side, double ball_radius, const JointVector& home);

// Content -> file image / file. The image is validated with the firmware loader before it is
// returned or written (hash not checked, shards allowed), so nothing the loader would refuse is
// ever produced. write_table writes <path>.tmp.XXXXXX, fsyncs it, renames it over `path` and
// fsyncs the directory.
[[nodiscard]] bool encode_table(const TableContent& content, std::vector<unsigned char>& bytes, std::string& error);
[[nodiscard]] bool write_table(const TableContent& content, const std::string& path, std::string& error);
// `size` bytes to `path`, mode 0644, the same way: temporary file, fsync, rename, directory fsync.
[[nodiscard]] bool write_file_atomically(const std::string& path, const unsigned char* data, std::size_t size,
                                         std::string& error);

// File -> content, through TableView (every check of table_loader.hpp). The cell hash is
// checked only when `expected_cell_hash` is given (inspect/merge pass nullopt); shard files are
// accepted. decode_table works on an already validated view.
[[nodiscard]] bool read_table(const std::string& path, TableContent& content, std::string& error,
                              std::optional<std::uint64_t> expected_cell_hash = std::nullopt);
[[nodiscard]] bool decode_table_image(const std::vector<unsigned char>& bytes, TableContent& content,
                                      std::string& error);

// Suggested partition for sharded builds: shard `index` of `count` owns tunnels [first, second)
// (contiguous, sizes differ by at most one). merge_shards accepts any partition, though.
[[nodiscard]] std::pair<std::size_t, std::size_t> shard_tunnel_range(std::size_t tunnel_count, std::uint32_t index,
                                                                     std::uint32_t count);
// Shard `index` of `count` of a complete content using shard_tunnel_range (tests, tools).
[[nodiscard]] bool extract_shard(const TableContent& full, std::uint32_t index, std::uint32_t count,
                                 TableContent& shard, std::string& error);

// Shards -> complete content. All shards must agree on dome, cell hash, tool version and
// shard_count, carry each shard_index 0..count-1 once, and own every tunnel exactly once (a
// shard owns a tunnel whose reason is not kOtherShard). `out` is a complete table (shard 0 of 1).
[[nodiscard]] bool merge_shards(const std::vector<TableContent>& shards, TableContent& out, std::string& error);

}  // namespace parry
