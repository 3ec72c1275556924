#pragma once
// Read-only access to a flashed table (table_format.hpp) and the A/B slot directory it lives in.
//
// TableView maps the whole file (PROT_READ, MAP_PRIVATE) and validates it before anything else
// may look at it: the structure first (sizes, magic, version, CRCs, section layout), then every
// value the firmware will later trust (tunnel entries, trajectory ranges, dome grids). Whatever
// the bytes, validation never reads outside the mapping, and once it passes the accessors need
// no further checks beyond the caller's indices. Firmware-grade: no exceptions, no RTTI, no
// heap; errors are LoadStatus values with the details in an ErrorText naming the file.
//
// Checks, in the order they run (the first failing one is reported):
//   kTooSmall       the file cannot hold a TableHeader
//   kBadMagic       magic != "PARRYTBL"
//   kBadVersion     format_version != kFormatVersion
//   kBadHeader      header_size != sizeof(TableHeader)
//   kBadSize        header file_size != the file's actual size
//   kBadHeaderCrc   CRC-32C of the header (header_crc taken as 0) != header_crc
//   kBadSections    a section's stride/size/count/offset is wrong: stride == sizeof(element),
//                   size == count * stride, offset aligned to kSectionAlignment, sections in
//                   Section order packed one after the other (each at align_up(end of the
//                   previous), the first at align_up(header_size)), inside the file, the file
//                   ending at align_up(end of the last); exactly one DomeSection; tunnel count
//                   == outer.cell_count * inner.cell_count; trajectory count < kNoTrajectory
//   kBadPayloadCrc  CRC-32C of bytes [header_size, file_size) != payload_crc
//   kCellMismatch   header cell_hash != the expected one (skippable: HashCheck::kSkip)
//   kBadContent     semantic: tool_version NUL-terminated; shard fields sane (and a shard file
//                   refused unless ShardPolicy::kAllowShard); padding bytes zero; dome grids
//                   consistent (face bits 0..5 only, nu/nv >= 1 exactly on cut faces,
//                   first_cell running totals, cell_count their sum, finite positive sizes);
//                   every tunnel entry a trajectory id < count or kNoTrajectory | known reason
//                   (kOtherShard only in shard files); every trajectory: degree 1..kMaxDegree,
//                   control points degree+1..kMaxControlPoints and inside the section,
//                   reserved0 == 0, finite durations >= 0, all values finite; every control
//                   point finite.
//   kUnsigned       (only with a TableAuthenticator, after every check above) no signature
//   kBadSignature   (idem) the signature is malformed or does not verify (table_signature.hpp)
//
// A/B slots: see open_active_slot() below and tables/FORMAT.md.
#include <cstddef>
#include <cstdint>

#include "parry/dome.hpp"
#include "parry/error_text.hpp"
#include "parry/table_format.hpp"

