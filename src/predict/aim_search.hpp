#pragma once
// Continuous interception's aim: the plate pose that the arm can reach soonest, with the most
// slack, anywhere along the predicted path between D_o and D_i, reached from the commanded
// state by the online trajectory generator (include/parry/online_trajectory.hpp) and certified
// collision-free before it is used.
//
// The search: the fitted flight is marched in `sample_step` steps over the window; at each
// position the plate is centred on the ball, or shifted toward where the plate is now by as much
// as still keeps the ball's likely crossings on it (the plate's reach less kCoverSigmas of the
// prediction's lateral uncertainty), its normal the ball's incoming direction or one of a ring
// `cone_angle` around it; every IK branch of those poses is a candidate. J6 stays where it is: the plate is square and
// the ball's reach is its inscribed disc, so rolling the plate about its normal, which is J6 alone, changes nothing it
// stops. A candidate's time is the slowest joint's fastest reach of the pose (arriving at any speed); its slack is the
// ball's time there less that. The best candidates, in order of slack, get their motion planned and certified, with the
// way home from its end, until one passes:
//   * at rest, when the time-optimal move to the pose at rest arrives before the ball;
//   * else moving: the approach re-timed to pass the pose kArrivalLead before the ball, with each
//     joint's arrival velocity the one it would reach at full throttle (scaled down until every
//     joint can be re-timed to that common time), then the time-optimal brake to rest beyond it,
//     which must stay inside the joint limits. The plate is at the pose only at that instant, so
//     the aim's timing matters as much as its place.
// Fixed capacity, no allocation, bounded work: at most kMaxSamples x kNormals x the IK branches.
#include <cstdint>

#include "execute/motion_certifier.hpp"
#include "fit/trajectory_fit.hpp"
#include "parry/kinematics.hpp"
#include "parry/monotonic_clock.hpp"
#include "parry/online_trajectory.hpp"

namespace parry::predict {

struct AimSettings {
    JointVector home = JointVector::Zero();  // rad, where the arm returns after an intercept
    double sample_step = 0.005;              // s between the plate positions tried along the path
    double cone_angle = 0.35;                // rad, the ring of normals around the incoming direction
    double shield_offset = 0.01;             // m, tool0 origin to the plate's front face along tool0 z
    double plate_reach = 0.10;               // m, how far from the plate's centre the ball's centre may pass
};

enum class AimStatus : std::uint8_t {
    kFound = 0,
    kNoWindow,      // the window (from the start to D_i) holds no path sample
    kNoPose,        // no sample had a pose within the joint limits
    kNotCertified,  // every candidate tried failed certification (or its plan)
};
[[nodiscard]] const char* aim_status_name(AimStatus status);

struct Aim {
    AimStatus status = AimStatus::kNoWindow;
    JointVector target = JointVector::Zero();  // rad, the plate pose
    bool moving = false;                       // the plate passes the pose moving (the motion has a brake)
    double start_time = 0.0;                   // s, the motion's start (the caller's clock)
    double ball_time = 0.0;                    // s, when the predicted ball is at the plate
    double arrival = 0.0;                      // s, when the plate is at the pose
    double slack = 0.0;                        // s, ball_time - arrival (negative: too late)
    execute::AimMotion motion;
    int candidates = 0;            // poses timed
    int refused = 0;               // candidates whose plan or certification failed
    double certify_seconds = 0.0;  // wall time planning and certifying the best candidates
};

// Where the current plate pose meets the newest prediction.
struct PlateCheck {
    bool stops = false;      // the path crosses the plate's plane within its reach, inside the window
    double ball_time = 0.0;  // s, when
};

class AimSearch {
public:
    static constexpr int kMaxSamples = 64;
    static constexpr int kNormals = 7;  // the incoming direction and a ring of 6
    static constexpr int kOffsets = 2;  // centred on the ball, and shifted toward the plate
    static constexpr int kCertifyAttempts = 4;
    static constexpr double kArrivalLead = 0.005;  // s: a moving plate passes the pose this early
    static constexpr double kCoverSigmas = 2.0;    // the likely crossings the plate must keep covering

    AimSearch(const ArmGeometry& geometry, const JointLimits& limits, const AimSettings& settings,
              const execute::MotionCertifier* certifier);

    // The best aim from (q, qd, qdd) at `start_time` for the ball predicted by `estimate` (base
    // frame, its own clock = the caller's), over the path between `from` and `until` (its D_o and
    // D_i crossing times); `lateral_sigma` (m) is the prediction's uncertainty across the path.
    // `out.status` says whether one was found.
    void search(const fit::TrajectoryEstimate& estimate, double from, double until, double lateral_sigma,
                const JointVector& q, const JointVector& qd, const JointVector& qdd, double start_time, Aim& out) const;

    // Whether the plate at joint position `q` stops the ball `estimate` predicts between `from`
    // and `until`.
    [[nodiscard]] PlateCheck check_plate(const fit::TrajectoryEstimate& estimate, double from, double until,
                                         const JointVector& q) const;

private:
    // Whether the way home from `from` at rest (OnlineStreamer::start_return's) is certified.
    [[nodiscard]] bool way_home_certified(const JointVector& from) const;
    // The motion to `target` for a ball there at `ball_time`: at rest if in time, else moving.
    [[nodiscard]] bool plan_motion(const JointVector& q, const JointVector& qd, const JointVector& qdd,
                                   const JointVector& target, double start_time, double ball_time, Aim& out) const;
    struct Sample {
        double time;
        Eigen::Vector3d position, velocity;  // base frame
    };
    // The path sampled every sample_step from max(from, start) to until; returns the count.
    int sample_path(const fit::TrajectoryEstimate& estimate, double from, double until, Sample* out) const;

    ArmGeometry geometry_;
    JointLimits limits_;
    AimSettings settings_;
    const execute::MotionCertifier* certifier_;
    JointVector home_position_;
    mutable execute::AimMotion home_;  // scratch of way_home_certified
};

}  // namespace parry::predict
