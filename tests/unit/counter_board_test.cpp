// The modules' published counters (src/daemon/counter_board.hpp), the status answer's collection
// of them (src/daemon/status_sources.hpp) and parryctl's name tables (tools/ctl/counter_names.hpp).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <cstring>
#include <set>
#include <string>
#include <thread>

#include "ctl/counter_names.hpp"
#include "daemon/counter_board.hpp"
#include "daemon/status_sources.hpp"
#include "parry/ctl_protocol.hpp"

namespace parry::daemon {
namespace {

TEST(CounterBoard, ReadsBackWhatWasPublished) {
    CounterBoard<ctl::EgmCounters> board;
    const ctl::EgmCounters zero = board.read();
    const ctl::EgmCounters fresh{};
    EXPECT_EQ(std::memcmp(&zero, &fresh, sizeof zero), 0);
    ctl::EgmCounters c;
    c.received = 7;
    c.replied = 6;
    c.dropped_foreign = 1ull << 40;
    c.receive_errors = ~0ull;
    board.publish(c);
    const ctl::EgmCounters back = board.read();
    EXPECT_EQ(std::memcmp(&back, &c, sizeof c), 0);
}

// One writer publishes counters that all equal k for k = 1, 2, ...; a reader must see each
// counter whole (one of the published values, never torn) and never going back.
TEST(CounterBoard, AConcurrentReaderSeesEveryCounterWholeAndNeverGoingBack) {
    CounterBoard<ctl::PerceptionCounters> board;
    constexpr std::uint64_t kPublications = 200000;
    constexpr std::size_t kWords = sizeof(ctl::PerceptionCounters) / sizeof(std::uint64_t);
    std::atomic<bool> done{false};
    std::thread writer([&] {
        ctl::PerceptionCounters c;
        for (std::uint64_t k = 1; k <= kPublications; ++k) {
            // k in both halves of the word, so a torn word cannot look like a published one.
            std::uint64_t words[kWords];
            for (std::uint64_t& w : words) w = k << 32 | k;
            std::memcpy(&c, words, sizeof c);
            board.publish(c);
        }
        done.store(true);
    });
    std::uint64_t last[kWords] = {};
    std::uint64_t reads = 0;
    bool whole = true, monotonic = true;
    while (!done.load() || reads == 0) {
        const ctl::PerceptionCounters c = board.read();
        std::uint64_t words[kWords];
        std::memcpy(words, &c, sizeof c);
        for (std::size_t i = 0; i < kWords; ++i) {
            whole = whole && words[i] >> 32 == (words[i] & 0xFFFFFFFFu) && (words[i] >> 32) <= kPublications;
            monotonic = monotonic && words[i] >= last[i];
            last[i] = words[i];
        }
        ++reads;
    }
    writer.join();
    EXPECT_TRUE(whole);
    EXPECT_TRUE(monotonic);
    const ctl::PerceptionCounters final_read = board.read();
    EXPECT_EQ(final_read.commits_would_miss, kPublications << 32 | kPublications);
}

TEST(StatusSources, CollectsTheRegisteredModulesAndZeroForTheOthers) {
    CounterBoard<ctl::ControlCounters> control;
    CounterBoard<ctl::AimCounters> aims;
    ctl::ControlCounters cc;
    cc.cycles = 250;
    cc.intercepts_committed = 3;
    control.publish(cc);
    ctl::AimCounters ac;
    ac.reaim = 9;
    aims.publish(ac);
    TimingStat first("first"), second("second");
    first.record(1000);
    second.record(2000);
    second.record(4000);

    StatusSources sources;
    sources.control = &control;
    sources.aims = &aims;
    ASSERT_TRUE(sources.add_timing(first));
    ASSERT_TRUE(sources.add_timing(second));
    ctl::Response r;
    r.egm.received = 5;  // stale: collect() overwrites every module's block
    r.uptime_s = 1.5;    // not collect()'s
    sources.collect(r);
    EXPECT_EQ(r.control.cycles, 250u);
    EXPECT_EQ(r.control.intercepts_committed, 3u);
    EXPECT_EQ(r.aims.reaim, 9u);
    EXPECT_EQ(r.egm.received, 0u);
    EXPECT_EQ(r.perception.camera_frames, 0u);
    EXPECT_EQ(r.uptime_s, 1.5);
    ASSERT_EQ(r.timing_count, 2);
    EXPECT_STREQ(r.timings[0].name, "first");
    EXPECT_EQ(r.timings[0].count, 1u);
    EXPECT_STREQ(r.timings[1].name, "second");
    EXPECT_EQ(r.timings[1].count, 2u);
}

TEST(StatusSources, RefusesTimingsBeyondTheResponsesCapacity) {
    TimingStat t("t");
    StatusSources sources;
    for (int i = 0; i < ctl::kMaxTimings; ++i) ASSERT_TRUE(sources.add_timing(t));
    EXPECT_FALSE(sources.add_timing(t));
    ctl::Response r;
    sources.collect(r);
    EXPECT_EQ(r.timing_count, ctl::kMaxTimings);
}

// The tables are as long as their structs (a static_assert); here: no field named twice, so no
// field is left out, and no name used twice across the modules.
template <typename Counters, std::size_t N>
void expect_distinct_fields(const ctl::CounterName<Counters> (&names)[N], std::set<std::string>& all_names) {
    std::set<std::size_t> offsets;
    Counters probe;
    const auto* base = reinterpret_cast<const unsigned char*>(&probe);
    for (const ctl::CounterName<Counters>& n : names) {
        const auto* field = reinterpret_cast<const unsigned char*>(&(probe.*n.field));
        EXPECT_TRUE(offsets.insert(static_cast<std::size_t>(field - base)).second) << n.name << " names a field twice";
        EXPECT_TRUE(all_names.insert(n.name).second) << n.name << " is used twice";
    }
    EXPECT_EQ(offsets.size() * sizeof(std::uint64_t), sizeof(Counters));
}

TEST(CounterNames, EachTableNamesEveryFieldOfItsModuleOnce) {
    std::set<std::string> all;
    expect_distinct_fields(ctl::kControlCounterNames, all);
    expect_distinct_fields(ctl::kEgmCounterNames, all);
    expect_distinct_fields(ctl::kCanCounterNames, all);
    expect_distinct_fields(ctl::kPerceptionCounterNames, all);
    expect_distinct_fields(ctl::kAimCounterNames, all);
    expect_distinct_fields(ctl::kRecorderCounterNames, all);
    expect_distinct_fields(ctl::kRecordIntakeCounterNames, all);
}

}  // namespace
}  // namespace parry::daemon
