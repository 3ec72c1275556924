// The live tracks parryctl shows: what the perception thread publishes is what a reader copies,
// and a reader racing the writer only ever copies one whole publication (every field of every
// slot from the same one), never a mix.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <thread>

#include "daemon/shared.hpp"

namespace {

using parry::daemon::LiveTrack;
using parry::daemon::LiveTracks;

// Publication n: n % (capacity + 1) tracks, every field a function of n and the slot.
int fill(std::uint32_t n, LiveTrack* tracks) {
    const int count = static_cast<int>(n % (LiveTracks::kCapacity + 1));
    for (int i = 0; i < count; ++i) {
        tracks[i].id = n * 8 + static_cast<std::uint32_t>(i);
        tracks[i].confirmed = (n + i) % 2 == 0;
        tracks[i].aimed = i == static_cast<int>(n % 3);
        tracks[i].frames = static_cast<std::int32_t>(n % 1000) + i;
        tracks[i].reaches_inner = (n % 7 == 0) ? std::nan("") : static_cast<double>(n) + 0.25 * i;
    }
    return count;
}

void expect_publication(const LiveTrack* got, int count) {
    if (count == 0) return;
    const std::uint32_t n = got[0].id / 8;
    LiveTrack want[LiveTracks::kCapacity];
    ASSERT_EQ(fill(n, want), count) << "publication " << n;
    for (int i = 0; i < count; ++i) {
        ASSERT_EQ(got[i].id, want[i].id);
        ASSERT_EQ(got[i].confirmed, want[i].confirmed);
        ASSERT_EQ(got[i].aimed, want[i].aimed);
        ASSERT_EQ(got[i].frames, want[i].frames);
        if (std::isnan(want[i].reaches_inner)) {
            ASSERT_TRUE(std::isnan(got[i].reaches_inner));
        } else {
            ASSERT_EQ(got[i].reaches_inner, want[i].reaches_inner);
        }
    }
}

TEST(LiveTracks, AReaderCopiesWhatWasPublished) {
    LiveTracks live;
    LiveTrack tracks[LiveTracks::kCapacity];
    int count = -1;
    ASSERT_TRUE(live.read(tracks, count));
    EXPECT_EQ(count, 0);
    for (std::uint32_t n = 1; n < 50; ++n) {
        LiveTrack published[LiveTracks::kCapacity];
        const int k = fill(n, published);
        live.publish(published, k);
        ASSERT_TRUE(live.read(tracks, count));
        ASSERT_EQ(count, k);
        expect_publication(tracks, count);
    }
}

TEST(LiveTracks, AReaderRacingTheWriterNeverCopiesAMix) {
    LiveTracks live;
    std::atomic<bool> done{false};
    std::thread writer([&] {
        LiveTrack published[LiveTracks::kCapacity];
        for (std::uint32_t n = 1; n < 4000000; ++n) live.publish(published, fill(n, published));
        done.store(true);
    });
    int reads = 0, whole = 0;
    while (!done.load()) {
        LiveTrack tracks[LiveTracks::kCapacity];
        int count = 0;
        ++reads;
        if (!live.read(tracks, count)) continue;  // the writer kept writing: nothing copied
        ++whole;
        expect_publication(tracks, count);
    }
    writer.join();
    EXPECT_GT(whole, 0) << reads << " reads";
}

}  // namespace
