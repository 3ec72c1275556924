// The table loader (a flashed table file, mapped by parryd) on arbitrary images, header and every
// section. The first input byte picks how: bit 0 set recomputes both CRCs and the size field
// after the mutation (so the semantic checks behind them are reached), bit 1 allows a shard.
// The mutator aims half of its mutations at the first 4 KB (the header, the dome section, the
// starts of the others: where the loader's checks read), not at the control points that fill the
// rest of a table.
// On an image the loader accepts, every accessor is used on every entry, trajectory and control
// point, and the constant-time query runs on lines through the domes: an accepted image must be
// safe to read everywhere.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <algorithm>
#include <cstring>
#include <new>

#include "parry/crc32c.hpp"
#include "parry/table_loader.hpp"
#include "parry/table_query.hpp"

// Where the reads go, so the optimiser keeps them (and ASan checks them).
volatile double fuzz_sink;

namespace {

void fix_size_and_crcs(unsigned char* image, std::size_t size) {
    parry::table::TableHeader header;
    std::memcpy(&header, image, sizeof header);
    header.file_size = size;
    if (header.header_size <= size)
        header.payload_crc = parry::crc32c(image + header.header_size, size - header.header_size);
    header.header_crc = 0;
    header.header_crc = parry::crc32c(&header, sizeof header);
    std::memcpy(image, &header, sizeof header);
}

void read_everything(const parry::TableView& view) {
    double sum = 0.0;
    const parry::table::DomeSection& dome = view.dome();
    for (std::int32_t o = 0; o < dome.outer.cell_count; ++o) {
        for (std::int32_t i = 0; i < dome.inner.cell_count; ++i) {
            const std::uint32_t entry = view.tunnel_entry(o, i);
            if (!parry::table::is_trajectory(entry)) continue;
            const parry::table::TrajectoryRecord* record = view.trajectory(entry);
            if (record == nullptr || view.control_points(*record) == nullptr) std::abort();  // validated: must exist
        }
    }
    for (std::uint32_t t = 0; t < view.trajectory_count(); ++t) {
        const parry::table::TrajectoryRecord& record = *view.trajectory(t);
        const parry::table::ControlPoint* points = view.control_points(record);
        for (std::uint32_t p = 0; p < record.control_point_count; ++p) sum += points[p].q[0] + points[p].q[5];
    }
    const parry::TableQuery query(view);
    const parry::DomeGrid outer = view.outer_grid();
    for (int k = 0; k < 8; ++k) {  // lines from outside the outer dome through its centre, each octant
        parry::BallisticPath path;
        const Eigen::Vector3d direction((k & 1) ? 1.0 : -1.0, (k & 2) ? 1.0 : -1.0, (k & 4) ? 0.5 : -0.5);
        path.p0 = outer.center + 3.0 * outer.half.norm() * direction;
        path.v0 = -direction * 10.0;
        path.gravity = Eigen::Vector3d::Zero();
        const parry::TableAnswer answer = query.query_world(path);
        if (answer.trajectory != nullptr) {
            sum += answer.trajectory->duration + answer.control_points[answer.trajectory->control_point_count - 1].q[0];
        }
    }
    fuzz_sink = sum;
}

}  // namespace

extern "C" std::size_t LLVMFuzzerMutate(std::uint8_t* data, std::size_t size, std::size_t max_size);

extern "C" std::size_t LLVMFuzzerCustomMutator(std::uint8_t* data, std::size_t size, std::size_t max_size,
                                               unsigned int seed) {
    constexpr std::size_t kHead = 4096;
    if (size <= kHead + 1 || (seed & 1u) != 0) return LLVMFuzzerMutate(data, size, max_size);
    // The head, mutated in place to a length that still fits; the tail is put back behind it. The
    // mutation may use the head's room (up to 2 kHead) as scratch: the part of the tail there is saved.
    std::uint8_t* head = data + 1;
    const std::size_t tail = size - 1 - kHead;
    const std::size_t saved_size = std::min(tail, kHead);
    static std::uint8_t saved[kHead];
    std::memcpy(saved, head + kHead, saved_size);
    const std::size_t grown = LLVMFuzzerMutate(head, kHead, std::min(max_size - 1 - tail, 2 * kHead));
    std::memmove(head + grown + saved_size, head + kHead + saved_size, tail - saved_size);
    std::memcpy(head + grown, saved, saved_size);
    return 1 + grown + tail;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size < 1) return 0;
    const std::uint8_t mode = data[0];
    ++data;
    --size;
    // A mapping is page aligned; the loader needs 8.
    auto* image = static_cast<unsigned char*>(::operator new (size + 1, std::align_val_t{8}));
    std::memcpy(image, data, size);
    if ((mode & 1) != 0 && size >= sizeof(parry::table::TableHeader)) fix_size_and_crcs(image, size);
    parry::TableView view;
    parry::ErrorText error;
    const auto shards = (mode & 2) != 0 ? parry::ShardPolicy::kAllowShard : parry::ShardPolicy::kRequireComplete;
    if (view.attach(image, size, "fuzz.parry", 0, error, parry::HashCheck::kSkip, shards) == parry::LoadStatus::kOk) {
        read_everything(view);
    }
    view.close();
    ::operator delete (image, std::align_val_t{8});
    return 0;
}
