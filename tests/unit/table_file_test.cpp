// Table file format: CRC, writer/reader round trip, determinism, shard merge, the firmware
// loader against truncation / bit flips / garbage, A/B slot fallback, and parry-flash's crash
// safety (fork+exec of build/parry-flash with PARRY_FLASH_CRASH_AFTER at every step).
#include <fcntl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "flash/slot_install.hpp"
#include "parry/crc32c.hpp"
#include "parry/table_loader.hpp"
#include "table/table_file.hpp"

namespace fs = std::filesystem;
using namespace parry;
using table::Unreachable;

namespace {

using Bytes = std::vector<unsigned char>;

// ---------------------------------------------------------------------------- fixtures

DomeGrid small_inner() {
    return DomeGrid::make(Eigen::Vector3d(1.0, 0.0, 1.0), Eigen::Vector3d(0.3, 0.3, 0.3),
                          static_cast<std::uint8_t>((1u << 0) | (1u << 4)), 0.3);  // +x, +z: 2x2 each
}
DomeGrid small_outer() {
    return DomeGrid::make(Eigen::Vector3d(1.0, 0.0, 1.0), Eigen::Vector3d(0.6, 0.6, 0.45),
                          static_cast<std::uint8_t>((1u << 0) | (1u << 2) | (1u << 4)), 0.3);
}

TrajectoryData random_trajectory(std::mt19937& rng) {
    std::uniform_real_distribution<double> angle(-3.0, 3.0);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    TrajectoryData t;
    t.degree = std::uniform_int_distribution<int>(1, static_cast<int>(table::kMaxDegree))(rng);
    const int count = std::uniform_int_distribution<int>(t.degree + 1, std::min(64, t.degree + 12))(rng);
    for (int i = 0; i < count; ++i) {
        JointVector q;
        for (int j = 0; j < kJointCount; ++j) q[j] = angle(rng);
        t.control_points.push_back(q);
    }
    t.duration = 0.2 + unit(rng);
    t.block_time = t.duration * unit(rng);
    t.centerline_distance = unit(rng);
    t.shield_position = Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
    t.shield_normal = Eigen::Vector3d(unit(rng), unit(rng), 1.0).normalized();
    t.goal = t.control_points.back();
    return t;
}

// A complete table: ~30% unreachable, duplicates among the trajectories.
TableContent make_content(unsigned seed, std::size_t* distinct = nullptr) {
    std::mt19937 rng(seed);
    TableContent c;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translate(Eigen::Vector3d(0.0, 0.0, 0.5));
    JointVector home;
    home << 0.0, -0.3, 0.4, 0.0, 0.5, 0.0;
    c.dome = make_dome_section(small_inner(), small_outer(), T, 0.3, 0.35, 0.05, home);
    c.cell_hash = 0x1234'5678'9abc'def0ull ^ seed;
    c.tool_version = "parry-table test";
    c.reset_tunnels();
    std::vector<TrajectoryData> made;
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    for (std::size_t t = 0; t < c.tunnel_count(); ++t) {
        const double r = unit(rng);
        if (r < 0.3) {
            c.set_unreachable(t, static_cast<Unreachable>(std::uniform_int_distribution<int>(1, 4)(rng)));
        } else if (r < 0.5 && !made.empty()) {
            c.set_trajectory(t, made[std::uniform_int_distribution<std::size_t>(0, made.size() - 1)(rng)]);
        } else {
            made.push_back(random_trajectory(rng));
            c.set_trajectory(t, made.back());
        }
    }
    if (distinct != nullptr) *distinct = made.size();
    return c;
}

void expect_same(const TableContent& a, const TableContent& b) {
    EXPECT_EQ(std::memcmp(&a.dome, &b.dome, sizeof a.dome), 0);
    EXPECT_EQ(a.cell_hash, b.cell_hash);
    EXPECT_EQ(a.shard_index, b.shard_index);
    EXPECT_EQ(a.shard_count, b.shard_count);
    EXPECT_EQ(a.tool_version, b.tool_version);
    ASSERT_EQ(a.tunnel_reason, b.tunnel_reason);
    ASSERT_EQ(a.tunnel_trajectory.size(), b.tunnel_trajectory.size());
    for (std::size_t t = 0; t < a.tunnel_trajectory.size(); ++t) {
        ASSERT_EQ(a.tunnel_trajectory[t].has_value(), b.tunnel_trajectory[t].has_value()) << "tunnel " << t;
        if (a.tunnel_trajectory[t]) {
            EXPECT_TRUE(*a.tunnel_trajectory[t] == *b.tunnel_trajectory[t]) << "tunnel " << t;
        }
    }
}

Bytes encode(const TableContent& c) {
    Bytes bytes;
    std::string error;
    EXPECT_TRUE(encode_table(c, bytes, error)) << error;
    return bytes;
}

Bytes read_bytes(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return Bytes(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void write_bytes(const std::string& path, const Bytes& bytes) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

LoadStatus check(const Bytes& bytes, std::uint64_t hash = 0, HashCheck hc = HashCheck::kSkip,
                 ShardPolicy sp = ShardPolicy::kAllowShard, ErrorText* text = nullptr) {
    ErrorText local;
    // A fresh heap copy: 16-byte aligned, and exactly bytes.size() long so ASan sees overreads.
    std::unique_ptr<unsigned char[]> copy(new unsigned char[bytes.empty() ? 1 : bytes.size()]);
    if (!bytes.empty()) std::memcpy(copy.get(), bytes.data(), bytes.size());
    return validate_table(copy.get(), bytes.size(), "image", hash, hc, sp, text != nullptr ? *text : local);
}

table::TableHeader header_of(const Bytes& bytes) {
    table::TableHeader h;
    std::memcpy(&h, bytes.data(), sizeof h);
    return h;
}

// Recompute both CRCs after a deliberate edit, so the semantic checks are what trips.
void refresh_crcs(Bytes& bytes) {
    table::TableHeader h = header_of(bytes);
    h.payload_crc = crc32c(bytes.data() + sizeof h, bytes.size() - sizeof h);
    h.header_crc = 0;
    h.header_crc = crc32c(&h, sizeof h);
    std::memcpy(bytes.data(), &h, sizeof h);
}

struct TempDir {
    std::string path;
    TempDir() {
        char tmpl[] = "/tmp/parry-table-test.XXXXXX";
        path = ::mkdtemp(tmpl);
    }
    ~TempDir() { fs::remove_all(path); }
    [[nodiscard]] std::string operator/(const std::string& name) const { return path + "/" + name; }
};

// ---------------------------------------------------------------------------- CRC

TEST(Crc32c, CheckValue) {
    EXPECT_EQ(crc32c("123456789", 9), 0xE3069283u);
    EXPECT_EQ(crc32c("", 0), 0u);
    const auto* p = reinterpret_cast<const unsigned char*>("123456789");
    const std::uint32_t streamed = crc32c_final(crc32c_update(crc32c_update(kCrc32cInit, p, 4), p + 4, 5));
    EXPECT_EQ(streamed, 0xE3069283u);
}

TEST(Crc32c, SlicedMatchesBytewise) {
    std::mt19937 rng(5);
    Bytes data(1000);
    for (auto& b : data) b = static_cast<unsigned char>(rng());
    for (std::size_t start = 0; start < 9; ++start) {
        for (std::size_t len = 0; start + len <= data.size(); len += 1 + len / 3) {
            std::uint32_t ref = kCrc32cInit;
            for (std::size_t i = start; i < start + len; ++i) ref = (ref >> 8) ^ kCrc32cTable[(ref ^ data[i]) & 0xFFu];
            ASSERT_EQ(crc32c(data.data() + start, len), crc32c_final(ref)) << start << "+" << len;
        }
    }
}

TEST(PosixCksum, MatchesCksumTool) {
    const Bytes bytes = encode(make_content(7));
    TempDir dir;
    write_bytes(dir / "t.parry", bytes);
    std::FILE* pipe = ::popen(("cksum < " + (dir / "t.parry")).c_str(), "r");
    ASSERT_NE(pipe, nullptr);
    unsigned long sum = 0;
    unsigned long size = 0;
    ASSERT_EQ(std::fscanf(pipe, "%lu %lu", &sum, &size), 2);
    ::pclose(pipe);
    EXPECT_EQ(size, bytes.size());
    EXPECT_EQ(sum, posix_cksum(bytes.data(), bytes.size()));
    EXPECT_EQ(posix_cksum(reinterpret_cast<const unsigned char*>("123456789"), 9), 930766865u);
}

// ---------------------------------------------------------------------------- writer / reader

TEST(TableFile, RoundTripDedupesAndNumbersByFirstUse) {
    std::size_t distinct = 0;
    const TableContent content = make_content(1, &distinct);
    TempDir dir;
    std::string error;
    ASSERT_TRUE(write_table(content, dir / "t.parry", error)) << error;
    TableContent back;
    ASSERT_TRUE(read_table(dir / "t.parry", back, error, content.cell_hash)) << error;
    expect_same(content, back);

    TableView view;
    ErrorText text;
    ASSERT_EQ(view.open((dir / "t.parry").c_str(), content.cell_hash, text), LoadStatus::kOk) << text.c_str();
    EXPECT_EQ(view.trajectory_count(), distinct);  // duplicates stored once
    EXPECT_LT(distinct, content.tunnel_count());
    std::uint32_t next_new = 0;
    for (std::uint32_t t = 0; t < view.tunnel_count(); ++t) {
        const std::uint32_t e = view.tunnel_entries()[t];
        if (!table::is_trajectory(e)) continue;
        EXPECT_LE(e, next_new) << "ids in order of first use";
        if (e == next_new) ++next_new;
    }
    EXPECT_EQ(next_new, distinct);
    EXPECT_EQ(view.size() % table::kSectionAlignment, 0u);

    // Accessors.
    const DomeGrid inner = view.inner_grid();
    const DomeGrid outer = view.outer_grid();
    EXPECT_EQ(inner.cell_count, small_inner().cell_count);
    EXPECT_EQ(outer.cell_count, small_outer().cell_count);
    EXPECT_TRUE(inner.cell_center(3).isApprox(small_inner().cell_center(3)));
    EXPECT_EQ(view.tunnel_entry(-1, 0), kOutOfRangeEntry);
    EXPECT_EQ(view.tunnel_entry(0, inner.cell_count), kOutOfRangeEntry);
    EXPECT_EQ(view.tunnel_entry(outer.cell_count, 0), kOutOfRangeEntry);
    EXPECT_FALSE(table::is_trajectory(kOutOfRangeEntry));
    EXPECT_EQ(view.trajectory(view.trajectory_count()), nullptr);
    for (std::int32_t o = 0; o < outer.cell_count; ++o) {
        for (std::int32_t i = 0; i < inner.cell_count; ++i) {
            const std::size_t t = tunnel_index(o, i, inner.cell_count);
            const std::uint32_t e = view.tunnel_entry(o, i);
            if (content.tunnel_trajectory[t]) {
                ASSERT_TRUE(table::is_trajectory(e));
                const table::TrajectoryRecord* r = view.trajectory(e);
                ASSERT_NE(r, nullptr);
                const table::ControlPoint* cp = view.control_points(*r);
                ASSERT_NE(cp, nullptr);
                EXPECT_EQ(cp[0].q[2], content.tunnel_trajectory[t]->control_points[0][2]);
                EXPECT_EQ(r->duration, content.tunnel_trajectory[t]->duration);
            } else {
                EXPECT_EQ(static_cast<std::uint32_t>(table::unreachable_reason(e)), content.tunnel_reason[t]);
            }
        }
    }
    // Movable.
    TableView moved = std::move(view);
    EXPECT_FALSE(view.is_open());  // NOLINT(bugprone-use-after-move)
    EXPECT_TRUE(moved.is_open());
    EXPECT_EQ(moved.header().cell_hash, content.cell_hash);
}

TEST(TableFile, DeterministicBytes) {
    const TableContent content = make_content(2);
    TempDir dir;
    std::string error;
    ASSERT_TRUE(write_table(content, dir / "a.parry", error)) << error;
    ASSERT_TRUE(write_table(content, dir / "b.parry", error)) << error;
    const Bytes a = read_bytes(dir / "a.parry");
    EXPECT_EQ(a, read_bytes(dir / "b.parry"));
    EXPECT_EQ(a, encode(content));
    TableContent back;
    ASSERT_TRUE(read_table(dir / "a.parry", back, error)) << error;
    EXPECT_EQ(encode(back), a);  // read -> write reproduces the file
    EXPECT_FALSE(fs::exists(dir / "a.parry.tmp"));
}

TEST(TableFile, WriterRefusesInconsistentContent) {
    std::string error;
    Bytes bytes;
    TableContent c = make_content(3);
    c.tunnel_reason[0] = 2;  // both reason and trajectory (or a reason where one was)
    c.tunnel_trajectory[0] = random_trajectory(*std::make_unique<std::mt19937>(1));
    EXPECT_FALSE(encode_table(c, bytes, error));
    c = make_content(3);
    c.tunnel_reason[1] = 0;
    c.tunnel_trajectory[1].reset();
    EXPECT_FALSE(encode_table(c, bytes, error));
    c = make_content(3);
    c.set_unreachable(2, Unreachable::kOtherShard);  // only in shard files
    EXPECT_FALSE(encode_table(c, bytes, error));
    c = make_content(3);
    c.tunnel_reason.pop_back();
    EXPECT_FALSE(encode_table(c, bytes, error));
    c = make_content(3);
    c.tool_version = std::string(40, 'x');
    EXPECT_FALSE(encode_table(c, bytes, error));
    c = make_content(3);
    for (auto& t : c.tunnel_trajectory) {
        if (t) {
            t->duration = std::nan("");
            break;
        }
    }
    EXPECT_FALSE(encode_table(c, bytes, error));
    EXPECT_NE(error.find("refusing"), std::string::npos) << error;
}

TEST(TableFile, ShardMergeIsByteIdentical) {
    const TableContent full = make_content(4);
    const Bytes expected = encode(full);
    TempDir dir;
    for (std::uint32_t count : {1u, 2u, 3u, 7u}) {
        std::vector<TableContent> shards;
        for (std::uint32_t k = 0; k < count; ++k) {
            TableContent shard;
            std::string error;
            ASSERT_TRUE(extract_shard(full, k, count, shard, error)) << error;
            const std::string path = dir / ("shard" + std::to_string(k) + ".parry");
            ASSERT_TRUE(write_table(shard, path, error)) << error;
            if (count > 1) {  // the firmware refuses shards
                TableView v;
                ErrorText text;
                EXPECT_EQ(v.open(path.c_str(), shard.cell_hash, text), LoadStatus::kBadContent);
                EXPECT_NE(std::string(text.c_str()).find("merge the shards"), std::string::npos) << text.c_str();
            }
            TableContent back;
            ASSERT_TRUE(read_table(path, back, error)) << error;
            shards.push_back(back);
        }
        std::reverse(shards.begin(), shards.end());  // order of the inputs does not matter
        TableContent merged;
        std::string error;
        ASSERT_TRUE(merge_shards(shards, merged, error)) << error;
        EXPECT_EQ(encode(merged), expected) << count << " shards";
    }

    // Refusals.
    std::vector<TableContent> shards(3);
    std::string error;
    for (std::uint32_t k = 0; k < 3; ++k) ASSERT_TRUE(extract_shard(full, k, 3, shards[k], error));
    TableContent out;
    auto missing = shards;
    missing.pop_back();
    EXPECT_FALSE(merge_shards(missing, out, error));
    auto twice = shards;
    twice[2] = twice[1];
    EXPECT_FALSE(merge_shards(twice, out, error));
    auto hash = shards;
    hash[1].cell_hash ^= 1;
    EXPECT_FALSE(merge_shards(hash, out, error));
    EXPECT_NE(error.find("cell hash"), std::string::npos);
    auto overlap = shards;
    const std::size_t t = shard_tunnel_range(full.tunnel_count(), 1, 3).first;
    overlap[0].tunnel_reason[t] = full.tunnel_reason[t];
    overlap[0].tunnel_trajectory[t] = full.tunnel_trajectory[t];
    EXPECT_FALSE(merge_shards(overlap, out, error));
    EXPECT_NE(error.find("owned by shards"), std::string::npos) << error;
    auto hole = shards;
    hole[2].tunnel_reason[full.tunnel_count() - 1] = static_cast<std::uint32_t>(Unreachable::kOtherShard);
    hole[2].tunnel_trajectory[full.tunnel_count() - 1].reset();
    EXPECT_FALSE(merge_shards(hole, out, error));
    EXPECT_NE(error.find("owned by no shard"), std::string::npos) << error;
}

// ---------------------------------------------------------------------------- loader robustness

TEST(TableLoader, CellHash) {
    const TableContent c = make_content(5);
    const Bytes bytes = encode(c);
    EXPECT_EQ(check(bytes, c.cell_hash, HashCheck::kVerify), LoadStatus::kOk);
    ErrorText text;
    EXPECT_EQ(check(bytes, c.cell_hash + 1, HashCheck::kVerify, ShardPolicy::kAllowShard, &text),
              LoadStatus::kCellMismatch);
    EXPECT_NE(std::string(text.c_str()).find("cell mismatch"), std::string::npos);
    EXPECT_EQ(check(bytes, c.cell_hash + 1, HashCheck::kSkip), LoadStatus::kOk);
    TempDir dir;
    write_bytes(dir / "t.parry", bytes);
    TableView view;
    EXPECT_EQ(view.open((dir / "t.parry").c_str(), 99, text), LoadStatus::kCellMismatch);
    EXPECT_NE(std::string(text.c_str()).find(dir / "t.parry"), std::string::npos) << "names the file";
    EXPECT_EQ(view.open((dir / "missing.parry").c_str(), 99, text), LoadStatus::kOpenFailed);
    EXPECT_FALSE(view.is_open());
}

TEST(TableLoader, TruncationNeverLoads) {
    const Bytes bytes = encode(make_content(6));
    const table::TableHeader h = header_of(bytes);
    std::set<std::size_t> cuts = {0, 1, sizeof h - 1, sizeof h, sizeof h + 1};
    for (const auto& s : h.sections) {
        for (std::uint64_t edge : {s.offset, s.offset + s.size}) {
            for (int d = -1; d <= 1; ++d) cuts.insert(static_cast<std::size_t>(static_cast<std::int64_t>(edge) + d));
        }
    }
    for (std::size_t n = 0; n < bytes.size(); ++n) cuts.insert(n);  // small file: every length
    for (std::size_t n : cuts) {
        if (n >= bytes.size()) continue;
        const LoadStatus s = check(Bytes(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(n)));
        ASSERT_NE(s, LoadStatus::kOk) << "length " << n;
        ASSERT_TRUE(s == LoadStatus::kTooSmall || s == LoadStatus::kBadSize) << n << " " << load_status_name(s);
    }
    // Through real files at every section boundary, and with the size field fixed up too.
    TempDir dir;
    for (const auto& s : h.sections) {
        for (std::uint64_t edge : {s.offset, s.offset + s.size}) {
            if (edge >= bytes.size()) continue;
            Bytes cut(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(edge));
            write_bytes(dir / "cut.parry", cut);
            TableView view;
            ErrorText text;
            EXPECT_NE(view.open((dir / "cut.parry").c_str(), 0, text, HashCheck::kSkip), LoadStatus::kOk);
            if (cut.size() >= sizeof h) {  // lie about the size: section or CRC checks catch it
                table::TableHeader lie = header_of(cut);
                lie.file_size = cut.size();
                std::memcpy(cut.data(), &lie, sizeof lie);
                refresh_crcs(cut);
                EXPECT_EQ(check(cut), LoadStatus::kBadSections) << edge;
            }
        }
    }
}

TEST(TableLoader, EverySingleBitFlipIsDetected) {
    const Bytes bytes = encode(make_content(8));
    ASSERT_EQ(check(bytes), LoadStatus::kOk);
    std::mt19937 rng(42);
    std::uniform_int_distribution<std::size_t> pick(0, bytes.size() * 8 - 1);
    Bytes flipped = bytes;
    int flips = 0;
    auto flip = [&](std::size_t bit) {
        flipped[bit / 8] ^= static_cast<unsigned char>(1u << (bit % 8));
        const LoadStatus s = check(flipped);
        flipped[bit / 8] ^= static_cast<unsigned char>(1u << (bit % 8));
        ++flips;
        return s;
    };
    for (std::size_t bit = 0; bit < sizeof(table::TableHeader) * 8; ++bit) {  // the header exhaustively
        ASSERT_NE(flip(bit), LoadStatus::kOk) << "header bit " << bit;
    }
    for (int i = 0; i < 6000; ++i) {
        const std::size_t bit = pick(rng);
        ASSERT_NE(flip(bit), LoadStatus::kOk) << "bit " << bit;
    }
    EXPECT_GE(flips, 5000);
}

TEST(TableLoader, GarbageNeverCrashes) {
    std::mt19937 rng(3);
    const Bytes valid = encode(make_content(9));
    // Pure noise.
    for (int i = 0; i < 300; ++i) {
        Bytes junk(std::uniform_int_distribution<std::size_t>(0, 4096)(rng));
        for (auto& b : junk) b = static_cast<unsigned char>(rng());
        EXPECT_NE(check(junk), LoadStatus::kOk);
    }
    // A plausible header (magic, version, sizes, CRC right) over random section refs.
    for (int i = 0; i < 3000; ++i) {
        Bytes junk = valid;
        table::TableHeader h = header_of(junk);
        auto& s = h.sections[std::uniform_int_distribution<int>(0, table::kSectionCount - 1)(rng)];
        switch (rng() % 4) {
            case 0: s.offset = rng() % (junk.size() + 200); break;
            case 1: s.count = static_cast<std::uint32_t>(rng()); break;
            case 2: s.size = rng() % (junk.size() + 200); break;
            default:
                s.count = static_cast<std::uint32_t>(rng() % 300);
                s.size = s.count * s.stride;
                break;
        }
        std::memcpy(junk.data(), &h, sizeof h);
        refresh_crcs(junk);
        const LoadStatus st = check(junk);
        EXPECT_TRUE(st == LoadStatus::kBadSections || st == LoadStatus::kOk) << load_status_name(st);
    }
    // Valid structure, random payload bytes, CRCs fixed: only the semantic checks stand between
    // the bytes and the firmware. Must never crash or read outside; mostly kBadContent.
    int content_rejects = 0;
    for (int i = 0; i < 3000; ++i) {
        Bytes junk = valid;
        const int edits = 1 + static_cast<int>(rng() % 8);
        for (int e = 0; e < edits; ++e) {
            const std::size_t at = sizeof(table::TableHeader) + rng() % (junk.size() - sizeof(table::TableHeader));
            junk[at] = static_cast<unsigned char>(rng());
        }
        refresh_crcs(junk);
        const LoadStatus st = check(junk);
        ASSERT_TRUE(st == LoadStatus::kOk || st == LoadStatus::kBadContent || st == LoadStatus::kBadSections)
            << load_status_name(st);
        if (st == LoadStatus::kBadContent) ++content_rejects;
        if (st == LoadStatus::kOk) {  // then it must be safe to walk entirely
            TableView view;
            ErrorText text;
            ASSERT_EQ(view.attach(junk.data(), junk.size(), "junk", 0, text, HashCheck::kSkip), LoadStatus::kOk);
            double sum = 0.0;
            for (std::int32_t o = 0; o < view.dome().outer.cell_count; ++o) {
                for (std::int32_t in = 0; in < view.dome().inner.cell_count; ++in) {
                    const std::uint32_t e = view.tunnel_entry(o, in);
                    if (!table::is_trajectory(e)) continue;
                    const table::TrajectoryRecord* r = view.trajectory(e);
                    ASSERT_NE(r, nullptr);
                    const table::ControlPoint* cp = view.control_points(*r);
                    ASSERT_NE(cp, nullptr);
                    for (int k = 0; k < r->control_point_count; ++k) sum += cp[k].q[5];
                }
            }
            EXPECT_TRUE(std::isfinite(sum));
        }
    }
    EXPECT_GT(content_rejects, 100);
}

TEST(TableLoader, SemanticChecks) {
    const TableContent c = make_content(10);
    const Bytes valid = encode(c);
    const table::TableHeader h = header_of(valid);
    auto at = [&](Bytes& b, table::Section s) { return b.data() + h.sections[static_cast<int>(s)].offset; };
    auto expect_content_error = [&](Bytes b, const char* what, const char* needle) {
        refresh_crcs(b);
        ErrorText text;
        EXPECT_EQ(check(b, 0, HashCheck::kSkip, ShardPolicy::kAllowShard, &text), LoadStatus::kBadContent) << what;
        EXPECT_NE(std::string(text.c_str()).find(needle), std::string::npos) << what << ": " << text.c_str();
    };
    auto entry = [&](Bytes& b, std::size_t t) {
        return reinterpret_cast<std::uint32_t*>(at(b, table::Section::kTunnels)) + t;
    };
    auto traj = [&](Bytes& b, std::size_t i) {
        return reinterpret_cast<table::TrajectoryRecord*>(at(b, table::Section::kTrajectories)) + i;
    };
    auto dome = [&](Bytes& b) { return reinterpret_cast<table::DomeSection*>(at(b, table::Section::kDome)); };
    {
        Bytes b = valid;
        *entry(b, 0) = h.sections[2].count;  // one past the last trajectory
        expect_content_error(b, "id out of range", "names trajectory");
    }
    {
        Bytes b = valid;
        *entry(b, 0) = table::kNoTrajectory | 9u;
        expect_content_error(b, "unknown reason", "unknown entry");
        *entry(b, 0) = table::kNoTrajectory;
        expect_content_error(b, "reason 0", "unknown entry");
        *entry(b, 0) = table::unreachable_entry(Unreachable::kOtherShard);
        expect_content_error(b, "other-shard in a complete table", "other-shard");
    }
    {
        Bytes b = valid;
        traj(b, 0)->degree = 0;
        expect_content_error(b, "degree 0", "degree");
        traj(b, 0)->degree = 8;
        expect_content_error(b, "degree 8", "degree");
    }
    {
        Bytes b = valid;
        traj(b, 0)->control_point_count = static_cast<std::uint16_t>(traj(b, 0)->degree);
        expect_content_error(b, "too few points", "control points");
        traj(b, 0)->control_point_count = 65;
        expect_content_error(b, "too many points", "control points");
    }
    {
        Bytes b = valid;
        traj(b, h.sections[2].count - 1)->first_control_point = h.sections[3].count - 1;
        expect_content_error(b, "range outside", "outside");
    }
    {
        Bytes b = valid;
        traj(b, 1)->duration = -1.0;
        expect_content_error(b, "negative duration", "duration");
        traj(b, 1)->duration = std::numeric_limits<double>::infinity();
        expect_content_error(b, "infinite duration", "duration");
    }
    {
        // eq. (1) takes block_time as the execution time: a shield "in place" after the move
        // ended is a table defect, not a slow trajectory.
        Bytes b = valid;
        traj(b, 1)->block_time = std::nextafter(traj(b, 1)->duration, 1e9);
        expect_content_error(b, "block time after the end", "block time <= duration");
        traj(b, 1)->block_time = -1e-12;
        expect_content_error(b, "negative block time", "block time");
    }
    {
        Bytes b = valid;
        reinterpret_cast<table::ControlPoint*>(at(b, table::Section::kControlPoints))[3].q[1] = std::nan("");
        expect_content_error(b, "NaN control point", "control point 3");
    }
    {
        Bytes b = valid;
        dome(b)->inner.faces |= 0x40;
        expect_content_error(b, "face bit 6", "face bits");
    }
    {
        Bytes b = valid;
        dome(b)->outer.first_cell[3] += 1;
        expect_content_error(b, "first_cell", "first_cell");
    }
    {
        Bytes b = valid;
        dome(b)->inner.nu[1] = 2;  // face 1 is not cut
        expect_content_error(b, "uncut face with cells", "not cut");
    }
    {
        Bytes b = valid;
        b[sizeof(table::TableHeader) + 3] = 1;  // padding between header and dome section
        expect_content_error(b, "padding", "padding");
    }
    {
        Bytes b = valid;
        table::TableHeader hh = header_of(b);
        hh.shard_index = 2;
        hh.shard_count = 2;
        std::memcpy(b.data(), &hh, sizeof hh);
        expect_content_error(b, "shard index", "shard");
    }
    {
        // The grid sizes drive the tunnel count check: kBadSections.
        Bytes b = valid;
        dome(b)->inner.cell_count += 1;
        refresh_crcs(b);
        EXPECT_EQ(check(b), LoadStatus::kBadSections);
    }
}

// ---------------------------------------------------------------------------- A/B slots

TEST(TableSlots, FallbackAndRefusal) {
    TempDir dir;
    const TableContent v1 = make_content(11);
    TableContent v2 = make_content(12);
    v2.cell_hash = v1.cell_hash;
    const Bytes b1 = encode(v1);
    const Bytes b2 = encode(v2);
    write_bytes(dir / "slot-a.parry", b1);
    write_bytes(dir / "slot-b.parry", b2);
    write_bytes(dir / "active", Bytes{'a', '\n'});
    const std::uint64_t hash = v1.cell_hash;
    TableView view;
    ErrorText text;
    char used = '?';
    ASSERT_EQ(open_active_slot(dir.path.c_str(), hash, view, text, &used), LoadStatus::kOk) << text.c_str();
    EXPECT_EQ(used, 'a');
    EXPECT_TRUE(text.empty()) << text.c_str();
    EXPECT_EQ(view.size(), b1.size());

    write_bytes(dir / "active", Bytes{'b', '\n'});
    ASSERT_EQ(open_active_slot(dir.path.c_str(), hash, view, text, &used), LoadStatus::kOk);
    EXPECT_EQ(used, 'b');

    // Corrupt the active slot: loads the other and says why.
    Bytes bad = b2;
    bad[bad.size() / 2] ^= 0x10;
    write_bytes(dir / "slot-b.parry", bad);
    ASSERT_EQ(open_active_slot(dir.path.c_str(), hash, view, text, &used), LoadStatus::kOk);
    EXPECT_EQ(used, 'a');
    std::string note = text.c_str();
    EXPECT_NE(note.find("fell back"), std::string::npos) << note;
    EXPECT_NE(note.find("slot-b.parry"), std::string::npos) << note;
    EXPECT_NE(note.find("payload CRC"), std::string::npos) << note;
    EXPECT_EQ(std::memcmp(view.data(), b1.data(), b1.size()), 0);

    // Wrong cell for both slots: refused.
    write_bytes(dir / "slot-b.parry", b2);
    ASSERT_EQ(open_active_slot(dir.path.c_str(), hash + 1, view, text, &used), LoadStatus::kCellMismatch);
    EXPECT_EQ(used, '\0');
    note = text.c_str();
    EXPECT_NE(note.find("both slots failed"), std::string::npos) << note;

    // Garbage / missing active.
    write_bytes(dir / "active", Bytes{'x', 'y', 'z'});
    ASSERT_EQ(open_active_slot(dir.path.c_str(), hash, view, text, &used), LoadStatus::kOk);
    EXPECT_EQ(used, 'a');
    EXPECT_NE(std::string(text.c_str()).find("garbage"), std::string::npos) << text.c_str();
    fs::remove(dir / "active");
    fs::remove(dir / "slot-a.parry");
    ASSERT_EQ(open_active_slot(dir.path.c_str(), hash, view, text, &used), LoadStatus::kOk);
    EXPECT_EQ(used, 'b');
    EXPECT_NE(std::string(text.c_str()).find("fell back"), std::string::npos) << text.c_str();

    // Both bad: refuse, naming both files and both checks; the view keeps what it had.
    write_bytes(dir / "active", Bytes{'a', '\n'});
    write_bytes(dir / "slot-a.parry", Bytes(b1.begin(), b1.begin() + 100));
    write_bytes(dir / "slot-b.parry", bad);
    const std::size_t had = view.size();
    EXPECT_EQ(open_active_slot(dir.path.c_str(), hash, view, text, &used), LoadStatus::kTooSmall);
    EXPECT_EQ(used, '\0');
    note = text.c_str();
    EXPECT_NE(note.find("slot-a.parry: too small"), std::string::npos) << note;
    EXPECT_NE(note.find("slot-b.parry: bad payload CRC"), std::string::npos) << note;
    EXPECT_TRUE(view.is_open());
    EXPECT_EQ(view.size(), had);
}

// ---------------------------------------------------------------------------- parry-flash

std::string flash_binary() {
    std::error_code ec;
    const fs::path self = fs::read_symlink("/proc/self/exe", ec);
    return (self.parent_path().parent_path() / "parry-flash").string();
}

struct RunResult {
    int status = -1;  // raw wait status
    std::string out;
    std::string err;
    [[nodiscard]] bool exited_ok() const { return WIFEXITED(status) && WEXITSTATUS(status) == 0; }
    [[nodiscard]] bool killed() const { return WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL; }
};

RunResult run(const std::vector<std::string>& args, const std::vector<std::string>& env_extra, const TempDir& tmp) {
    const std::string out_path = tmp / "stdout.txt";
    const std::string err_path = tmp / "stderr.txt";
    std::vector<std::string> env;
    for (char** e = environ; *e != nullptr; ++e) {
        const std::string kv = *e;
        bool overridden = false;
        for (const std::string& x : env_extra) overridden |= kv.substr(0, kv.find('=')) == x.substr(0, x.find('='));
        if (!overridden) env.push_back(kv);
    }
    env.insert(env.end(), env_extra.begin(), env_extra.end());
    std::vector<char*> argv;
    std::vector<char*> envp;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    for (const auto& e : env) envp.push_back(const_cast<char*>(e.c_str()));
    argv.push_back(nullptr);
    envp.push_back(nullptr);
    std::fflush(nullptr);
    const pid_t pid = ::fork();
    if (pid == 0) {
        const int o = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        const int e = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        ::dup2(o, 1);
        ::dup2(e, 2);
        ::execve(argv[0], argv.data(), envp.data());
        ::_exit(127);
    }
    RunResult r;
    ::waitpid(pid, &r.status, 0);
    const Bytes o = read_bytes(out_path);
    const Bytes e = read_bytes(err_path);
    r.out.assign(o.begin(), o.end());
    r.err.assign(e.begin(), e.end());
    return r;
}

class Flash : public ::testing::Test {
protected:
    void SetUp() override {
        binary_ = flash_binary();
        ASSERT_TRUE(fs::exists(binary_)) << binary_ << " missing: build parry-flash first (make)";
        v1_ = make_content(21);
        v2_ = make_content(22);
        v2_.cell_hash = v1_.cell_hash;
        std::string error;
        ASSERT_TRUE(write_table(v1_, tmp_ / "v1.parry", error)) << error;
        ASSERT_TRUE(write_table(v2_, tmp_ / "v2.parry", error)) << error;
        b1_ = read_bytes(tmp_ / "v1.parry");
        b2_ = read_bytes(tmp_ / "v2.parry");
    }
    RunResult flash(const std::string& file, const std::string& to, std::vector<std::string> env = {},
                    std::vector<std::string> extra = {}) {
        std::vector<std::string> args = {binary_, file, "--to", to};
        args.insert(args.end(), extra.begin(), extra.end());
        return run(args, env, tmp_);
    }
    // Which table the controller would boot from `dir`, as bytes (empty if none).
    Bytes booted(const std::string& dir, char* slot = nullptr) {
        TableView view;
        ErrorText text;
        char used = '\0';
        if (open_active_slot(dir.c_str(), v1_.cell_hash, view, text, &used) != LoadStatus::kOk) return {};
        if (slot != nullptr) *slot = used;
        return Bytes(view.data(), view.data() + view.size());
    }
    std::string binary_;
    TempDir tmp_;
    TableContent v1_, v2_;
    Bytes b1_, b2_;
};

TEST_F(Flash, InstallsIntoInactiveSlotAndKeepsFallback) {
    const std::string dir = tmp_ / "ctrl/slots";  // created, parents too
    RunResult r = flash(tmp_ / "v1.parry", dir);
    ASSERT_TRUE(r.exited_ok()) << r.out << r.err;
    EXPECT_NE(r.out.find("validated"), std::string::npos) << r.out;
    char slot = '?';
    EXPECT_EQ(booted(dir, &slot), b1_);
    EXPECT_EQ(slot, 'a');

    r = flash(tmp_ / "v2.parry", dir, {}, {"--cell-hash", "0x" + [&] {
                                               char hex[20];
                                               std::snprintf(hex, sizeof hex, "%llx",
                                                             static_cast<unsigned long long>(v1_.cell_hash));
                                               return std::string(hex);
                                           }()});
    ASSERT_TRUE(r.exited_ok()) << r.out << r.err;
    EXPECT_NE(r.out.find("kept in slot a"), std::string::npos) << r.out;
    EXPECT_EQ(booted(dir, &slot), b2_);
    EXPECT_EQ(slot, 'b');
    EXPECT_EQ(read_bytes(dir + "/slot-a.parry"), b1_);
    EXPECT_FALSE(fs::exists(dir + "/slot-b.parry.tmp"));
    EXPECT_FALSE(fs::exists(dir + "/active.tmp"));

    r = flash(tmp_ / "v1.parry", dir);  // back to a
    ASSERT_TRUE(r.exited_ok()) << r.out << r.err;
    EXPECT_EQ(booted(dir, &slot), b1_);
    EXPECT_EQ(slot, 'a');
    EXPECT_EQ(read_bytes(dir + "/slot-b.parry"), b2_);
}

TEST_F(Flash, RefusesBadInputAndLosesNothing) {
    const std::string dir = tmp_ / "slots";
    ASSERT_TRUE(flash(tmp_ / "v1.parry", dir).exited_ok());
    ASSERT_TRUE(flash(tmp_ / "v2.parry", dir).exited_ok());
    const Bytes a = read_bytes(dir + "/slot-a.parry");
    const Bytes b = read_bytes(dir + "/slot-b.parry");
    const Bytes act = read_bytes(dir + "/active");

    Bytes corrupt = b1_;
    corrupt[corrupt.size() - 70] ^= 4;
    write_bytes(tmp_ / "corrupt.parry", corrupt);
    RunResult r = flash(tmp_ / "corrupt.parry", dir);
    EXPECT_FALSE(r.exited_ok());
    EXPECT_NE(r.err.find("corrupt.parry: bad payload CRC"), std::string::npos) << r.err;

    r = flash(tmp_ / "v1.parry", dir, {}, {"--cell-hash", "deadbeef"});
    EXPECT_FALSE(r.exited_ok());
    EXPECT_NE(r.err.find("cell mismatch"), std::string::npos) << r.err;

    TableContent shard;
    std::string error;
    ASSERT_TRUE(extract_shard(v1_, 0, 2, shard, error));
    ASSERT_TRUE(write_table(shard, tmp_ / "shard.parry", error));
    r = flash(tmp_ / "shard.parry", dir);
    EXPECT_FALSE(r.exited_ok());
    EXPECT_NE(r.err.find("not a complete table"), std::string::npos) << r.err;

    r = flash(tmp_ / "nope.parry", dir);
    EXPECT_FALSE(r.exited_ok());
    EXPECT_NE(r.err.find("nope.parry: open failed"), std::string::npos) << r.err;

    r = flash(tmp_ / "v1.parry", dir, {"PARRY_FLASH_CRASH_AFTER=bogus"});
    EXPECT_EQ(WEXITSTATUS(r.status), 2);

    EXPECT_EQ(read_bytes(dir + "/slot-a.parry"), a);
    EXPECT_EQ(read_bytes(dir + "/slot-b.parry"), b);
    EXPECT_EQ(read_bytes(dir + "/active"), act);
}

TEST_F(Flash, CrashAtEveryStepLeavesOldOrNewTable) {
    for (int step = 1; step <= kFlashStepCount; ++step) {
        const std::string name = flash_step_name(static_cast<FlashStep>(step));
        SCOPED_TRACE(name);
        const std::string dir = tmp_ / ("crash-" + std::to_string(step));
        ASSERT_TRUE(flash(tmp_ / "v1.parry", dir).exited_ok());  // slot a: v1, active a
        // By number for odd steps, by name for even ones: both spellings work.
        const std::string value = step % 2 == 1 ? std::to_string(step) : name;
        const RunResult r = flash(tmp_ / "v2.parry", dir, {"PARRY_FLASH_CRASH_AFTER=" + value});
        ASSERT_TRUE(r.killed()) << "status " << r.status << "\n" << r.out << r.err;
        char slot = '?';
        const Bytes now = booted(dir, &slot);
        ASSERT_FALSE(now.empty()) << "no bootable table after a crash at " << name;
        ASSERT_TRUE(now == b1_ || now == b2_);
        if (step >= static_cast<int>(FlashStep::kAfterActiveRename)) {
            EXPECT_EQ(now, b2_) << "active was flipped";
            EXPECT_EQ(slot, 'b');
        } else {
            EXPECT_EQ(now, b1_) << "active not flipped yet";
            EXPECT_EQ(slot, 'a');
        }
        // A clean re-run after the crash completes the install.
        const RunResult again = flash(tmp_ / "v2.parry", dir);
        ASSERT_TRUE(again.exited_ok()) << again.out << again.err;
        const Bytes after = booted(dir, &slot);
        EXPECT_EQ(after, b2_);
        // The old table survives as fallback unless the crash had already completed the install
        // (then the re-run flashed v2 over v1's slot, and both slots hold v2).
        const Bytes other = read_bytes(dir + "/slot-" + std::string(1, other_slot(slot)) + ".parry");
        if (step >= static_cast<int>(FlashStep::kAfterActiveRename)) {
            EXPECT_EQ(other, b2_);
        } else {
            EXPECT_EQ(other, b1_);
        }
    }
}

TEST_F(Flash, RemoteInstallThroughFakeSshAndScp) {
    // Stand-ins that run "remote" commands locally, so the ssh/scp path gets exercised.
    const std::string bin = tmp_ / "fakebin";
    fs::create_directories(bin);
    const std::string ssh = bin + "/ssh";
    const std::string scp = bin + "/scp";
    {
        std::ofstream f(ssh);
        f << "#!/bin/sh\n"
             "while [ $# -gt 0 ]; do case \"$1\" in -o) shift 2 ;; -*) shift ;; *) break ;; esac; done\n"
             "[ \"$1\" = fakehost ] || { echo \"fake ssh: unknown host $1\" >&2; exit 255; }\n"
             "shift\n"
             "exec sh -c \"$*\"\n";
    }
    {
        std::ofstream f(scp);
        f << "#!/bin/sh\n"
             "while [ $# -gt 0 ]; do case \"$1\" in -*) shift ;; *) break ;; esac; done\n"
             "exec cp \"$1\" \"${2#fakehost:}\"\n";
    }
    fs::permissions(ssh, fs::perms::owner_all);
    fs::permissions(scp, fs::perms::owner_all);
    const std::string path = "PATH=" + bin + ":" + std::getenv("PATH");
    const std::string dir = tmp_ / "remote/slots";

    RunResult r = flash(tmp_ / "v1.parry", "fakehost:" + dir, {path});
    ASSERT_TRUE(r.exited_ok()) << r.out << r.err;
    char slot = '?';
    EXPECT_EQ(booted(dir, &slot), b1_);
    EXPECT_EQ(slot, 'a');
    r = flash(tmp_ / "v2.parry", "fakehost:" + dir, {path});
    ASSERT_TRUE(r.exited_ok()) << r.out << r.err;
    EXPECT_EQ(booted(dir, &slot), b2_);
    EXPECT_EQ(slot, 'b');
    EXPECT_EQ(read_bytes(dir + "/slot-a.parry"), b1_);
    for (const auto& entry : fs::directory_iterator(dir)) {
        const std::string n = entry.path().filename().string();
        EXPECT_TRUE(n == "slot-a.parry" || n == "slot-b.parry" || n == "active") << "left behind: " << n;
    }
    r = flash(tmp_ / "v2.parry", "otherhost:" + dir, {path});
    EXPECT_FALSE(r.exited_ok());
    r = flash(tmp_ / "v2.parry", "fakehost:" + dir + ";rm", {path});
    EXPECT_FALSE(r.exited_ok());
    EXPECT_NE(r.err.find("may only use"), std::string::npos) << r.err;
}

}  // namespace
