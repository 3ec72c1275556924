#include "predict/crossing_predictor.hpp"

#include <cmath>
#include <limits>

namespace parry::predict {

namespace {

using fit::BallState;
using CrossingJacobian = Eigen::Matrix<double, 4, fit::kParameterCount>;
using fit::BallTangent;

constexpr double kEdgeSlack = 1e-9;  // m: a crossing exactly on a face edge still counts
constexpr int kRootBisections = 48;  // the step fraction to 2^-48

// Cubic Hermite interpolation on one step: value and derivative at fraction s, from the ends'
// values a, b and derivatives da, db (per unit time) over a step of length h.
template <typename M>
M hermite(const M& a, const M& da, const M& b, const M& db, double h, double s) {
    const double s2 = s * s, s3 = s2 * s;
    return (2 * s3 - 3 * s2 + 1) * a + (s3 - 2 * s2 + s) * h * da + (-2 * s3 + 3 * s2) * b + (s3 - s2) * h * db;
}
template <typename M>
M hermite_slope(const M& a, const M& da, const M& b, const M& db, double h, double s) {
    const double s2 = s * s;
    return ((6 * s2 - 6 * s) * a + (3 * s2 - 4 * s + 1) * h * da + (-6 * s2 + 6 * s) * b + (3 * s2 - 2 * s) * h * db) /
           h;
}

// The ends of one step in world coordinates.
struct WorldStep {
    Eigen::Vector3d pa, va, aa, pb, vb, ab;  // position, velocity, acceleration at both ends
    double h;
    [[nodiscard]] Eigen::Vector3d position(double s) const { return hermite(pa, va, pb, vb, h, s); }
    [[nodiscard]] Eigen::Vector3d velocity(double s) const { return hermite(va, aa, vb, ab, h, s); }
};

[[nodiscard]] const BallState& state_of(const BallState& x) { return x; }
[[nodiscard]] const BallState& state_of(const BallTangent& y) { return y.x; }

// The step from a to b (base frame) in world.
template <class State>
[[nodiscard]] WorldStep world_step(const fit::DragModel& model, const Eigen::Matrix3d& R, const Eigen::Vector3d& t,
                                   const State& a, const State& b, double h) {
    const BallState& xa = state_of(a);
    const BallState& xb = state_of(b);
    return WorldStep{
        R * xa.p + t, R * xa.v, R * model.acceleration(xa.v), R * xb.p + t, R * xb.v, R * model.acceleration(xb.v), h};
}

// d(point, time)/d theta of a crossing, at fraction s of the step a -> b, of a plane with normal
// n that the path crosses with `velocity` (world): the crossing time moves along the path as
// dt/dtheta = -n^T dp/dtheta / n^T v.
[[nodiscard]] CrossingJacobian crossing_jacobian(const BallTangent& a, const BallTangent& b, double h, double s,
                                                 const Eigen::Matrix3d& R, const Eigen::Vector3d& n,
                                                 const Eigen::Vector3d& velocity) {
    const fit::Sensitivity dp = hermite(a.dp_dvk, a.dv_dvk, b.dp_dvk, b.dv_dvk, h, s);
    fit::PointJacobian j;
    j.leftCols<3>() = R;
    j.rightCols<4>() = R * dp;
    const Eigen::Matrix<double, 1, fit::kParameterCount> dt = -(n.transpose() * j) / n.dot(velocity);
    CrossingJacobian out;
    out.topRows<3>() = j + velocity * dt;
    out.row(3) = dt;
    return out;
}

// Fraction s in (0, 1] at which f(s) = n.position(s) - offset changes sign from > 0 to <= 0,
// if it does; bisection on the interpolant.
[[nodiscard]] bool entering_root(const WorldStep& step, const Eigen::Vector3d& n, double offset, double& s_out) {
    if (!(n.dot(step.pa) - offset > 0.0) || !(n.dot(step.pb) - offset <= 0.0)) return false;
    double lo = 0.0, hi = 1.0;
    for (int i = 0; i < kRootBisections; ++i) {
        const double mid = 0.5 * (lo + hi);
        if (n.dot(step.position(mid)) - offset > 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    s_out = hi;
    return true;
}

// The earliest face of `box` the step enters through (fraction s, face index), if any.
[[nodiscard]] bool box_entry(const DomeGrid& box, const WorldStep& step, double& s_out, int& face_out) {
    bool found = false;
    for (int f = 0; f < kFaceCount; ++f) {
        const int a = face_axis(f);
        const Eigen::Vector3d n = face_normal(f);
        const double offset = n.dot(box.center) + box.half[a];
        double s = 0.0;
        if (!entering_root(step, n, offset, s) || (found && s >= s_out)) continue;
        const Eigen::Vector3d rel = step.position(s) - box.center;
        const int ua = face_u_axis(f), va = face_v_axis(f);
        if (std::abs(rel[ua]) > box.half[ua] + kEdgeSlack || std::abs(rel[va]) > box.half[va] + kEdgeSlack) continue;
        found = true;
        s_out = s;
        face_out = f;
    }
    return found;
}

}  // namespace

double interval_probability(double mean, double sigma, double lo, double hi) {
    if (!(sigma > 0.0)) return (mean >= lo && mean <= hi) ? 1.0 : 0.0;
    const double k = 1.0 / (sigma * std::sqrt(2.0));
    return 0.5 * (std::erfc((lo - mean) * k) - std::erfc((hi - mean) * k));
}

CrossingPredictor::CrossingPredictor(const DomeGrid& outer, const DomeGrid& inner,
                                     const Eigen::Isometry3d& T_world_base, const PerceptionConfig& config)
    : outer_(outer),
      inner_(inner),
      R_world_base_(T_world_base.linear()),
      t_world_base_(T_world_base.translation()),
      step_(config.prediction_step),
      step_count_(static_cast<int>(std::ceil(config.prediction_horizon / config.prediction_step))) {}

LocateStatus CrossingPredictor::predict(const fit::TrajectoryEstimate& estimate, CrossingPrediction& out) const {
    out = CrossingPrediction{};
    const fit::DragModel model = estimate.model();
    const Eigen::Matrix3d& R = R_world_base_;
    BallTangent a = BallTangent::at_start(estimate.start);
    const Eigen::Vector3d p_start = R * a.x.p + t_world_base_;
    if (outer_.contains(p_start)) {
        out.status = LocateStatus::kStartsInsideOuter;
        return out.status;
    }
    DomeGrid const* boxes[2] = {&outer_, &inner_};
    DomeCrossing* crossings[2] = {&out.outer, &out.inner};
    int next = 0;  // the dome looked for: outer first, then inner
    for (int i = 0; i < step_count_ && next < 2; ++i) {
        BallTangent b = a;
        model.step(step_, b);
        const WorldStep step = world_step(model, R, t_world_base_, a, b, step_);
        // Both domes may be entered within one step: look again in the same step after a hit.
        while (next < 2) {
            double s = 0.0;
            int face = -1;
            if (!box_entry(*boxes[next], step, s, face)) break;
            DomeCrossing& c = *crossings[next];
            const DomeGrid& box = *boxes[next];
            c.found = true;
            c.face = face;
            c.time = estimate.t_ref + i * step_ + s * step_;
            c.point = step.position(s);
            c.point[face_axis(face)] = box.center[face_axis(face)] + face_sign(face) * box.half[face_axis(face)];
            c.velocity = step.velocity(s);
            c.cell = box.cell_at(face, c.point);
            // Linearised uncertainty: d(point, time)/d theta at the crossing.
            const CrossingJacobian j = crossing_jacobian(a, b, step_, s, R, face_normal(face), c.velocity);
            const Eigen::Matrix4d covariance = j * estimate.covariance * j.transpose();
            c.point_covariance = covariance.topLeftCorner<3, 3>();
            c.time_sigma = std::sqrt(std::max(0.0, covariance(3, 3)));
            if (c.cell >= 0) {
                const Eigen::Vector3d lo = box.cell_point(c.cell, 0.0, 0.0);
                const Eigen::Vector3d hi = box.cell_point(c.cell, 1.0, 1.0);
                double p_out = 0.0;
                for (const int axis : {face_u_axis(face), face_v_axis(face)}) {
                    const double sigma = std::sqrt(std::max(0.0, c.point_covariance(axis, axis)));
                    p_out += 1.0 - interval_probability(c.point[axis], sigma, lo[axis], hi[axis]);
                }
                c.cell_probability = std::max(0.0, 1.0 - p_out);
            }
            ++next;
        }
        a = b;
    }
    if (!out.outer.found) {
        out.status = LocateStatus::kMissesOuter;
    } else if (!out.inner.found) {
        out.status = LocateStatus::kMissesInner;
    } else if (out.outer.cell < 0) {
        out.status = LocateStatus::kOuterFaceNotCut;
    } else if (out.inner.cell < 0) {
        out.status = LocateStatus::kInnerFaceNotCut;
    } else {
        out.status = LocateStatus::kFound;
        // Union bound over the four in-face axes of both crossings.
        out.tunnel_probability = std::max(0.0, out.outer.cell_probability + out.inner.cell_probability - 1.0);
    }
    return out.status;
}

template <class State>
bool CrossingPredictor::march_to_plane(const fit::TrajectoryEstimate& estimate, const Eigen::Vector3d& point,
                                       const Eigen::Vector3d& normal, double after, PlaneStep<State>& hit) const {
    const fit::DragModel model = estimate.model();
    const double offset = normal.dot(point);
    State a = hit.a;
    for (int i = 0; i < step_count_; ++i) {
        State b = a;
        model.step(step_, b);
        if (estimate.t_ref + (i + 1) * step_ > after) {
            const WorldStep step = world_step(model, R_world_base_, t_world_base_, a, b, step_);
            double s = 0.0;
            if (entering_root(step, normal, offset, s) && estimate.t_ref + (i + s) * step_ >= after) {
                hit.a = a;
                hit.b = b;
                hit.s = s;
                hit.time = estimate.t_ref + (i + s) * step_;
                hit.point = step.position(s);
                hit.velocity = step.velocity(s);
                return true;
            }
        }
        a = b;
    }
    return false;
}

double CrossingPredictor::plane_crossing_time(const fit::TrajectoryEstimate& estimate, const Eigen::Vector3d& point,
                                              const Eigen::Vector3d& normal, double after) const {
    PlaneStep<BallState> hit;
    hit.a = estimate.start;
    return march_to_plane(estimate, point, normal, after, hit) ? hit.time : std::numeric_limits<double>::quiet_NaN();
}

bool CrossingPredictor::plane_crossing(const fit::TrajectoryEstimate& estimate, const Eigen::Vector3d& point,
                                       const Eigen::Vector3d& normal, double after, PlaneCrossing& out) const {
    out = PlaneCrossing{};
    PlaneStep<BallTangent> hit;
    hit.a = BallTangent::at_start(estimate.start);
    if (!march_to_plane(estimate, point, normal, after, hit)) return false;
    out.found = true;
    out.time = hit.time;
    out.point = hit.point;
    out.velocity = hit.velocity;
    const CrossingJacobian j = crossing_jacobian(hit.a, hit.b, step_, hit.s, R_world_base_, normal, hit.velocity);
    out.covariance = j * estimate.covariance * j.transpose();
    return true;
}

Eigen::Vector3d CrossingPredictor::position(const fit::TrajectoryEstimate& estimate, double t) const {
    const fit::DragModel model = estimate.model();
    BallState x = estimate.start;
    int steps = 0;
    while (steps < step_count_ && estimate.t_ref + (steps + 1) * step_ <= t) {
        model.step(step_, x);
        ++steps;
    }
    const double rest = t - (estimate.t_ref + steps * step_);
    if (rest > 0.0) model.step(rest, x);
    return R_world_base_ * x.p + t_world_base_;
}

}  // namespace parry::predict
