// The SPSC ring: single-thread semantics against a std::deque oracle, then a 2-thread seeded stress
// test checking FIFO order, no loss and no duplication.
#include <gtest/gtest.h>

#include <cstdint>
#include <deque>
#include <random>
#include <thread>
#include <vector>

#include "parry/spsc_ring.hpp"

namespace {

TEST(SpscRing, SingleThreadMatchesDequeOracle) {
    parry::SpscRing<std::uint32_t, 8> ring;
    std::deque<std::uint32_t> oracle;
    std::mt19937 rng(11);
    std::uint32_t next = 0;
    for (int i = 0; i < 200000; ++i) {
        if (rng() % 2 == 0) {
            const bool pushed = ring.try_push(next);
            EXPECT_EQ(pushed, oracle.size() < 8);
            if (pushed) oracle.push_back(next);
            ++next;
        } else {
            std::uint32_t out = 0xdeadbeef;
            const bool popped = ring.try_pop(out);
            ASSERT_EQ(popped, !oracle.empty());
            if (popped) {
                ASSERT_EQ(out, oracle.front());
                oracle.pop_front();
            } else {
                EXPECT_EQ(out, 0xdeadbeefu);
            }
        }
        ASSERT_EQ(ring.size_approx(), oracle.size());
    }
}

TEST(SpscRing, FullAndEmptyEdges) {
    parry::SpscRing<int, 4> ring;
    int v = 0;
    EXPECT_FALSE(ring.try_pop(v));
    for (int i = 0; i < 4; ++i) EXPECT_TRUE(ring.try_push(i));
    EXPECT_FALSE(ring.try_push(99));
    for (int i = 0; i < 4; ++i) {
        ASSERT_TRUE(ring.try_pop(v));
        EXPECT_EQ(v, i);
    }
    EXPECT_FALSE(ring.try_pop(v));
    EXPECT_EQ(ring.capacity(), 4u);
}

struct Item {
    std::uint64_t seq = 0;
    std::uint64_t check = 0;  // derived from seq: a torn copy shows up
};

void stress(unsigned seed, std::uint64_t total) {
    parry::SpscRing<Item, 16> ring;
    std::vector<std::uint64_t> received;
    received.reserve(total);
    std::uint64_t torn = 0;
    std::thread consumer([&] {
        std::mt19937 rng(seed * 2 + 1);
        Item item;
        while (received.size() < total) {
            if (ring.try_pop(item)) {
                if (item.check != item.seq * 0x9E3779B97F4A7C15ull) ++torn;
                received.push_back(item.seq);
            } else if (rng() % 4 == 0) {
                std::this_thread::yield();
            }
            if (rng() % 64 == 0) std::this_thread::yield();
        }
    });
    std::mt19937 rng(seed);
    std::uint64_t failed_pushes = 0;
    for (std::uint64_t seq = 0; seq < total;) {
        if (ring.try_push(Item{seq, seq * 0x9E3779B97F4A7C15ull})) {
            ++seq;
        } else {
            ++failed_pushes;
            std::this_thread::yield();
        }
        if (rng() % 64 == 0) std::this_thread::yield();
    }
    consumer.join();
    EXPECT_EQ(torn, 0u);
    ASSERT_EQ(received.size(), total);
    for (std::uint64_t i = 0; i < total; ++i) ASSERT_EQ(received[i], i) << "seed " << seed;  // FIFO, no loss/dup
    Item extra;
    EXPECT_FALSE(ring.try_pop(extra));
    (void)failed_pushes;
}

TEST(SpscRing, TwoThreadSeededStressKeepsFifoWithoutLossOrDuplication) {
    for (unsigned seed = 1; seed <= 6; ++seed) stress(seed, 300000);
}

}  // namespace
