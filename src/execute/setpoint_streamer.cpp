#include "execute/setpoint_streamer.hpp"

#include <algorithm>
#include <cmath>

namespace parry::execute {

const char* stream_phase_name(StreamPhase phase) {
    switch (phase) {
        case StreamPhase::kAtHome: return "at-home";
        case StreamPhase::kExecuting: return "executing";
        case StreamPhase::kHolding: return "holding";
        case StreamPhase::kReturning: return "returning";
        case StreamPhase::kRecovering: return "recovering";
    }
    return "unknown";
}

const char* stream_error_name(StreamError error) {
    switch (error) {
        case StreamError::kOk: return "ok";
        case StreamError::kInvalidTrajectory: return "invalid-trajectory";
        case StreamError::kNotFinite: return "not-finite";
        case StreamError::kNotFromHome: return "not-from-home";
        case StreamError::kBusy: return "busy";
        case StreamError::kNotHolding: return "not-holding";
        case StreamError::kBadTime: return "bad-time";
        case StreamError::kNoPath: return "no-path";
        case StreamError::kOffPath: return "off-path";
    }
    return "unknown";
}

SetpointStreamer::SetpointStreamer(const JointVector& home) : home_(home) { last_.position = home_; }

StreamError SetpointStreamer::start(const BsplineView& spline, double start_time) {
    if (phase_ != StreamPhase::kAtHome) return StreamError::kBusy;
    if (!spline.valid()) return StreamError::kInvalidTrajectory;
    if (!std::isfinite(spline.duration)) return StreamError::kNotFinite;
    for (int i = 0; i < spline.count; ++i)
        for (int j = 0; j < kJointCount; ++j) points_[i][j] = spline.points[i][j];
    degree_ = spline.degree;
    count_ = spline.count;
    duration_ = spline.duration;
    return check_and_begin(start_time);
}

StreamError SetpointStreamer::start(const table::TrajectoryRecord& record, const table::ControlPoint* points,
                                    double start_time) {
    if (phase_ != StreamPhase::kAtHome) return StreamError::kBusy;
    const int degree = record.degree;
    const int count = record.control_point_count;
    if (points == nullptr || degree < 1 || degree > kMaxSplineDegree || count < degree + 1 ||
        count > kMaxSplineControlPoints || !(record.duration > 0.0))
        return StreamError::kInvalidTrajectory;
    if (!std::isfinite(record.duration)) return StreamError::kNotFinite;
    for (int i = 0; i < count; ++i)
        for (int j = 0; j < kJointCount; ++j) points_[i][j] = points[i].q[j];
    degree_ = degree;
    count_ = count;
    duration_ = record.duration;
    return check_and_begin(start_time);
}

StreamError SetpointStreamer::check_and_begin(double start_time) {
    if (!std::isfinite(start_time)) return StreamError::kNotFinite;
    for (int i = 0; i < count_; ++i)
        for (int j = 0; j < kJointCount; ++j)
            if (!std::isfinite(points_[i][j])) return StreamError::kNotFinite;
    for (int j = 0; j < kJointCount; ++j)
        if (!(std::abs(points_[0][j] - home_[j]) <= kHomeTolerance)) return StreamError::kNotFromHome;
    start_time_ = start_time;
    phase_ = StreamPhase::kExecuting;
    return StreamError::kOk;
}

StreamError SetpointStreamer::start_return(double now) {
    if (!std::isfinite(now)) return StreamError::kBadTime;
    if (phase_ != StreamPhase::kHolding) return StreamError::kNotHolding;
    return_time_ = now;
    phase_ = StreamPhase::kReturning;
    return StreamError::kOk;
}

JointVector SetpointStreamer::goal() const {
    if (count_ == 0) return home_;
    JointVector g;
    for (int j = 0; j < kJointCount; ++j) g[j] = points_[count_ - 1][j];
    return g;
}

StreamError SetpointStreamer::start_recovery(const JointVector& measured, double now) {
    if (!std::isfinite(now)) return StreamError::kBadTime;
    if (phase_ == StreamPhase::kAtHome || count_ == 0) {
        // Home by the command, not yet by the arm (a fault while it settled there): the offset
        // fades out as from a path of length zero.
        if (!measured.allFinite() || !((measured - home_).cwiseAbs().maxCoeff() <= kOffPathTolerance)) {
            return StreamError::kNoPath;
        }
        recovery_along_path_ = false;
        recovery_from_ = 0.0;
        recovery_offset_ = measured - home_;
        recovery_duration_ = kRecoveryMinTime;
        return_time_ = now;
        phase_ = StreamPhase::kRecovering;
        return StreamError::kOk;
    }
    // The nearest path point (max-norm): a dense scan, then a golden-section refinement around
    // the best sample. Bounded work (kScan + kRefine evaluations), run once per recovery.
    constexpr int kScan = 256;
    constexpr int kRefine = 40;
    const BsplineView view = trajectory();
    auto distance = [&](double s) { return (evaluate(view, s, 0) - measured).cwiseAbs().maxCoeff(); };
    double best_s = 0.0;
    double best_d = distance(0.0);
    for (int i = 1; i <= kScan; ++i) {
        const double s = duration_ * i / kScan;
        const double d = distance(s);
        if (d < best_d) {
            best_d = d;
            best_s = s;
        }
    }
    double lo = std::max(0.0, best_s - duration_ / kScan);
    double hi = std::min(duration_, best_s + duration_ / kScan);
    constexpr double kGolden = 0.6180339887498949;
    for (int i = 0; i < kRefine; ++i) {
        const double a = hi - kGolden * (hi - lo);
        const double b = lo + kGolden * (hi - lo);
        if (distance(a) < distance(b))
            hi = b;
        else
            lo = a;
    }
    const double refined = 0.5 * (lo + hi);
    if (distance(refined) < best_d) {
        best_s = refined;
        best_d = distance(refined);
    }
    if (!(best_d <= kOffPathTolerance)) return StreamError::kOffPath;
    recovery_along_path_ = true;
    recovery_from_ = best_s;
    recovery_offset_ = measured - evaluate(view, best_s, 0);
    // Quintic smoothstep: peak rate 15/8 · s*/D.
    recovery_duration_ = std::max(kRecoveryMinTime, 1.875 * best_s / kRecoverySpeed);
    return_time_ = now;
    phase_ = StreamPhase::kRecovering;
    return StreamError::kOk;
}

void SetpointStreamer::reset_home() {
    phase_ = StreamPhase::kAtHome;
    last_ = Setpoint{};
    last_.position = home_;
}

Setpoint SetpointStreamer::at(double now) {
    if (!std::isfinite(now)) return last_;
    const BsplineView view = trajectory();
    Setpoint out;
    switch (phase_) {
        case StreamPhase::kAtHome: out.position = home_; break;
        case StreamPhase::kExecuting: {
            const double t = now - start_time_;
            if (t >= duration_) {
                phase_ = StreamPhase::kHolding;
                out.position = goal();
            } else {
                const double tc = std::max(t, 0.0);
                out.position = evaluate(view, tc, 0);
                out.velocity = evaluate(view, tc, 1);
            }
            break;
        }
        case StreamPhase::kHolding: out.position = goal(); break;
        case StreamPhase::kReturning: {
            const double t = now - return_time_;
            if (t >= duration_) {
                phase_ = StreamPhase::kAtHome;
                out.position = home_;
            } else {
                const double tc = duration_ - std::max(t, 0.0);
                out.position = evaluate(view, tc, 0);
                out.velocity = -evaluate(view, tc, 1);
            }
            break;
        }
        case StreamPhase::kRecovering: {
            const double tau = (now - return_time_) / recovery_duration_;
            if (tau >= 1.0) {
                phase_ = StreamPhase::kAtHome;
                out.position = home_;
            } else {
                const double x = std::max(tau, 0.0);
                const double smooth = x * x * x * (10.0 + x * (-15.0 + 6.0 * x));
                const double rate = 30.0 * x * x * (1.0 - x) * (1.0 - x) / recovery_duration_;  // d smooth / dt
                const double sigma = recovery_from_ * (1.0 - smooth);
                out.position =
                    (recovery_along_path_ ? evaluate(view, sigma, 0) : home_) + (1.0 - smooth) * recovery_offset_;
                out.velocity = -rate * recovery_offset_;
                if (recovery_along_path_) out.velocity -= recovery_from_ * rate * evaluate(view, sigma, 1);
            }
            break;
        }
    }
    last_ = out;
    return out;
}

}  // namespace parry::execute
