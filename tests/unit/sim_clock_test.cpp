// The shared-memory sim clock page (include/parry/sim_clock.hpp): names, open errors, and the
// seqlock under a concurrent writer (every snapshot consistent, time never going backwards).
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <string>
#include <thread>

#include "parry/sim_clock.hpp"

namespace {

using parry::SimClockReader;
using parry::SimClockReading;
using parry::SimClockStatus;
using parry::SimClockWriter;

std::string unique_name(const char* what) {
    return "/parry-test-" + std::string(what) + "-" + std::to_string(::getpid());
}

TEST(SimClock, PublishedTimeIsReadBack) {
    const std::string name = unique_name("basic");
    SimClockWriter writer;
    ASSERT_EQ(writer.create(name.c_str()), SimClockStatus::kOk);
    SimClockReader reader;
    ASSERT_EQ(reader.open(name.c_str()), SimClockStatus::kOk);
    SimClockReading r;
    ASSERT_EQ(reader.read(r), SimClockStatus::kOk);
    EXPECT_EQ(r.time, 0.0);
    EXPECT_FALSE(r.running);
    writer.publish(12.345, true, 3086);
    ASSERT_EQ(reader.read(r), SimClockStatus::kOk);
    EXPECT_EQ(r.time, 12.345);
    EXPECT_TRUE(r.running);
    EXPECT_EQ(r.cycle, 3086u);
    writer.close(true);
    SimClockReader late;
    EXPECT_EQ(late.open(name.c_str()), SimClockStatus::kOpenFailed);  // unlinked
}

TEST(SimClock, BadNamesAndForeignObjectsAreRefused) {
    SimClockWriter writer;
    EXPECT_EQ(writer.create("no-slash"), SimClockStatus::kBadName);
    EXPECT_EQ(writer.create("/a/b"), SimClockStatus::kBadName);
    EXPECT_EQ(writer.create("/"), SimClockStatus::kBadName);
    EXPECT_EQ(writer.create(nullptr), SimClockStatus::kBadName);
    SimClockReader reader;
    EXPECT_EQ(reader.open(unique_name("absent").c_str()), SimClockStatus::kOpenFailed);
    // An object of the right size that is not a clock (all zero), and one too small.
    const std::string zero = unique_name("zero");
    int fd = ::shm_open(zero.c_str(), O_RDWR | O_CREAT, 0600);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::ftruncate(fd, sizeof(parry::SimClockPage)), 0);
    ::close(fd);
    EXPECT_EQ(reader.open(zero.c_str()), SimClockStatus::kNotAClock);
    fd = ::shm_open(zero.c_str(), O_RDWR, 0600);
    ASSERT_EQ(::ftruncate(fd, 4), 0);
    ::close(fd);
    EXPECT_EQ(reader.open(zero.c_str()), SimClockStatus::kTooSmall);
    ::shm_unlink(zero.c_str());
}

// The writer publishes (time = cycle * 4 ms, running, cycle) in bursts; a reader in
// another thread must only ever see matching triples, in non-decreasing order.
TEST(SimClock, ConcurrentReadsAreNeverTorn) {
    const std::string name = unique_name("race");
    SimClockWriter writer;
    ASSERT_EQ(writer.create(name.c_str()), SimClockStatus::kOk);
    std::atomic<bool> stop{false};
    std::thread producer([&] {
        for (std::uint64_t cycle = 1; !stop.load(std::memory_order_relaxed); ++cycle) {
            writer.publish(static_cast<double>(cycle) * 0.004, cycle % 2 == 0, cycle);
            // Far faster than the simulator's 4 ms, slow enough that readers get through.
            if (cycle % 16 == 0) std::this_thread::sleep_for(std::chrono::microseconds(20));
        }
    });
    SimClockReader reader;
    ASSERT_EQ(reader.open(name.c_str()), SimClockStatus::kOk);
    std::uint64_t last = 0, torn = 0, backwards = 0, distinct = 0;
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(1);
    while (distinct < 5000 && std::chrono::steady_clock::now() < until) {
        SimClockReading r;
        if (reader.read(r) != SimClockStatus::kOk) continue;
        if (r.cycle == 0) continue;
        if (r.time != static_cast<double>(r.cycle) * 0.004 || r.running != (r.cycle % 2 == 0)) ++torn;
        if (r.cycle < last) ++backwards;
        if (r.cycle != last) ++distinct;
        last = r.cycle;
    }
    stop = true;
    producer.join();
    writer.close(true);
    EXPECT_EQ(torn, 0u);
    EXPECT_EQ(backwards, 0u);
    EXPECT_GT(distinct, 1000u);  // the reader really raced the writer
}

}  // namespace
