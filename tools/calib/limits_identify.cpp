#include "calib/limits_identify.hpp"

#include <algorithm>
#include <cmath>

#include "calib/signal_fit.hpp"
#include "parry/kinematics.hpp"

namespace parry::calib {
namespace {
// Half width of the Savitzky-Golay window: 5 samples either side at 250 Hz (+-20 ms).
constexpr int kSgHalf = 5;
constexpr double kMaxLag = 0.2;  // s, the search range of the lag
constexpr int kBisections = 60;

// Rad: the distance a rest-to-rest velocity change of v takes (acceleration a, jerk j).
double change_distance(double v, double a, double j) {
    return v >= a * a / j ? v * v / (2.0 * a) + v * a / (2.0 * j) : v * std::sqrt(v / j);
}

// Rad: from +v to the standstill in the middle of a turn from +v to -v that reaches a
// (2 v >= a^2 / j): the jerk ramp to -a, then half the plateau.
double turn_distance(double v, double a, double j) {
    const double ramp = a / j;
    const double after_ramp = v - 0.5 * a * ramp;
    return v * ramp - j * ramp * ramp * ramp / 6.0 + after_ramp * after_ramp / (2.0 * a);
}

// The turning speed of a turning excursion of `amplitude` at level a (0: none reaches it): the
// largest v <= velocity_limit with speeding up to v and turning from it within the amplitude,
// at least a / 40 (the turn's velocity change reaches a).
double turning_speed(double amplitude, double velocity_limit, double a) {
    const double j = kExcitationJerkRatio * a;
    auto fits = [&](double v) { return change_distance(v, a, j) + turn_distance(v, a, j) <= amplitude; };
    double low = 0.5 * a * a / j;
    if (low > velocity_limit || !fits(low)) return 0.0;
    if (fits(velocity_limit)) return velocity_limit;
    double high = velocity_limit;
    for (int i = 0; i < kBisections; ++i) (fits(0.5 * (low + high)) ? low : high) = 0.5 * (low + high);
    return low;
}

// Whether a rest-to-rest S-curve of `amplitude` reaches a: its peak speed (the velocity limit, or
// what the amplitude lets it reach) takes at least a^2 / j.
bool stopping_reaches(double amplitude, double velocity_limit, double a) {
    const double j = kExcitationJerkRatio * a;
    const double v = a * a / j;
    return v <= velocity_limit && 2.0 * change_distance(v, a, j) <= amplitude;
}
}  // namespace

void ExcursionLegs::sample(double t, double& p, double& v, double& a) const {
    if (t < out.duration) {
        out.sample(t, p, v, a);
    } else if (t < out.duration + rest) {
        out.sample(out.duration, p, v, a);
    } else {
        back.sample(std::min(t - out.duration - rest, back.duration), p, v, a);
    }
}

bool plan_excursion(double start, double amplitude, double velocity_limit, double acceleration, ExcursionLegs& legs) {
    const double far = start + amplitude, way = amplitude >= 0.0 ? 1.0 : -1.0;
    const double jerk = kExcitationJerkRatio * acceleration;
    legs.turns = !stopping_reaches(std::abs(amplitude), velocity_limit, acceleration);
    legs.rest = legs.turns ? 0.0 : kRestBetween;
    if (!legs.turns) {
        const otg::AxisLimits lim{velocity_limit, acceleration, jerk};
        return otg::plan_time_optimal({start, 0.0, 0.0}, far, 0.0, lim, legs.out) == otg::OtgResult::kOk &&
               otg::plan_time_optimal({far, 0.0, 0.0}, start, 0.0, lim, legs.back) == otg::OtgResult::kOk;
    }
    const double v = turning_speed(std::abs(amplitude), velocity_limit, acceleration);
    if (v == 0.0) return false;
    // Out: speeding up to v, then turning at the far end, to -v where the turn began.
    const otg::AxisLimits lim{v, acceleration, jerk};
    const double turned = far - way * turn_distance(v, acceleration, jerk);
    if (otg::plan_time_optimal({start, 0.0, 0.0}, turned, -way * v, lim, legs.out) != otg::OtgResult::kOk) return false;
    otg::AxisState end;
    legs.out.end_state(end.p, end.v, end.a);
    return otg::plan_time_optimal(end, start, 0.0, lim, legs.back) == otg::OtgResult::kOk;
}

double excursion_reach(double amplitude, double velocity_limit) {
    // Reached levels form an interval from 0: its end by bisection, up to the turn's 40 v_max.
    double low = 0.0, high = 2.0 * kExcitationJerkRatio * velocity_limit;
    auto reaches = [&](double a) {
        return stopping_reaches(amplitude, velocity_limit, a) || turning_speed(amplitude, velocity_limit, a) > 0.0;
    };
    if (reaches(high)) return high;
    for (int i = 0; i < kBisections; ++i) (reaches(0.5 * (low + high)) ? low : high) = 0.5 * (low + high);
    return low;
}

std::vector<ExcitationPose> excitation_poses(const CellConfig& cell) {
    const JointVector& home = cell.robot.home;
    // Folded: the upper arm back (the shield near the chest); stretched: the upper arm forward
    // and the forearm opened; J5 keeps the shield's normal roughly level as at home. Each leaves
    // the largest excursion (0.6 rad) inside the IRB 1600's joint limits from the sim cell's home.
    JointVector folded = home, stretched = home;
    folded[1] -= 0.1;
    folded[4] += 0.35;
    stretched[1] += 0.55;
    stretched[2] -= 0.60;
    stretched[4] += 0.05;
    return {{"folded", folded}, {"mid", home}, {"stretched", stretched}};
}

double joint_tolerance(const CellSetup& cell, const JointVector& q, int joint) {
    Eigen::Isometry3d frames[kArmFrameCount];
    forward_links(cell.geometry(), q, frames);
    const ShieldConfig& s = cell.config.shield;
    const Eigen::Vector3d shield = frames[kTool0Frame] * Eigen::Vector3d(0.0, 0.0, s.offset - 0.5 * s.thickness);
    // The joint axes in their link frames (kinematics.hpp): z, y, y, x, y, x.
    static const Eigen::Vector3d kAxes[kJointCount] = {Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitY(),
                                                       Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX(),
                                                       Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX()};
    const Eigen::Vector3d axis = frames[joint].linear() * kAxes[joint];
    const double lever = (shield - frames[joint].translation()).cross(axis).norm();
    const PlannerConfig& p = cell.config.planner;
    return lever > 1e-9 ? std::min(p.pose_tolerance_angle, p.pose_tolerance_position / lever) : p.pose_tolerance_angle;
}

void analyse_excursion(Excursion& e, const sim::EgmMotionConfig& egm, double cycle) {
    const std::size_t n = e.samples.size();
    if (n < 2 * kSgHalf + 2) return;
    const int j = e.joint;
    // The EGM layer's own motion of the references (no lag), stepped at the sim's 1 ms.
    auto egm_motion = [&](double lag) {
        sim::EgmMotionConfig c = egm;
        c.lag = lag;
        sim::EgmMotion m(c, e.samples.front().measured);
        std::vector<double> out(n);
        constexpr int kSub = 4;
        const double dt = cycle / kSub;
        for (std::size_t i = 0; i < n; ++i) {
            const Sample& s = e.samples[i];
            out[i] = m.position()[j];
            m.add_reference(s.time, s.reference, s.speed);
            for (int k = 0; k < kSub; ++k) m.step(s.time + k * dt, dt);
        }
        return out;
    };
    std::vector<double> measured(n);
    for (std::size_t i = 0; i < n; ++i) measured[i] = e.samples[i].measured[j];
    const std::vector<double> v_measured = savitzky_golay(measured, cycle, kSgHalf, 1);
    const std::vector<double> a_measured = savitzky_golay(measured, cycle, kSgHalf, 2);
    const std::vector<double> v_egm = savitzky_golay(egm_motion(0.0), cycle, kSgHalf, 1);
    e.lag = cross_correlation_lag(v_egm, v_measured, cycle, kMaxLag);
    std::vector<double> v_reference(n);
    for (std::size_t i = 0; i < n; ++i) v_reference[i] = e.samples[i].speed[j];
    e.reference_lag = cross_correlation_lag(v_reference, v_measured, cycle, kMaxLag);
    e.expected = egm_motion(e.lag);
    e.tracking_error = 0.0;
    for (std::size_t i = 0; i < n; ++i)
        e.tracking_error = std::max(e.tracking_error, std::abs(measured[i] - e.expected[i]));
    // Jerk: the first derivative of the smoothed acceleration.
    const std::vector<double> jerk = savitzky_golay(a_measured, cycle, kSgHalf, 1);
    e.achieved_speed = e.achieved_acceleration = e.achieved_jerk = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        e.achieved_speed = std::max(e.achieved_speed, std::abs(v_measured[i]));
        e.achieved_acceleration = std::max(e.achieved_acceleration, std::abs(a_measured[i]));
        e.achieved_jerk = std::max(e.achieved_jerk, std::abs(jerk[i]));
    }
    e.passed = e.tracking_error <= e.tolerance;
}

}  // namespace parry::calib
