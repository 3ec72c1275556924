#pragma once
// Identification of the joint acceleration and jerk limits from excitation moves streamed over
// EGM (parry-calib limits): the plan (poses, excitation S-curves, acceleration levels) and the
// analysis of one excursion.
//
// An excursion: one joint, from rest at an excitation pose, 0.6 rad one way and back (velocity
// limit of the cell, acceleration a, jerk 20 a), the others held. 0.6 rad at every level, so that
// the acceleration lasts until the velocity limit (about v_max / a s): a jerk-limited move short
// enough to peak at a only for an instant is tracked within the tolerance well beyond what the
// drives can sustain. Out and back are rest-to-rest S-curves with a rest between them while one
// still reaches a: its velocity change a^2 / jerk = a / 20 must fit below the velocity limit. At
// higher levels the far end is turned without stopping, from +v to -v (v the velocity limit, or
// less where 0.6 rad is too short for it), a velocity change of 2 v: that reaches a up to 40 v.
// In both the largest acceleration comes at the same state, speeding up to v - a / 40, so a
// turning level asks the drives no less than a stopping one would. Its
// analysis compares the measured joint with what the EGM layer alone would make of the streamed
// references (the control law of tools/sim/egm_motion.hpp with ABB's documented defaults): the
// lag between them by cross-correlation of the velocities, then the largest difference after
// that lag is the drives' tracking error. The excursion passes when that stays within the
// shield's tolerance at that joint: min(planner.pose_tolerance_angle,
// planner.pose_tolerance_position / lever), lever = the shield centre's distance from the joint's
// axis at the pose. The achieved velocity, acceleration and jerk are Savitzky-Golay derivatives
// of the measured joint.
#include <string>
#include <vector>

#include "cell/cell_setup.hpp"
#include "parry/otg_profile.hpp"
#include "sim/egm_motion.hpp"

namespace parry::calib {

inline constexpr double kExcitationJerkRatio = 20.0;  // jerk = 20 x acceleration, 1/s
inline constexpr double kExcitationAmplitude = 0.6;   // rad

inline constexpr double kRestBetween = 0.15;  // s at rest at the far end (and after the excursion)

// The excited joint's motion over an excursion from rest at `start`, `amplitude` (signed) out and
// back, at level `acceleration` (jerk 20 x it) within `velocity_limit`: the S-curve out, the rest
// at the far end (none when it turns there), the S-curve back. False: no excursion of that
// amplitude reaches the level.
struct ExcursionLegs {
    otg::JointProfile out, back;
    bool turns = false;  // the far end turned without stopping
    double rest = 0.0;   // s
    [[nodiscard]] double duration() const { return out.duration + rest + back.duration; }
    // Time t from the start; past the end, at rest at the start.
    void sample(double t, double& p, double& v, double& a) const;
};
[[nodiscard]] bool plan_excursion(double start, double amplitude, double velocity_limit, double acceleration,
                                  ExcursionLegs& legs);

// Rad/s^2: the largest level an excursion of |amplitude| reaches within `velocity_limit`.
[[nodiscard]] double excursion_reach(double amplitude, double velocity_limit);

struct ExcitationPose {
    std::string name;  // "folded", "mid", "stretched"
    JointVector q = JointVector::Zero();
};

// The three excitation poses of a cell, from its home (mid = home).
[[nodiscard]] std::vector<ExcitationPose> excitation_poses(const CellConfig& cell);

// Rad: the tracking tolerance of `joint` at pose q (see above).
[[nodiscard]] double joint_tolerance(const CellSetup& cell, const JointVector& q, int joint);

// One EGM cycle of an excursion: the time (s, the EgmRobot's), the reference sent in reply to
// it (position, speed) and the joint position the EgmRobot measured.
struct Sample {
    double time = 0.0;
    JointVector reference = JointVector::Zero();
    JointVector speed = JointVector::Zero();
    JointVector measured = JointVector::Zero();
};

struct Excursion {
    int joint = 0;
    int pose = 0;
    double acceleration = 0.0;  // rad/s^2, commanded peak
    double jerk = 0.0;          // rad/s^3, commanded peak
    double amplitude = 0.0;     // rad
    bool turns = false;         // the far end turned without stopping (plan_excursion)
    double tolerance = 0.0;     // rad
    // The analysis:
    double lag = 0.0;                    // s, measured behind the EGM layer's motion
    double reference_lag = 0.0;          // s, measured behind the streamed reference (what [egm] lookahead covers)
    double tracking_error = 0.0;         // rad, largest |measured - EGM layer's motion after the lag|
    double achieved_speed = 0.0;         // rad/s, largest |SG first derivative|
    double achieved_acceleration = 0.0;  // rad/s^2
    double achieved_jerk = 0.0;          // rad/s^3
    bool passed = false;
    bool aborted = false;          // braked to rest when the error passed the abort threshold
    std::vector<Sample> samples;   // kept for the plots
    std::vector<double> expected;  // the EGM layer's motion of the joint after the lag, per sample
};

// Fills the analysis fields of `e` from e.samples. `egm`: the EGM layer's law (its lag is
// ignored: it is measured here).
void analyse_excursion(Excursion& e, const sim::EgmMotionConfig& egm, double cycle);

}  // namespace parry::calib
