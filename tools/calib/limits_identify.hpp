#pragma once
// Identification of the joint acceleration and jerk limits from excitation moves streamed over
// EGM (parry-calib limits): the plan (poses, excitation S-curves, acceleration levels) and the
// analysis of one excursion.
//
// An excursion: one joint, from rest at an excitation pose, a rest-to-rest S-curve of 0.6 rad
// one way and back (velocity limit of the cell, acceleration a, jerk 20 a), the others held.
// 0.6 rad at every level, so that the acceleration lasts until the velocity limit (about
// v_max / a s): a jerk-limited move short enough to peak at a only for an instant is tracked
// within the tolerance well beyond what the drives can sustain. Its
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
#include "sim/egm_motion.hpp"

namespace parry::calib {

inline constexpr double kExcitationJerkRatio = 20.0;    // jerk = 20 x acceleration, 1/s
inline constexpr double kExcitationAmplitude = 0.6;     // rad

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
    double tolerance = 0.0;     // rad
    // The analysis:
    double lag = 0.0;             // s, measured behind the EGM layer's motion
    double reference_lag = 0.0;   // s, measured behind the streamed reference (what [egm] lookahead covers)
    double tracking_error = 0.0;  // rad, largest |measured - EGM layer's motion after the lag|
    double achieved_speed = 0.0;         // rad/s, largest |SG first derivative|
    double achieved_acceleration = 0.0;  // rad/s^2
    double achieved_jerk = 0.0;          // rad/s^3
    bool passed = false;
    bool aborted = false;  // braked to rest when the error passed the abort threshold
    std::vector<Sample> samples;  // kept for the plots
    std::vector<double> expected;  // the EGM layer's motion of the joint after the lag, per sample
};

// Fills the analysis fields of `e` from e.samples. `egm`: the EGM layer's law (its lag is
// ignored: it is measured here).
void analyse_excursion(Excursion& e, const sim::EgmMotionConfig& egm, double cycle);

}  // namespace parry::calib
