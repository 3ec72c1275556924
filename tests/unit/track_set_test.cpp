// Several balls at once: the least-cost association against a brute-force enumeration, two and
// three simultaneous flights (seeded, noisy, in shuffled order) whose tracks each follow one ball
// and take exactly the detections the brute-force assignment gives them, the gate refusing an
// outlier, clutter (a blob at rest, a flickering blob, a jumping blob, the simulated camera's
// distractors) never confirmed, capacity overflow counted, a single ball's fit fed exactly as a
// lone InterceptTracker is, and the choice of ball.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <random>
#include <set>
#include <vector>

#include "../support/sim_camera_fixture.hpp"
#include "../support/sim_cell.hpp"
#include "../support/throw_sim.hpp"
#include "../support/uniform_tunnels.hpp"
#include "track/association.hpp"
#include "track/ball_choice.hpp"
#include "track/track_set.hpp"

namespace {

using parry::detect::BallDetection;
using parry::detect::BallDetections;
using parry::track::TrackSet;
namespace sim = parry::sim_throw;

constexpr double kFps = 100.0;

// Every injective partial assignment, recursively: the least total cost.
double brute_force(const parry::track::AssociationCosts& c, double unassigned, int track, std::vector<bool>& used) {
    if (track == c.tracks) return 0.0;
    double best = unassigned + brute_force(c, unassigned, track + 1, used);
    for (int d = 0; d < c.detections; ++d) {
        if (used[d] || !(c.cost[track][d] < unassigned)) continue;
        used[d] = true;
        best = std::min(best, c.cost[track][d] + brute_force(c, unassigned, track + 1, used));
        used[d] = false;
    }
    return best;
}

TEST(Association, FindsTheLeastCostAssignmentOfABruteForceSearch) {
    std::mt19937_64 rng(16);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const double gate = 16.27;
    for (int trial = 0; trial < 3000; ++trial) {
        parry::track::AssociationCosts c;
        c.tracks = static_cast<int>(rng() % 5);
        c.detections = static_cast<int>(rng() % 9);
        for (int t = 0; t < c.tracks; ++t) {
            for (int d = 0; d < c.detections; ++d) {
                const double r = u(rng);
                // Gated pairs, pairs outside the gate, NaN (a failed prediction), near-ties.
                c.cost[t][d] = r < 0.6   ? gate * u(rng)
                               : r < 0.8 ? gate * (1.0 + u(rng))
                               : r < 0.9 ? std::numeric_limits<double>::quiet_NaN()
                                         : 1.0;
            }
        }
        int assigned[parry::track::kMaxAssociationTracks];
        const double total = parry::track::associate(c, gate, assigned);
        std::vector<bool> used(8, false);
        const double oracle = brute_force(c, gate, 0, used);
        ASSERT_NEAR(total, oracle, 1e-9) << "trial " << trial;
        // The assignment itself is valid and costs what it says.
        double cost = 0.0;
        std::set<int> taken;
        for (int t = 0; t < c.tracks; ++t) {
            if (assigned[t] < 0) {
                cost += gate;
                continue;
            }
            ASSERT_LT(assigned[t], c.detections);
            ASSERT_TRUE(taken.insert(assigned[t]).second) << "a detection given twice";
            ASSERT_LT(c.cost[t][assigned[t]], gate) << "a pair outside the gate";
            cost += c.cost[t][assigned[t]];
        }
        ASSERT_NEAR(cost, total, 1e-9);
        for (int t = c.tracks; t < parry::track::kMaxAssociationTracks; ++t) EXPECT_EQ(assigned[t], -1);
    }
}

struct Scene {
    const parry::testing::SimCell& cell = parry::testing::sim_cell();
    sim::UniformTunnels tunnels{cell.outer, cell.inner, cell.T_world_base, 0.25};
    sim::StereoCamera camera = sim::forward_camera(cell.T_world_base, Eigen::Vector3d(0.6, 0.0, 1.6), 700.0);
    parry::PerceptionConfig config = cell.config.perception;
};

// One frame as the perception module runs it: the tracks whose end has come end, then the frame.
void step(TrackSet& tracks, const BallDetections& d, double time, const parry::detect::BallDetector* view = nullptr) {
    for (int slot = 0; slot < TrackSet::kMaxTracks; ++slot) {
        parry::track::TrackEnd why;
        if (tracks.ending(slot, time, view, why)) tracks.end(slot);
    }
    tracks.on_frame(d, time);
}

BallDetection detection_at(const parry::fit::Observation& o) {
    BallDetection d;
    d.status = parry::detect::DetectionStatus::kOk;
    d.capture_time = o.t;
    d.position_base = o.p;
    d.covariance_base = o.covariance;
    return d;
}

// The frames of several flights on one 100 fps clock: frame index -> (ball, observation).
using Frames = std::map<long, std::vector<std::pair<int, parry::fit::Observation>>>;
Frames frames_of(const Scene& s, const std::vector<sim::Flight>& flights, std::mt19937_64& rng) {
    Frames frames;
    for (int b = 0; b < static_cast<int>(flights.size()); ++b) {
        for (const auto& o : sim::observe(flights[b], s.camera, s.cell.T_world_base, s.cell.inner, kFps, &rng)) {
            const long index = std::lround((o.t - 1000.0) * kFps);
            auto snapped = o;
            snapped.t = 1000.0 + static_cast<double>(index) / kFps;
            frames[index].push_back({b, snapped});
        }
    }
    return frames;
}

// Runs `frames` through a TrackSet, checking every frame's association against the brute-force
// least-cost assignment of the same costs; returns, per confirmed track id, the balls its
// detections came from since its confirmation. (Before a fit, two balls within the depth noise
// of each other, 0.5 m at 12 m here, are one another's as likely: a tentative track may take
// either; once a fit gates its track, it must not.)
std::map<std::uint32_t, std::set<int>> run(TrackSet& tracks, const Frames& frames, std::mt19937_64& rng,
                                           int& oracle_disagreements) {
    std::map<std::uint32_t, std::set<int>> balls_of;
    for (const auto& [index, seen] : frames) {
        std::vector<std::pair<int, parry::fit::Observation>> order = seen;
        std::shuffle(order.begin(), order.end(), rng);
        BallDetections d;
        d.status = parry::detect::DetectionStatus::kOk;
        for (const auto& [ball, o] : order) d.balls[d.count++] = detection_at(o);
        const double time = order.front().second.t;
        step(tracks, BallDetections{}, time);  // the ends due (an empty frame associates nothing)
        parry::track::AssociationCosts c;
        c.detections = d.count;
        std::vector<int> slot_of;
        for (int slot = 0; slot < TrackSet::kMaxTracks; ++slot) {
            if (!tracks.track(slot).live()) continue;
            for (int k = 0; k < d.count; ++k) c.cost[c.tracks][k] = tracks.cost(tracks.track(slot), d.balls[k], time);
            slot_of.push_back(slot);
            ++c.tracks;
        }
        std::vector<bool> used(8, false);
        const double oracle = brute_force(c, TrackSet::kGateChiSquare, 0, used);
        tracks.on_frame(d, time);
        double total = 0.0;
        for (int t = 0; t < c.tracks; ++t) {
            const parry::track::Track& tr = tracks.track(slot_of[t]);
            int given = -1;
            for (int k = 0; k < d.count && tr.updated; ++k) {
                if (d.balls[k].position_base == tr.last_position) given = k;
            }
            total += given < 0 ? TrackSet::kGateChiSquare : c.cost[t][given];
        }
        if (std::fabs(total - oracle) > 1e-9) ++oracle_disagreements;
        for (int slot = 0; slot < TrackSet::kMaxTracks; ++slot) {
            const parry::track::Track& tr = tracks.track(slot);
            if (!tr.updated) continue;
            if (!tr.confirmed()) continue;
            for (const auto& [ball, o] : order) {
                if (o.p == tr.last_position) balls_of[tr.id].insert(ball);
            }
        }
    }
    return balls_of;
}

// `crossing`: the balls leave one spot together, 10 cm apart in height, and their sideways
// paths cross mid-flight (the balls pass within 10 cm of each other); else each from its own
// launch point within 80 ms of the others.
void simultaneous_balls(int count, std::uint64_t seed, bool crossing, int trial_count) {
    Scene s;
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    int confirmed_balls = 0, trials = 0, disagreements = 0;
    for (int trial = 0; trial < trial_count; ++trial) {
        std::vector<sim::Flight> flights;
        const sim::Flight first = sim::random_flight(rng, s.cell.inner, s.cell.T_world_base, sim::reference_drag());
        const Eigen::Matrix3d R_base_world = s.cell.T_world_base.linear().transpose();
        for (int b = 0; b < count; ++b) {
            sim::Flight f = crossing ? first
                                     : sim::random_flight(rng, s.cell.inner, s.cell.T_world_base, sim::reference_drag());
            if (crossing) {
                const double side = (b - 0.5 * (count - 1)) * (0.3 + 0.2 * u(rng));  // m, world y at launch
                f.launch.p += R_base_world * Eigen::Vector3d(0.0, side, 0.1 * b);
                // Sideways back across the centre line, crossing it a third of the way in.
                f.launch.v += R_base_world * Eigen::Vector3d(0.0, -3.0 * side / first.flight_time, 0.0);
            } else {
                f.t_launch = 1000.0 + 0.01 * static_cast<double>(rng() % 8);
            }
            flights.push_back(f);
        }
        TrackSet tracks(s.config, s.tunnels, 1.0 / kFps);
        const auto balls_of = run(tracks, frames_of(s, flights, rng), rng, disagreements);
        ++trials;
        // Every confirmed track follows one ball; every ball is confirmed on a track of its own.
        std::map<int, int> confirmed_tracks_of_ball;
        for (const auto& [id, balls] : balls_of) {
            EXPECT_EQ(balls.size(), 1u) << "trial " << trial << ": track " << id << " took several balls' detections";
        }
        EXPECT_GE(balls_of.size(), static_cast<std::size_t>(count)) << "trial " << trial << ": confirmed tracks seen";
        EXPECT_GE(tracks.confirmed, static_cast<std::uint64_t>(count)) << "trial " << trial;
        confirmed_balls += static_cast<int>(std::min<std::uint64_t>(tracks.confirmed, count));
        EXPECT_EQ(tracks.start_overflow, 0u);
    }
    EXPECT_EQ(disagreements, 0) << "frames whose association was not the least-cost one";
    EXPECT_EQ(confirmed_balls, trials * count);
}

TEST(TrackSet, TwoBallsInFlightTogetherKeepTheirOwnTracks) { simultaneous_balls(2, 21, false, 50); }
TEST(TrackSet, ThreeBallsInFlightTogetherKeepTheirOwnTracks) { simultaneous_balls(3, 22, false, 50); }
TEST(TrackSet, TwoCrossingBallsKeepTheirOwnTracks) { simultaneous_balls(2, 23, true, 15); }
TEST(TrackSet, ThreeCrossingBallsKeepTheirOwnTracks) { simultaneous_balls(3, 24, true, 10); }

TEST(TrackSet, TheGateRefusesAnOutlier) {
    Scene s;
    std::mt19937_64 rng(5);
    const sim::Flight f = sim::random_flight(rng, s.cell.inner, s.cell.T_world_base, sim::reference_drag());
    const auto observed = sim::observe(f, s.camera, s.cell.T_world_base, s.cell.inner, kFps, &rng);
    ASSERT_GT(observed.size(), 20u);
    TrackSet tracks(s.config, s.tunnels, 1.0 / kFps);
    int outliers = 0;
    for (std::size_t i = 0; i < observed.size(); ++i) {
        BallDetections d;
        d.status = parry::detect::DetectionStatus::kOk;
        BallDetection det = detection_at(observed[i]);
        const bool outlier = i >= 12 && i % 5 == 0;  // after the fit converged: 30 cm off, the ball not seen
        if (outlier) {
            det.position_base += Eigen::Vector3d(0.0, 0.3, 0.0);
            ++outliers;
        }
        d.balls[d.count++] = det;
        step(tracks, d, observed[i].t);
        const parry::track::Track& ball = tracks.track(0);
        if (outlier) {
            EXPECT_FALSE(ball.updated) << "frame " << i << ": the outlier joined the ball's track";
        } else {
            EXPECT_TRUE(ball.updated) << "frame " << i;
        }
    }
    const parry::track::Track& ball = tracks.track(0);
    EXPECT_EQ(ball.id, 1u);
    EXPECT_TRUE(ball.confirmed());
    EXPECT_EQ(ball.detections, static_cast<int>(observed.size()) - outliers);
    EXPECT_EQ(tracks.confirmed, 1u) << "an outlier's tentative track was confirmed";
    EXPECT_GT(tracks.started, 1u) << "the outliers started tentative tracks of their own";
}

// Feeds one blob per frame (or none: nullopt) for `frames` frames; returns the tracks confirmed.
std::uint64_t confirmed_by(const std::function<bool(int, Eigen::Vector3d&)>& blob, int frames) {
    Scene s;
    TrackSet tracks(s.config, s.tunnels, 1.0 / kFps);
    for (int i = 0; i < frames; ++i) {
        const double t = 1000.0 + i / kFps;
        BallDetections d;
        Eigen::Vector3d p;
        if (blob(i, p)) {
            parry::fit::Observation o;
            o.t = t;
            o.p = p;
            o.covariance = s.camera.covariance_in_base(p);
            d.balls[d.count++] = detection_at(o);
            d.status = parry::detect::DetectionStatus::kOk;
        }
        step(tracks, d, t);
        EXPECT_LE(tracks.live_count(), TrackSet::kMaxTracks);
    }
    EXPECT_GT(tracks.started, 0u);
    return tracks.confirmed;
}

TEST(TrackSet, ClutterNeverConfirms) {
    Scene s;
    std::mt19937_64 rng(7);
    std::normal_distribution<double> n(0.0, 1.0);
    const Eigen::Vector3d at(4.0, 0.3, 0.2);  // base frame, 4 m in front of the camera
    const Eigen::Matrix3d L = s.camera.covariance_in_base(at).llt().matrixL();
    auto noisy = [&](const Eigen::Vector3d& p) { return Eigen::Vector3d(p + L * Eigen::Vector3d(n(rng), n(rng), n(rng))); };
    EXPECT_EQ(confirmed_by([&](int, Eigen::Vector3d& p) { return p = noisy(at), true; }, 400), 0u) << "a blob at rest";
    std::uniform_real_distribution<double> u(0.0, 1.0);
    EXPECT_EQ(confirmed_by([&](int, Eigen::Vector3d& p) { return p = noisy(at), u(rng) < 0.5; }, 400), 0u)
        << "a flickering blob";
    // A blob jumping about a spot by up to 10 cm a frame (a reflection, a waving flag).
    EXPECT_EQ(confirmed_by(
                  [&](int, Eigen::Vector3d& p) {
                      p = noisy(at) + 0.1 * Eigen::Vector3d(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5) * 2.0;
                      return true;
                  },
                  400),
              0u)
        << "a jumping blob";
}

TEST(TrackSet, DetectionsBeyondItsCapacityAreCountedNotTracked) {
    Scene s;
    TrackSet tracks(s.config, s.tunnels, 1.0 / kFps);
    BallDetections d;
    d.status = parry::detect::DetectionStatus::kOk;
    for (int k = 0; k < BallDetections::kMaxBalls; ++k) {
        parry::fit::Observation o;
        o.t = 1000.0;
        o.p = Eigen::Vector3d(4.0, -1.5 + 0.4 * k, 0.2);  // 40 cm apart: never one another's
        o.covariance = s.camera.covariance_in_base(o.p);
        d.balls[d.count++] = detection_at(o);
    }
    tracks.on_frame(d, 1000.0);
    EXPECT_EQ(tracks.live_count(), TrackSet::kMaxTracks);
    EXPECT_EQ(tracks.started, static_cast<std::uint64_t>(TrackSet::kMaxTracks));
    EXPECT_EQ(tracks.start_overflow, static_cast<std::uint64_t>(BallDetections::kMaxBalls - TrackSet::kMaxTracks));
    // The same balls a frame later: the live tracks take theirs, the rest still find no slot.
    for (int k = 0; k < d.count; ++k) d.balls[k].capture_time = 1000.01;
    tracks.on_frame(d, 1000.01);
    EXPECT_EQ(tracks.started, static_cast<std::uint64_t>(TrackSet::kMaxTracks));
    EXPECT_EQ(tracks.start_overflow, 2u * (BallDetections::kMaxBalls - TrackSet::kMaxTracks));
    for (int slot = 0; slot < TrackSet::kMaxTracks; ++slot) EXPECT_EQ(tracks.track(slot).detections, 2);
}

TEST(TrackSet, ASingleBallIsFedToItsFitExactlyAsALoneTracker) {
    Scene s;
    std::mt19937_64 rng(9);
    for (int n = 0; n < 10; ++n) {
        const sim::Flight f = sim::random_flight(rng, s.cell.inner, s.cell.T_world_base, sim::reference_drag());
        const auto observed = sim::observe(f, s.camera, s.cell.T_world_base, s.cell.inner, kFps, &rng);
        TrackSet tracks(s.config, s.tunnels, 1.0 / kFps);
        parry::predict::InterceptTracker lone(s.config, s.tunnels);
        for (const auto& o : observed) {
            BallDetections d;
            d.status = parry::detect::DetectionStatus::kOk;
            d.balls[d.count++] = detection_at(o);
            step(tracks, d, o.t);
            const auto& want = lone.on_observation(o);
            const auto& got = tracks.track(0).tracker.plan();
            ASSERT_TRUE(tracks.track(0).updated) << "frame " << want.frames;
            ASSERT_EQ(got.frames, want.frames);
            ASSERT_EQ(got.status, want.status);
            ASSERT_EQ(got.committed, want.committed);
            ASSERT_EQ(got.trajectory_id, want.trajectory_id);
            ASSERT_EQ(tracks.track(0).tracker.estimate().parameters(), lone.estimate().parameters());
        }
        EXPECT_EQ(tracks.started, 1u);
        EXPECT_TRUE(tracks.track(0).confirmed());
    }
}

TEST(TrackSet, TheSimulatedCamerasDistractorsNeverStartATrackThatMovesTheArm) {
    parry::testing::SimCamera cam;
    ASSERT_TRUE(cam.make(3, 0, 0, 6)) << cam.error;
    Scene s;
    TrackSet tracks(s.config, s.tunnels, 1.0 / kFps);
    parry::sim::StereoImage image;
    BallDetections d;
    for (int i = 0; i < 60; ++i) {
        const double t = 0.01 * i;
        cam.camera->render({}, t, image);
        cam.detector->detect_all(image.view(), nullptr, 0, d);
        step(tracks, d, t, cam.detector.get());
    }
    EXPECT_EQ(tracks.confirmed, 0u);
}

// The whole camera path for two balls thrown 0.1 s apart, the board's distractors on: the
// simulated camera renders them, detect_all searches the full frame every third frame and the
// tracks' windows in between (as the perception module does), and the TrackSet confirms one
// track per ball, each following its own ball, and nothing else.
TEST(TrackSet, TwoThrownBallsSeenByTheSimulatedCamera) {
    parry::testing::SimCamera cam;
    ASSERT_TRUE(cam.make(11, 0, 0, 6)) << cam.error;
    Scene s;
    std::mt19937_64 rng(12);
    int trials = 0, both = 0;
    for (int trial = 0; trial < 6; ++trial) {
        std::vector<sim::Flight> flights;
        for (int b = 0; b < 2; ++b) {
            sim::Flight f = sim::random_flight(rng, s.cell.inner, s.cell.T_world_base, sim::reference_drag());
            f.t_launch = 1000.0 + 0.1 * b;
            flights.push_back(f);
        }
        auto where = [&](int b, double t) -> std::optional<Eigen::Vector3d> {
            const sim::Flight& f = flights[b];
            if (t < f.t_launch || t > f.t_launch + f.flight_time) return std::nullopt;
            return s.cell.T_world_base * f.state_at(t).p;
        };
        std::vector<parry::sim::BallPath> balls;
        for (int b = 0; b < 2; ++b) balls.push_back([&, b](double t) { return where(b, t); });
        TrackSet tracks(s.config, s.tunnels, 1.0 / kFps);
        std::map<std::uint32_t, std::set<int>> balls_of;  // confirmed track -> the balls nearest its detections
        parry::sim::StereoImage image;
        BallDetections d;
        int since_search = 0;
        for (int i = 0; i < 120; ++i) {
            const double t = 1000.0 + i / kFps;
            cam.camera->render(balls, t, image);
            Eigen::Vector3d centres[TrackSet::kMaxTracks];
            const int live = tracks.window_centres(centres);
            const bool search = live == 0 || ++since_search >= 3;
            if (search) since_search = 0;
            cam.detector->detect_all(image.view(), centres, search ? 0 : live, d);
            step(tracks, d, t, cam.detector.get());
            for (int slot = 0; slot < TrackSet::kMaxTracks; ++slot) {
                const parry::track::Track& tr = tracks.track(slot);
                if (!tr.confirmed() || !tr.updated) continue;
                // The ball the detection is likeliest of under its own covariance; beyond the
                // gate of both it is nobody's.
                int nearest = -1;
                double best = TrackSet::kGateChiSquare;
                for (int b = 0; b < 2; ++b) {
                    const auto p = where(b, t);
                    if (!p) continue;
                    const Eigen::Vector3d e = s.cell.T_world_base.inverse() * *p - tr.last_position;
                    const double m2 = e.dot(tr.last_covariance.ldlt().solve(e));
                    if (m2 < best) best = m2, nearest = b;
                }
                balls_of[tr.id].insert(nearest);
            }
        }
        ++trials;
        std::set<int> seen;
        for (const auto& [id, of] : balls_of) {
            EXPECT_EQ(of.size(), 1u) << "trial " << trial << ": track " << id << " took several balls' detections";
            EXPECT_EQ(of.count(-1), 0u) << "trial " << trial << ": track " << id << " is no ball's";
            seen.insert(of.begin(), of.end());
        }
        EXPECT_EQ(tracks.confirmed, balls_of.size()) << "trial " << trial;
        both += seen.count(0) + seen.count(1) == 2 ? 1 : 0;
    }
    EXPECT_EQ(both, trials) << "trials where both balls were confirmed";
}

TEST(BallChoice, TheFirstToReachTheInnerDomeUnlessItIsTooLate) {
    using parry::track::BallCandidate;
    parry::track::BallChoice choice;
    EXPECT_EQ(choice.choose(nullptr, 0), 0u);
    BallCandidate two[] = {{7, 1.30, false}, {8, 1.10, false}};
    EXPECT_EQ(choice.choose(two, 2), 8u) << "the one reaching D_i first";
    two[1].too_late = true;
    EXPECT_EQ(choice.choose(two, 2), 7u) << "the first cannot be blocked in time, the later one can";
    two[0].too_late = true;
    EXPECT_EQ(choice.choose(two, 2), 8u) << "both too late: the first again";
    // Near-simultaneous balls: the current one is kept unless another is kSwitchMargin earlier.
    parry::track::BallChoice sticky;
    BallCandidate close[] = {{1, 1.000, false}, {2, 1.005, false}};
    EXPECT_EQ(sticky.choose(close, 2), 1u);
    close[1].reaches_inner = 0.995;
    EXPECT_EQ(sticky.choose(close, 2), 1u);
    close[1].reaches_inner = 1.0 - 1.5 * parry::track::BallChoice::kSwitchMargin;
    EXPECT_EQ(sticky.choose(close, 2), 2u);
    // The chosen ball gone (passed D_i, or its track ended): the next.
    EXPECT_EQ(sticky.choose(close, 1), 1u);
}

}  // namespace