namespace parry {

enum class LoadStatus : std::uint8_t {
    kOk = 0,
    kOpenFailed,
    kTooSmall,
    kBadMagic,
    kBadVersion,
    kBadHeader,
    kBadSize,
    kBadHeaderCrc,
    kBadSections,
    kBadPayloadCrc,
    kCellMismatch,
    kBadContent,
    kUnsigned,
    kBadSignature,
};

[[nodiscard]] const char* load_status_name(LoadStatus status);

enum class HashCheck : std::uint8_t { kVerify, kSkip };  // kSkip: inspect/merge/flash tools only
enum class ShardPolicy : std::uint8_t { kRequireComplete, kAllowShard };

// What TableView::tunnel_entry returns for a cell index outside the grids: not a trajectory,
// reason byte 0 (never stored in a valid file; unreachable_name() calls it "unknown").
inline constexpr std::uint32_t kOutOfRangeEntry = table::kNoTrajectory;

[[nodiscard]] constexpr std::uint64_t align_to_section(std::uint64_t offset) {
    return (offset + (table::kSectionAlignment - 1)) / table::kSectionAlignment * table::kSectionAlignment;
}

// Stride of each section's elements, in Section order.
inline constexpr std::uint32_t kSectionStride[table::kSectionCount] = {
    sizeof(table::DomeSection), sizeof(std::uint32_t), sizeof(table::TrajectoryRecord), sizeof(table::ControlPoint)};
[[nodiscard]] const char* section_name(int section);

// Tunnel t = outer_cell * inner.cell_count + inner_cell (outer-major).
[[nodiscard]] constexpr std::uint64_t tunnel_index(std::int32_t outer_cell, std::int32_t inner_cell,
                                                   std::int32_t inner_cell_count) {
    return static_cast<std::uint64_t>(outer_cell) * static_cast<std::uint64_t>(inner_cell_count) +
           static_cast<std::uint64_t>(inner_cell);
}

// DomeGrid <-> DomeRecord, field by field.
[[nodiscard]] table::DomeRecord make_dome_record(const DomeGrid& grid);
[[nodiscard]] DomeGrid make_dome_grid(const table::DomeRecord& record);

// Validates a table image in memory. `data` must be 8-byte aligned (a mapping is page aligned);
// `name` is used in messages. On kOk every accessor of TableView may trust the image. The order:
// the image, the header and its CRC, the section layout, the payload CRC and the cell, the content.
[[nodiscard]] LoadStatus validate_table(const unsigned char* data, std::size_t size, const char* name,
                                        std::uint64_t expected_cell_hash, HashCheck hash_check,
                                        ShardPolicy shard_policy, ErrorText& error);

// A check of where a table comes from, run by TableView::open() and open_active_slot() after the
// table passed validate_table(), on the bytes that will be used: the Ed25519 signature of
// table_signature.hpp. Kept behind this interface so the loader itself needs no crypto library.
class TableAuthenticator {
public:
    virtual ~TableAuthenticator() = default;
    // kOk, kUnsigned or kBadSignature; `error` names `path` and what is wrong.
    [[nodiscard]] virtual LoadStatus authenticate(const char* path, const unsigned char* data, std::size_t size,
                                                  ErrorText& error) const = 0;
};

class TableView {
public:
    TableView() = default;
    ~TableView() { close(); }
    TableView(const TableView&) = delete;
    TableView& operator=(const TableView&) = delete;
    TableView(TableView&& other) noexcept { take(other); }
    TableView& operator=(TableView&& other) noexcept {
        if (this != &other) {
            close();
            take(other);
        }
        return *this;
    }

    // Maps and validates `path` (and authenticates it when `authenticator` is given). On failure
    // the view is left as it was (still showing the table it held, if any) and `error` says which
    // file failed which check.
    [[nodiscard]] LoadStatus open(const char* path, std::uint64_t expected_cell_hash, ErrorText& error,
                                  HashCheck hash_check = HashCheck::kVerify,
                                  ShardPolicy shard_policy = ShardPolicy::kRequireComplete,
                                  const TableAuthenticator* authenticator = nullptr);

    // Validates a caller-owned image (8-byte aligned) and views it without copying; the caller
    // keeps it alive and unchanged while the view uses it. For tests and in-memory tools.
    [[nodiscard]] LoadStatus attach(const void* data, std::size_t size, const char* name,
                                    std::uint64_t expected_cell_hash, ErrorText& error,
                                    HashCheck hash_check = HashCheck::kVerify,
                                    ShardPolicy shard_policy = ShardPolicy::kRequireComplete);

    void close();

    [[nodiscard]] bool is_open() const { return data_ != nullptr; }
    [[nodiscard]] const unsigned char* data() const { return data_; }
    [[nodiscard]] std::size_t size() const { return size_; }

    // Precondition for the rest: is_open(). (Without it they return zeroed objects / null.)
    [[nodiscard]] const table::TableHeader& header() const {
        return data_ != nullptr ? *reinterpret_cast<const table::TableHeader*>(data_) : empty_header();
    }
    [[nodiscard]] const table::DomeSection& dome() const {
        return data_ != nullptr ? *reinterpret_cast<const table::DomeSection*>(section(table::Section::kDome))
                                : empty_dome();
    }
    [[nodiscard]] std::uint32_t tunnel_count() const { return count(table::Section::kTunnels); }
    [[nodiscard]] std::uint32_t trajectory_count() const { return count(table::Section::kTrajectories); }
    [[nodiscard]] std::uint32_t control_point_count() const { return count(table::Section::kControlPoints); }

