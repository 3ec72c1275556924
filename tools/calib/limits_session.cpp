#include "calib/limits_session.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "parry/kinematics.hpp"
#include "parry/otg_profile.hpp"
#include "sim/joint_reference.hpp"

namespace parry::calib {
namespace {
constexpr double kCycle = 0.004;           // s, EGM (egm.md §2.2)
constexpr double kPoseScale = 0.3;         // moves between poses: 30 % of the velocity limit ...
constexpr double kPoseAcceleration = 2.0;  // ... 2 rad/s^2, 40 rad/s^3

// Rad: where a joint in `state` comes to rest braking within `lim` without turning back (the
// nearest target whose time-optimal profile never reverses), and that profile in `brake`; NaN if
// none was planned. A target nearer than that would be overshot and turned back to at full
// acceleration both ways, which is what made the drives lose the arm.
double brake_to_rest(const otg::AxisState& state, const otg::AxisLimits& lim, otg::JointProfile& brake) {
    const double way = state.v >= 0.0 ? 1.0 : -1.0;
    auto reverses = [&](double target, otg::JointProfile& profile) {
        if (otg::plan_time_optimal(state, target, 0.0, lim, profile) != otg::OtgResult::kOk) return true;
        for (double t = 0.0; t <= profile.duration; t += 1e-4) {
            double p = 0.0, v = 0.0, a = 0.0;
            profile.sample(t, p, v, a);
            if (way * v < -1e-9) return true;
        }
        return false;
    };
    // Far enough: the distance at the limits from rest to this speed and back, with the current
    // acceleration's own worth of speed.
    const double speed = std::abs(state.v) + state.a * state.a / (2.0 * lim.jerk);
    double near = 0.0, far = 2.0 * (speed * speed / lim.acceleration + speed * lim.acceleration / lim.jerk) + 1e-3;
    if (reverses(state.p + way * far, brake)) return std::numeric_limits<double>::quiet_NaN();
    for (int i = 0; i < 40; ++i) {
        otg::JointProfile trial;
        const double mid = 0.5 * (near + far);
        if (reverses(state.p + way * mid, trial)) {
            near = mid;
        } else {
            far = mid;
            brake = trial;
        }
    }
    return state.p + way * far;
}

std::string format(const char* f, double a, double b = 0.0, double c = 0.0) {
    char text[400];
    std::snprintf(text, sizeof text, f, a, b, c);
    return text;
}
}  // namespace

LimitsSession::LimitsSession(const CellSetup& cell, ControllerLink& link, const sim::EgmMotionConfig& egm)
    : cell_(cell), link_(link), egm_(egm), poses_(excitation_poses(cell.config)) {}

bool LimitsSession::cycle(const JointVector& reference, const JointVector& speed, std::vector<Sample>* record) {
    EgmRobot r;
    if (!link_.receive(r)) {
        error_ = "the robot controller does not answer (no EgmRobot)";
        return false;
    }
    if (!r.has_feedback || !r.feedback.has_joints || !egm_joints_to_radians(r.feedback.joints, measured_)) {
        error_ = "the robot controller sent an EgmRobot without 6 feedback joints";
        return false;
    }
    const bool running = r.has_motor_state && r.motor_state == EgmMotorState::kOn && r.has_mci_state &&
                         r.mci_state == EgmMciState::kRunning;
    if (!running) {
        error_ = "the robot controller stopped (motors off or EGM not running: a supervision stop?)";
        return false;
    }
    link_.reply(sim::joint_reference(reference, speed));
    const double t = r.feedback.has_time
                         ? static_cast<double>(r.feedback.time.sec) + 1e-6 * static_cast<double>(r.feedback.time.usec)
                         : 1e-3 * r.header.tm;
    if (record != nullptr) record->push_back({t, reference, speed, measured_});
    return true;
}

bool LimitsSession::hold(const JointVector& q, double seconds, std::vector<Sample>* record) {
    for (int i = 0; i < static_cast<int>(std::lround(seconds / kCycle)); ++i) {
        if (!cycle(q, JointVector::Zero(), record)) return false;
    }
    return true;
}

bool LimitsSession::stream_rest_to_rest(const JointVector& from, const JointVector& to, double velocity_scale,
                                        double acceleration, double jerk, std::vector<Sample>* record) {
    otg::JointProfile profiles[kJointCount];
    double duration = 0.0;
    for (int j = 0; j < kJointCount; ++j) {
        const otg::AxisLimits lim{velocity_scale * cell_.limits().velocity[j], acceleration, jerk};
        if (otg::plan_time_optimal({from[j], 0.0, 0.0}, to[j], 0.0, lim, profiles[j]) != otg::OtgResult::kOk) {
            error_ = "no S-curve for joint " + std::to_string(j + 1);
            return false;
        }
        duration = std::max(duration, profiles[j].duration);
    }
    for (int j = 0; j < kJointCount; ++j) {
        const otg::AxisLimits lim{velocity_scale * cell_.limits().velocity[j], acceleration, jerk};
        if (profiles[j].duration < duration && otg::plan_with_duration({from[j], 0.0, 0.0}, to[j], 0.0, lim, duration,
                                                                       profiles[j]) != otg::OtgResult::kOk) {
            error_ = "no synchronised S-curve for joint " + std::to_string(j + 1);
            return false;
        }
    }
    const int cycles = static_cast<int>(std::ceil(duration / kCycle)) + 1;
    for (int i = 0; i < cycles; ++i) {
        JointVector q, v, a;
        for (int j = 0; j < kJointCount; ++j) profiles[j].sample(i * kCycle, q[j], v[j], a[j]);
        if (!cycle(q, v, record)) return false;
    }
    return true;
}

bool LimitsSession::stream_excursion(const ExcursionLegs& legs, const JointVector& q, std::vector<Sample>* record,
                                     Watch& watch) {
    const int j = watch.joint;
    const int cycles = static_cast<int>(std::ceil(legs.duration() / kCycle)) + 1;
    for (int i = 0; i < cycles; ++i) {
        JointVector reference = q, speed = JointVector::Zero();
        double ignored = 0.0;
        legs.sample(i * kCycle, reference[j], speed[j], ignored);
        if (!cycle(reference, speed, record)) return false;
        // The EGM layer's motion of what was sent, against the measured joints: the excited one
        // and those its motion loads.
        const bool beyond = ((measured_ - watch.model.position()).cwiseAbs() - watch.abort_error).maxCoeff() > 0.0;
        watch.model.add_reference(record->back().time, reference, speed);
        for (int k = 0; k < 4; ++k) watch.model.step(record->back().time + k * kCycle / 4, kCycle / 4);
        if (!beyond) continue;
        // The drives cannot follow: bring the arm to rest from where it is and how it moves (by
        // the last two feedbacks), at the last level they followed. Not the reference: in a turn
        // the arm, overshooting, moves the other way, and braking the reference would pull the
        // two further apart.
        watch.aborted = true;
        const otg::AxisLimits lim{cell_.limits().velocity[j], watch.safe_acceleration,
                                  kExcitationJerkRatio * watch.safe_acceleration};
        const std::size_t n = record->size();
        const double moving = n >= 2 ? (measured_[j] - (*record)[n - 2].measured[j]) / kCycle : 0.0;
        otg::JointProfile brake;
        const double stop = brake_to_rest({measured_[j], moving, 0.0}, lim, brake);
        if (std::isnan(stop)) {
            error_ = "no brake for joint " + std::to_string(j + 1);
            return false;
        }
        for (int b = 1; b <= static_cast<int>(std::ceil(brake.duration / kCycle)); ++b) {
            JointVector qb = reference, vb = JointVector::Zero();
            double ab = 0.0;
            brake.sample(b * kCycle, qb[j], vb[j], ab);
            if (!cycle(qb, vb, record)) return false;
        }
        watch.stopped_at = reference;
        watch.stopped_at[j] = stop;
        return true;
    }
    return true;
}

bool LimitsSession::excursion(int joint, int pose, const JointVector& q, double acceleration, int direction,
                              double safe_acceleration, Excursion& out) {
    out = Excursion{};
    out.joint = joint;
    out.pose = pose;
    out.acceleration = acceleration;
    out.jerk = kExcitationJerkRatio * acceleration;
    out.amplitude = direction * kExcitationAmplitude;
    out.tolerance = joint_tolerance(cell_, q, joint);
    ExcursionLegs legs;
    if (!plan_excursion(q[joint], out.amplitude, cell_.limits().velocity[joint], acceleration, legs)) {
        error_ = format("no excursion of joint %.0f reaches %.1f rad/s^2", joint + 1, acceleration);
        return false;
    }
    out.turns = legs.turns;
    sim::EgmMotionConfig watched = egm_;
    watched.lag = lag_estimate_;
    JointVector abort_error;
    for (int j = 0; j < kJointCount; ++j) abort_error[j] = kAbortTolerances * joint_tolerance(cell_, q, j);
    Watch watch{joint, abort_error, safe_acceleration, sim::EgmMotion(watched, measured_)};
    bool ok = stream_excursion(legs, q, &out.samples, watch);
    out.aborted = watch.aborted;
    if (ok && watch.aborted) {
        ok = hold(watch.stopped_at, kRestBetween, &out.samples) &&
             stream_rest_to_rest(watch.stopped_at, q, kPoseScale, kPoseAcceleration,
                                 kExcitationJerkRatio * kPoseAcceleration, &out.samples);
    }
    ok = ok && hold(q, kRestBetween, &out.samples);
    analyse_excursion(out, egm_, kCycle);
    if (out.aborted) out.passed = false;
    if (out.passed) lag_estimate_ = out.lag;
    if (on_excursion) on_excursion(out);
    return ok;
}

std::string LimitsSession::sweep_problem(const JointVector& pose, int joint, int direction) const {
    const JointLimits& lim = cell_.limits();
    char text[300];
    const double end = pose[joint] + direction * kExcitationAmplitude;
    if (end < lim.lower[joint] || end > lim.upper[joint]) {
        std::snprintf(text, sizeof text, "joint %d to %.4f rad leaves its limits %.4f .. %.4f rad", joint + 1, end,
                      lim.lower[joint], lim.upper[joint]);
        return text;
    }
    // The sweep against the cell's collision model (its margins included).
    for (double x = 0.0; x <= kExcitationAmplitude + 1e-9; x += 0.02) {
        JointVector q = pose;
        q[joint] += direction * x;
        Eigen::Isometry3d frames[kArmFrameCount];
        forward_links(cell_.geometry(), q, frames);
        const ClosestPair c = cell_.collision->closest_pair_arm(frames);
        if (!c.colliding()) continue;
        std::snprintf(text, sizeof text, "joint %d %+.2f rad from it collides (%s)", joint + 1, direction * x,
                      cell_.collision->describe(c).c_str());
        return text;
    }
    return "";
}

std::string LimitsSession::plan_directions(const LimitsPlan& plan) {
    const JointLimits& lim = cell_.limits();
    direction_.assign(poses_.size() * kJointCount, 0);
    for (const int p : plan.poses) {
        const ExcitationPose& pose = poses_[static_cast<std::size_t>(p)];
        if (!lim.contains(pose.q)) return "pose '" + pose.name + "' is out of reach: outside the joint limits";
        for (const int j : plan.joints) {
            const std::string up = sweep_problem(pose.q, j, 1);
            const std::string down = up.empty() ? up : sweep_problem(pose.q, j, -1);
            if (!up.empty() && !down.empty()) {
                return "pose '" + pose.name + "' is out of reach for the excitation: " + up + ", and " + down;
            }
            direction_[static_cast<std::size_t>(p * kJointCount + j)] = up.empty() ? 1 : -1;
        }
    }
    return "";
}

LimitsResult LimitsSession::run(const LimitsPlan& plan) {
    LimitsResult result;
    if (const std::string reach = plan_directions(plan); !reach.empty()) {
        result.error = reach + "; nothing moved";
        return result;
    }
    for (const int j : plan.joints) {
        JointResult jr;
        jr.joint = j;
        jr.per_pose.assign(plan.poses.size(), -1.0);  // not measured yet
        jr.capped_at.assign(plan.poses.size(), false);
        result.joints.push_back(jr);
    }
    // What every joint measured at every pose counts, also when the session stops later.
    auto conclude = [&] {
        for (JointResult& jr : result.joints) {
            const bool complete =
                std::all_of(jr.per_pose.begin(), jr.per_pose.end(), [](double a) { return a >= 0.0; });
            const auto least = std::min_element(jr.per_pose.begin(), jr.per_pose.end());
            jr.acceleration = complete ? *least : 0.0;
            jr.identified = jr.acceleration > 0.0;
            // A lower bound only if the pose that bounds the joint is one.
            jr.capped = jr.identified && jr.capped_at[static_cast<std::size_t>(least - jr.per_pose.begin())];
            if (!complete) jr.note += "not measured at every pose: not identified; ";
        }
    };
    // The first EgmRobot: hold where the arm is.
    EgmRobot first;
    if (!link_.receive(first) || !first.has_feedback || !egm_joints_to_radians(first.feedback.joints, measured_)) {
        result.error = "the robot controller does not answer (no EgmRobot with feedback joints); nothing moved";
        return result;
    }
    const JointVector start = measured_;
    JointVector at = measured_;
    link_.reply(sim::joint_reference(at, JointVector::Zero()));
    auto stop = [&](const std::string& where) {
        result.error = error_ + " during " + where + "; the arm was held at rest";
        conclude();
        return result;
    };
    for (std::size_t pi = 0; pi < plan.poses.size(); ++pi) {
        const int p = plan.poses[pi];
        const JointVector q = poses_[static_cast<std::size_t>(p)].q;
        if (!stream_rest_to_rest(at, q, kPoseScale, kPoseAcceleration, kExcitationJerkRatio * kPoseAcceleration,
                                 nullptr) ||
            !hold(q, 0.3, nullptr)) {
            return stop("the move to pose '" + poses_[static_cast<std::size_t>(p)].name + "'");
        }
        at = q;
        for (JointResult& jr : result.joints) {
            const int j = jr.joint;
            const double cap = 0.9 * excursion_reach(kExcitationAmplitude, cell_.limits().velocity[j]);
            double passed = 0.0, failed = 0.0;
            const int direction = direction_[static_cast<std::size_t>(p * kJointCount + j)];
            auto level = [&](double a) -> int {  // 1 passed, 0 failed, -1 the session stopped
                Excursion e;
                const bool ok = excursion(j, p, q, a, direction, std::max(kFirstLevel, passed), e);
                const bool pass = e.passed;
                result.excursions.push_back(std::move(e));
                if (!ok) return -1;
                return pass ? 1 : 0;
            };
            for (double a = kFirstLevel; a <= cap; a *= kLevelRatio) {
                const int r = level(a);
                if (r < 0) return stop(format("the excursions of joint %.0f at %.1f rad/s^2", j + 1, a));
                if (r == 0) {
                    failed = a;
                    break;
                }
                passed = a;
            }
            for (int k = 0; k < kRefinements && failed > 0.0 && passed > 0.0; ++k) {
                const double a = std::sqrt(passed * failed);
                const int r = level(a);
                if (r < 0) return stop(format("the excursions of joint %.0f at %.1f rad/s^2", j + 1, a));
                (r == 1 ? passed : failed) = a;
            }
            jr.per_pose[pi] = passed;
            if (passed == 0.0) {
                jr.note += "pose '" + poses_[static_cast<std::size_t>(p)].name +
                           format("': the first level (%.1f rad/s^2) already failed, the drives cannot follow it; ",
                                  kFirstLevel);
            } else if (failed == 0.0) {
                jr.capped_at[pi] = true;
                jr.note += "pose '" + poses_[static_cast<std::size_t>(p)].name +
                           format(
                               "': no level failed up to %.1f rad/s^2 (no excursion with jerk 20 x a reaches much "
                               "more within the velocity limit and 0.6 rad): a lower bound; ",
                               passed);
            }
        }
    }
    // Back where the session found the arm (home, for ParryEGM.mod's session loop).
    if (!stream_rest_to_rest(at, start, kPoseScale, kPoseAcceleration, kExcitationJerkRatio * kPoseAcceleration,
                             nullptr) ||
        !hold(start, 0.3, nullptr)) {
        return stop("the move back to the start");
    }
    std::vector<double> lags;
    for (const Excursion& e : result.excursions) lags.push_back(e.reference_lag);
    if (!lags.empty()) {
        std::nth_element(lags.begin(), lags.begin() + static_cast<std::ptrdiff_t>(lags.size() / 2), lags.end());
        result.lookahead = lags[lags.size() / 2];
    }
    conclude();
    result.ok = true;
    return result;
}

}  // namespace parry::calib
