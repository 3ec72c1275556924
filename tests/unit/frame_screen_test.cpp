// FrameScreen (src/camera/frame_screen.hpp): the verdict on each frame of a camera stream with
// drops, frozen images and timestamps stepped back and forward, and a seeded stress run whose
// faults are checked against the properties the fit relies on.
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

#include "camera/frame_screen.hpp"

namespace {

using parry::camera::FrameCheck;
using parry::camera::FrameScreen;
using parry::camera::FrameVerdict;

constexpr double kPeriod = 0.01;

struct Stream {
    FrameScreen screen;
    explicit Stream(bool own_clock = false) { screen.configure(kPeriod, own_clock); }
    // Frame `seq` at `time` with image `image` (a distinct number per distinct image).
    FrameCheck frame(std::uint64_t seq, double time, std::uint64_t image, double now = 0.0) {
        return screen.check(seq, time, now, image * 0x9e3779b97f4a7c15ull);
    }
};

TEST(FrameScreen, CleanStreamIsAccepted) {
    Stream s;
    for (std::uint64_t k = 1; k <= 50; ++k) {
        const FrameCheck c = s.frame(k, 5.0 + kPeriod * static_cast<double>(k), k);
        EXPECT_EQ(c.verdict, FrameVerdict::kAccept) << k;
        EXPECT_EQ(c.dropped, 0u);
    }
}

TEST(FrameScreen, DropsAreCountedAndTheTrackGoesOn) {
    Stream s;
    EXPECT_EQ(s.frame(1, 0.01, 1).verdict, FrameVerdict::kAccept);
    const FrameCheck c = s.frame(5, 0.05, 5);  // 2, 3, 4 lost
    EXPECT_EQ(c.verdict, FrameVerdict::kAccept);
    EXPECT_EQ(c.dropped, 3u);
    EXPECT_FALSE(c.resets_track());
}

TEST(FrameScreen, FrozenImagesAreNotFedWithNewOrOldTimestamps) {
    Stream s;
    EXPECT_EQ(s.frame(1, 0.01, 1).verdict, FrameVerdict::kAccept);
    EXPECT_EQ(s.frame(2, 0.02, 2).verdict, FrameVerdict::kAccept);
    EXPECT_EQ(s.frame(3, 0.03, 2).verdict, FrameVerdict::kFrozen);  // new time and number
    EXPECT_EQ(s.frame(4, 0.02, 2).verdict, FrameVerdict::kFrozen);  // the old time
    EXPECT_EQ(s.frame(4, 0.02, 2).verdict, FrameVerdict::kFrozen);  // the old number too
    const FrameCheck next = s.frame(5, 0.05, 5);
    EXPECT_EQ(next.verdict, FrameVerdict::kAccept);  // three periods after the last accepted, three numbers on
    EXPECT_EQ(next.dropped, 0u);
}

TEST(FrameScreen, OneFrameStampedBackIsRejected) {
    Stream s;
    s.frame(1, 0.01, 1);
    s.frame(2, 0.02, 2);
    EXPECT_EQ(s.frame(3, 0.02 - 0.05, 3).verdict, FrameVerdict::kStale);
    EXPECT_EQ(s.frame(4, 0.04, 4).verdict, FrameVerdict::kAccept);
    EXPECT_EQ(s.frame(4, 0.05, 5).verdict, FrameVerdict::kStale);  // a number not newer
}

TEST(FrameScreen, AClockSteppedBackForGoodBecomesTheNewTimeBase) {
    Stream s;
    s.frame(1, 10.01, 1);
    for (std::uint64_t k = 2; k < 2 + FrameScreen::kStepsToRebase - 1; ++k) {
        EXPECT_EQ(s.frame(k, 10.0 + 0.01 * static_cast<double>(k) - 3600.0, k).verdict, FrameVerdict::kStale) << k;
    }
    const std::uint64_t k = 1 + FrameScreen::kStepsToRebase;
    const FrameCheck step = s.frame(k, 10.0 + 0.01 * static_cast<double>(k) - 3600.0, k);
    EXPECT_EQ(step.verdict, FrameVerdict::kClockStep);
    EXPECT_TRUE(step.resets_track());
    EXPECT_NEAR(step.time_error, -3600.0, 1e-6);
    EXPECT_EQ(s.frame(k + 1, 10.0 + 0.01 * static_cast<double>(k + 1) - 3600.0, k + 1).verdict, FrameVerdict::kAccept);
}

TEST(FrameScreen, AForwardJumpResetsTheTrack) {
    Stream s;
    s.frame(1, 0.01, 1);
    const FrameCheck jump = s.frame(2, 0.52, 2);
    EXPECT_EQ(jump.verdict, FrameVerdict::kJump);
    EXPECT_NEAR(jump.time_error, 0.5, 1e-9);
    EXPECT_EQ(s.frame(3, 0.53, 3).verdict, FrameVerdict::kAccept);
    // Within half a period of the expected time is jitter, not a jump.
    EXPECT_EQ(s.frame(4, 0.54 + 0.004, 4).verdict, FrameVerdict::kAccept);
}

TEST(FrameScreen, OwnClockRejectsCaptureTimesAheadOrTooOld) {
    Stream s(true);
    EXPECT_EQ(s.frame(1, 99.99, 1, 100.0).verdict, FrameVerdict::kAccept);
    EXPECT_EQ(s.frame(2, 100.0 + 3600.0, 2, 100.01).verdict, FrameVerdict::kOffClock);
    EXPECT_EQ(s.frame(3, 100.01 - 3600.0, 3, 100.02).verdict, FrameVerdict::kOffClock);
    EXPECT_EQ(s.frame(4, 100.02 + FrameScreen::kAheadSlack * 2, 4, 100.02).verdict, FrameVerdict::kOffClock);
    EXPECT_EQ(s.frame(5, 100.03, 5, 100.04).verdict, FrameVerdict::kAccept);
}

// Seeded stress: random drops, freezes, single stale frames, steps back for good and jumps
// forward. Properties, checked on every frame: a repeated image is never fed; between two track
// resets every fed frame lies within half a period of where its sequence number puts it after
// the previous fed one; the drop count is exactly the sequence numbers skipped.
TEST(FrameScreen, SeededStressKeepsTheFitsInputConsistent) {
    for (std::uint64_t seed = 1; seed <= 200; ++seed) {
        std::mt19937_64 rng(seed);
        std::uniform_real_distribution<double> u(0.0, 1.0);
        Stream s;
        double offset = 0.0;  // the camera clock's error
        std::uint64_t seq = 0, image = 0, last_image = ~0ull, skipped = 0, dropped = 0;
        bool have_fed = false;
        std::uint64_t fed_seq = 0;
        double fed_time = 0.0;
        for (int k = 0; k < 400; ++k) {
            const double r = u(rng);
            std::uint64_t step = 1;
            if (r < 0.1) step += rng() % 4;  // drops
            seq += step;
            skipped += k > 0 ? step - 1 : 0;
            const bool freeze = r > 0.9 && k > 0;
            if (!freeze) ++image;
            double t = static_cast<double>(seq) * kPeriod + 0.002 * (u(rng) - 0.5) + offset;
            if (r > 0.85 && r <= 0.87) t -= 0.05;               // one stale frame
            if (r > 0.87 && r <= 0.88) offset -= 1.0 + u(rng);  // stepped back for good
            if (r > 0.88 && r <= 0.89) offset += 0.1 + u(rng);  // jumped forward for good
            const FrameCheck c = s.frame(seq, t, image);
            dropped += c.dropped;
            if (image == last_image) {
                ASSERT_EQ(c.verdict, FrameVerdict::kFrozen) << "seed " << seed << " frame " << k;
            }
            last_image = image;
            if (!c.fed()) continue;
            if (have_fed && !c.resets_track()) {
                const double expected = fed_time + static_cast<double>(seq - fed_seq) * kPeriod;
                ASSERT_GT(seq, fed_seq) << "seed " << seed;
                ASSERT_LE(std::abs(t - expected), 0.5 * kPeriod + 1e-12) << "seed " << seed << " frame " << k;
            }
            have_fed = true;
            fed_seq = seq;
            fed_time = t;
        }
        ASSERT_EQ(dropped, skipped) << "seed " << seed;
    }
}

}  // namespace