    // The tunnel entry (trajectory id or kNoTrajectory | reason) for an outer and an inner cell;
    // kOutOfRangeEntry when either index is outside its grid.
    [[nodiscard]] std::uint32_t tunnel_entry(std::int32_t outer_cell, std::int32_t inner_cell) const {
        if (data_ == nullptr) return kOutOfRangeEntry;
        const table::DomeSection& d = dome();
        if (outer_cell < 0 || outer_cell >= d.outer.cell_count || inner_cell < 0 || inner_cell >= d.inner.cell_count) {
            return kOutOfRangeEntry;
        }
        return tunnel_entries()[tunnel_index(outer_cell, inner_cell, d.inner.cell_count)];
    }
    [[nodiscard]] const std::uint32_t* tunnel_entries() const {
        return reinterpret_cast<const std::uint32_t*>(section(table::Section::kTunnels));
    }
    // nullptr when id >= trajectory_count().
    [[nodiscard]] const table::TrajectoryRecord* trajectory(std::uint32_t id) const {
        if (data_ == nullptr || id >= trajectory_count()) return nullptr;
        return reinterpret_cast<const table::TrajectoryRecord*>(section(table::Section::kTrajectories)) + id;
    }
    // The record's control_point_count points (validated to lie inside the section).
    [[nodiscard]] const table::ControlPoint* control_points(const table::TrajectoryRecord& record) const {
        if (data_ == nullptr || static_cast<std::uint64_t>(record.first_control_point) + record.control_point_count >
                                    control_point_count()) {
            return nullptr;
        }
        return reinterpret_cast<const table::ControlPoint*>(section(table::Section::kControlPoints)) +
               record.first_control_point;
    }
    [[nodiscard]] DomeGrid inner_grid() const { return make_dome_grid(dome().inner); }
    [[nodiscard]] DomeGrid outer_grid() const { return make_dome_grid(dome().outer); }

private:
    const unsigned char* data_ = nullptr;
    std::size_t size_ = 0;
    bool mapped_ = false;

    void take(TableView& other);
    [[nodiscard]] const unsigned char* section(table::Section s) const {
        return data_ + header().sections[static_cast<int>(s)].offset;
    }
    [[nodiscard]] std::uint32_t count(table::Section s) const {
        return data_ != nullptr ? header().sections[static_cast<int>(s)].count : 0;
    }
    static const table::TableHeader& empty_header();
    static const table::DomeSection& empty_dome();
};

// ---------------------------------------------------------------------------------------------
// A/B slots. A slot directory holds slot-a.parry, slot-b.parry and `active`, a 2-byte text file
// "a\n" or "b\n" naming the slot to boot. parry-flash writes only the slot not in use and flips
// `active` last (tables/FORMAT.md has the steps), so one of the two is always a complete table.

inline constexpr std::size_t kSlotPathCapacity = 512;

// "<dir>/slot-<slot>.parry" (slot 'a' or 'b'); false if it does not fit.
[[nodiscard]] bool slot_file_path(const char* dir, char slot, char* out, std::size_t capacity);
[[nodiscard]] bool active_file_path(const char* dir, char* out, std::size_t capacity);
[[nodiscard]] constexpr char other_slot(char slot) { return slot == 'a' ? 'b' : 'a'; }

enum class ActiveFile : std::uint8_t { kValid, kMissing, kGarbage };

// Reads <dir>/active. kValid sets `slot` to 'a' or 'b'; otherwise `error` says what is wrong
// and `slot` is left alone.
[[nodiscard]] ActiveFile read_active_file(const char* dir, char& slot, ErrorText& error);

// Opens the table the slot directory says is active; if that fails (or `active` is missing or
// garbage, in which case slot a counts as named), opens the other slot instead. Returns kOk if
// either loaded; `which_slot_used` (may be null) gets 'a' or 'b', or '\0' if none did. On a
// fallback `error` holds a note saying why (a log line, not a failure); after a clean load it
// is empty. If both fail the result is the first slot's status and `error` names both files
// and both failed checks; `view` is then left as it was. With an `authenticator`, a slot whose
// table it refuses counts as failed like any other check.
[[nodiscard]] LoadStatus open_active_slot(const char* dir, std::uint64_t expected_cell_hash, TableView& view,
                                          ErrorText& error, char* which_slot_used,
                                          HashCheck hash_check = HashCheck::kVerify,
                                          const TableAuthenticator* authenticator = nullptr);

}  // namespace parry
