#include "predict/aim_search.hpp"

#include <algorithm>
#include <cmath>

namespace parry::predict {

namespace {

struct Candidate {
    JointVector target;
    double ball_time;
    double slack;
};

}  // namespace

const char* aim_status_name(AimStatus status) {
    switch (status) {
        case AimStatus::kFound: return "found";
        case AimStatus::kNoWindow: return "no-window";
        case AimStatus::kNoPose: return "no-pose";
        case AimStatus::kNotCertified: return "not-certified";
    }
    return "?";
}

AimSearch::AimSearch(const ArmGeometry& geometry, const JointLimits& limits, const AimSettings& settings,
                     const execute::MotionCertifier* certifier)
    : geometry_(geometry), limits_(limits), settings_(settings), certifier_(certifier), home_position_(settings.home) {}

int AimSearch::sample_path(const fit::TrajectoryEstimate& estimate, double from, double until, Sample* out) const {
    const fit::DragModel model = estimate.model();
    fit::BallState x = estimate.start;
    double t = estimate.t_ref;
    const double h = settings_.sample_step;
    int count = 0;
    // Bounded by the prediction's own horizon: a window beyond it is not sampled.
    for (int step = 0; step < 4096 && t <= until && count < kMaxSamples; ++step) {
        if (t >= from) out[count++] = {t, x.p, x.v};
        model.step(h, x);
        t += h;
    }
    return count;
}

void AimSearch::search(const fit::TrajectoryEstimate& estimate, double from, double until, double lateral_sigma,
                       const JointVector& q, const JointVector& qd, const JointVector& qdd, double start_time,
                       Aim& out) const {
    out.status = AimStatus::kNoWindow;
    out.candidates = 0;
    out.refused = 0;
    out.certify_seconds = 0.0;
    out.start_time = start_time;
    Sample samples[kMaxSamples];
    const int count = sample_path(estimate, std::max(from, start_time), until, samples);
    if (count == 0) return;
    out.status = AimStatus::kNoPose;

    Candidate best[kCertifyAttempts];
    int kept = 0;
    IkSolutions solutions;
    otg::AxisPlan axis;
    const Eigen::Isometry3d T_now = forward_tool0(geometry_, q);
    const Eigen::Vector3d plate_now = T_now * Eigen::Vector3d(0.0, 0.0, settings_.shield_offset);
    const double shift_limit = std::max(0.0, settings_.plate_reach - kCoverSigmas * lateral_sigma);
    // Times every IK branch of a plate pose for a ball there at `ball_time`; keeps the best
    // kCertifyAttempts by slack. Joints stop being timed once a candidate cannot be kept.
    const auto consider_pose = [&](const Eigen::Isometry3d& T_base_tool0, double ball_time) {
        const int solution_count = inverse_tool0(geometry_, limits_, T_base_tool0, solutions, q[3]);
        for (int i = 0; i < solution_count; ++i) {
            JointVector target = solutions.q[i];
            target[5] = std::clamp(q[5], limits_.lower[5], limits_.upper[5]);
            ++out.candidates;
            const double needed = kept < kCertifyAttempts ? -1e9 : best[kept - 1].slack;
            const double allowed = ball_time - start_time - needed;
            double duration = 0.0;
            for (int j = 0; j < kJointCount && duration <= allowed; ++j) {
                const otg::AxisLimits lim = otg::axis_limits(limits_, j);
                double reach = otg::fastest_reach_time(target[j] - q[j], qd[j], qdd[j], lim);
                // A start outside the limits (braking) has no such bound: its time at rest.
                if (!std::isfinite(reach)) {
                    reach = otg::prepare_axis({q[j], qd[j], qdd[j]}, target[j], 0.0, lim, axis) == otg::OtgResult::kOk
                                ? axis.min_duration()
                                : 1e9;
                }
                duration = std::max(duration, reach);
            }
            const double slack = ball_time - start_time - duration;
            if (!(duration <= allowed) || !(slack > needed)) continue;
            if (certifier_ != nullptr && !certifier_->pose_clear(target)) continue;
            int at = std::min(kept, kCertifyAttempts - 1);
            while (at > 0 && best[at - 1].slack < slack) {
                best[at] = best[at - 1];
                --at;
            }
            best[at] = {target, ball_time, slack};
            kept = std::min(kept + 1, kCertifyAttempts);
        }
    };
    for (int k = 0; k < count; ++k) {
        const Sample& s = samples[k];
        const Eigen::Vector3d incoming = -s.velocity.normalized();  // the plate faces the thrower
        Eigen::Vector3d e1, e2;
        complete_frame(incoming, e1, e2);
        for (int n = 0; n < kNormals; ++n) {
            Eigen::Vector3d normal = incoming;
            if (n > 0) {
                const double phi = 2.0 * kinematics_detail::kPi * (n - 1) / (kNormals - 1);
                normal = std::cos(settings_.cone_angle) * incoming +
                         std::sin(settings_.cone_angle) * (std::cos(phi) * e1 + std::sin(phi) * e2);
            }
            Eigen::Vector3d x_axis, y_axis;
            complete_frame(normal, x_axis, y_axis);
            Eigen::Isometry3d T_base_tool0 = Eigen::Isometry3d::Identity();
            T_base_tool0.linear() << x_axis, y_axis, normal;
            // Centred on the ball, and shifted toward the plate as it is now, in the plate's plane.
            Eigen::Vector3d toward = plate_now - s.position;
            toward -= toward.dot(normal) * normal;
            const double shift = std::min(shift_limit, toward.norm());
            T_base_tool0.translation() = s.position - settings_.shield_offset * normal;
            consider_pose(T_base_tool0, s.time);
            if (shift > 1e-3) {
                T_base_tool0.translation() += shift * toward.normalized();
                consider_pose(T_base_tool0, s.time);
            }
        }
    }
    if (kept == 0) return;
    out.status = AimStatus::kNotCertified;
    const double certify_started = wall_monotonic_now();
    for (int c = 0; c < kept; ++c) {
        if (!plan_motion(q, qd, qdd, best[c].target, start_time, best[c].ball_time, out) ||
            (certifier_ != nullptr && (certifier_->certify(out.motion) != execute::Certification::kCertified ||
                                       !way_home_certified(out.motion.end())))) {
            ++out.refused;
            continue;
        }
        out.status = AimStatus::kFound;
        out.target = best[c].target;
        out.ball_time = best[c].ball_time;
        out.slack = best[c].ball_time - out.arrival;
        break;
    }
    out.certify_seconds = wall_monotonic_now() - certify_started;
}

bool AimSearch::plan_motion(const JointVector& q, const JointVector& qd, const JointVector& qdd,
                            const JointVector& target, double start_time, double ball_time, Aim& out) const {
    const JointVector rest = JointVector::Zero();
    execute::AimMotion& m = out.motion;
    m.from_table = false;
    m.has_brake = false;
    if (otg::plan(q, qd, qdd, target, rest, limits_, m.approach) != otg::OtgResult::kOk) return false;
    out.moving = false;
    out.arrival = start_time + m.approach.duration;
    const double available = ball_time - start_time - kArrivalLead;
    if (out.arrival <= ball_time || !(available > 0.0)) return true;  // at rest in time, or late either way
    // Moving: per joint the arrival velocity of its fastest arrival with the acceleration back at
    // zero (from rest: accelerate only, over exactly its distance), scaled down until it re-times to
    // `available`; zero (arrive at rest) re-times whenever the rest move is fast enough.
    otg::AxisPlan axis;
    bool ok = true;
    for (int j = 0; j < kJointCount && ok; ++j) {
        const otg::AxisLimits lim = otg::axis_limits(limits_, j);
        const double d = std::abs(target[j] - q[j]), A = lim.acceleration, J = lim.jerk;
        // Inverse of the accelerate-only distance v sqrt(v / J) (no acceleration hold) or
        // v (v / A + A / J) / 2.
        double v = std::cbrt(d * d * J);
        if (v > A * A / J) v = 0.5 * A * (-A / J + std::sqrt(A * A / (J * J) + 8.0 * d / A));
        v = std::copysign(std::min(v, lim.velocity), target[j] - q[j]);
        ok = false;
        for (const double scale : {1.0, 0.75, 0.5, 0.25, 0.0}) {
            ok = otg::prepare_axis({q[j], qd[j], qdd[j]}, target[j], scale * v, lim, axis) == otg::OtgResult::kOk &&
                 axis.min_duration() <= available &&
                 otg::retime_axis(axis, available, m.approach.joints[j]) == otg::OtgResult::kOk;
            if (ok) break;
        }
    }
    if (ok) {
        m.approach.duration = available;
        for (otg::JointProfile& p : m.approach.joints) p.duration = available;
        // The brake: time-optimal to rest from the pose at the arrival velocity, inside the limits,
        // from where the approach's segments end (JointProfile::end_state), so the two join
        // without a step the safety filter's jerk rule would see.
        JointVector at, v, a;
        for (int j = 0; j < kJointCount; ++j) m.approach.joints[j].end_state(at[j], v[j], a[j]);
        JointVector stop;
        for (int j = 0; j < kJointCount; ++j) {
            const double A = limits_.acceleration[j], J = limits_.jerk[j], s = std::abs(v[j]);
            const double distance = s >= A * A / J ? 0.5 * s * (s / A + A / J) : s * std::sqrt(s / J);
            stop[j] = at[j] + (v[j] >= 0.0 ? distance : -distance);
        }
        if (limits_.contains(stop) && otg::plan(at, v, a, stop, rest, limits_, m.brake) == otg::OtgResult::kOk) {
            m.has_brake = true;
            out.moving = true;
            out.arrival = start_time + available;
            return true;
        }
    }
    // No moving arrival fits: the late rest motion, for its (negative) slack.
    m.has_brake = false;
    return otg::plan(q, qd, qdd, target, rest, limits_, m.approach) == otg::OtgResult::kOk;
}

bool AimSearch::way_home_certified(const JointVector& from) const {
    const JointVector rest = JointVector::Zero();
    home_.from_table = false;
    home_.has_brake = false;
    return otg::plan(from, rest, rest, home_position_, rest, limits_, home_.approach) == otg::OtgResult::kOk &&
           certifier_->certify(home_) == execute::Certification::kCertified;
}

PlateCheck AimSearch::check_plate(const fit::TrajectoryEstimate& estimate, double from, double until,
                                  const JointVector& q) const {
    PlateCheck check;
    Sample samples[kMaxSamples];
    const int count = sample_path(estimate, from, until, samples);
    const Eigen::Isometry3d T = forward_tool0(geometry_, q);
    const Eigen::Vector3d normal = T.linear().col(2);
    const Eigen::Vector3d center = T * Eigen::Vector3d(0.0, 0.0, settings_.shield_offset);
    for (int k = 1; k < count; ++k) {
        const double before = normal.dot(samples[k - 1].position - center);
        const double after = normal.dot(samples[k].position - center);
        if (!(before > 0.0 && after <= 0.0)) continue;
        const double f = before / (before - after);
        const Eigen::Vector3d at = (1.0 - f) * samples[k - 1].position + f * samples[k].position;
        const Eigen::Vector3d offset = at - center;
        check.stops = (offset - offset.dot(normal) * normal).norm() <= settings_.plate_reach;
        check.ball_time = (1.0 - f) * samples[k - 1].time + f * samples[k].time;
        return check;
    }
    return check;
}

}  // namespace parry::predict
