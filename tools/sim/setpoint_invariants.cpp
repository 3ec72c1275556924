#include "sim/setpoint_invariants.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

namespace parry::sim {

namespace {
constexpr double kRadPerDeg = std::numbers::pi / 180.0;
// The EGM boundary carries degrees as doubles: rad -> deg -> rad costs a few ulps.
constexpr double kTolerance = 1e-9;
}  // namespace

void SetpointInvariants::set_forbidden(bool forbidden) {
    if (forbidden && !forbidden_) grace_left_ = grace_;
    forbidden_ = forbidden;
}

void SetpointInvariants::note_feedback(const EgmValues& joints_deg) {
    if (joints_deg.count != kJointCount) return;
    double* slot = feedback_deg_[feedback_count_ % kFeedbackHistory];
    for (int j = 0; j < kJointCount; ++j) slot[j] = joints_deg.values[j];
    ++feedback_count_;
}

void SetpointInvariants::violation(std::uint64_t& counter, const std::string& what) {
    ++counter;
    if (first_.empty()) first_ = "reply " + std::to_string(counts_.checked) + ": " + what;
}

void SetpointInvariants::check(const EgmSensor& reply) {
    ++counts_.checked;
    const bool complete = reply.has_planned && reply.planned.has_joints && reply.planned.joints.count == kJointCount &&
                          reply.has_speed_ref && reply.speed_ref.has_joints &&
                          reply.speed_ref.joints.count == kJointCount;
    if (!complete) {
        violation(counts_.not_finite, "not six planned joints and six speed references");
        return;
    }
    double q[kJointCount], v[kJointCount];
    for (int j = 0; j < kJointCount; ++j) {
        q[j] = reply.planned.joints.values[j] * kRadPerDeg;
        v[j] = reply.speed_ref.joints.values[j] * kRadPerDeg;
        if (!std::isfinite(q[j]) || !std::isfinite(v[j])) {
            violation(counts_.not_finite, "joint " + std::to_string(j + 1) + " not finite");
            return;
        }
    }
    char what[160];
    for (int j = 0; j < kJointCount; ++j) {
        if (q[j] < limits_.lower[j] - kTolerance || q[j] > limits_.upper[j] + kTolerance ||
            std::abs(v[j]) > limits_.velocity[j] + kTolerance) {
            std::snprintf(what, sizeof what, "joint %d at %.6f rad, %.6f rad/s: outside its limits", j + 1, q[j], v[j]);
            violation(counts_.outside_limits, what);
            break;
        }
    }
    bool hold = true;
    for (int j = 0; j < kJointCount; ++j) hold = hold && reply.speed_ref.joints.values[j] == 0.0;
    if (hold) {
        bool at_feedback = have_previous_;
        for (int j = 0; j < kJointCount; ++j)
            at_feedback = at_feedback && std::abs(q[j] - previous_q_[j]) <= kTolerance;
        for (int k = 0; k < std::min(feedback_count_, kFeedbackHistory) && !at_feedback; ++k) {
            bool same = true;
            for (int j = 0; j < kJointCount; ++j)
                same = same && std::abs(feedback_deg_[k][j] - reply.planned.joints.values[j]) <= 1e-7;
            at_feedback = same;
        }
        hold = at_feedback;
    }
    if (hold) ++counts_.holds;
    const std::uint32_t tm = reply.has_header && reply.header.has_tm ? reply.header.tm : previous_tm_;
    if (have_previous_ && !hold) {
        // The robot applies one setpoint per 4 ms cycle, however close together two replies came
        // (tm counts whole ms: one more for its rounding).
        const double dt = (std::max(static_cast<double>(tm - previous_tm_), 4.0) + 1.0) * 1e-3;
        for (int j = 0; j < kJointCount; ++j) {
            const double dq = std::abs(q[j] - previous_q_[j]);
            const double dv = std::abs(v[j] - previous_v_[j]);
            if (dq > limits_.velocity[j] * dt + kTolerance) {
                std::snprintf(what, sizeof what, "joint %d moved %.6f rad in %.4f s (limit %.3f rad/s)", j + 1, dq, dt,
                              limits_.velocity[j]);
                violation(counts_.too_fast, what);
                break;
            }
            if (dv > limits_.acceleration[j] * dt + kTolerance) {
                std::snprintf(what, sizeof what, "joint %d speed changed %.6f rad/s in %.4f s (limit %.3f rad/s^2)",
                              j + 1, dv, dt, limits_.acceleration[j]);
                violation(counts_.too_hard, what);
                break;
            }
        }
    }
    if (have_previous_) {
        if (forbidden_ && grace_left_ > 0) {
            --grace_left_;
        } else if (forbidden_) {
            for (int j = 0; j < kJointCount; ++j) {
                if (std::abs(q[j] - previous_q_[j]) > kTolerance) {
                    std::snprintf(what, sizeof what, "joint %d moved %.9f rad while motion was not permitted", j + 1,
                                  q[j] - previous_q_[j]);
                    violation(counts_.moved_forbidden, what);
                    break;
                }
            }
        }
    }
    for (int j = 0; j < kJointCount; ++j) {
        previous_q_[j] = q[j];
        previous_v_[j] = v[j];
    }
    previous_tm_ = tm;
    have_previous_ = true;
}

}  // namespace parry::sim
