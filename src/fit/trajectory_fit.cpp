#include "fit/trajectory_fit.hpp"

#include <cmath>

namespace parry::fit {

namespace {

constexpr int kK = 6;  // index of k in theta
// Beyond these the estimate is no flight a person can launch: start over.
constexpr double kMaxSpeed = 100.0;  // m/s
constexpr double kMaxDrag = 1.0;     // 1/m

[[nodiscard]] bool finite(const Eigen::Matrix3d& m) { return m.allFinite(); }

}  // namespace

const char* fit_status_name(FitStatus status) {
    switch (status) {
        case FitStatus::kOk: return "ok";
        case FitStatus::kTooFewObservations: return "too-few-observations";
        case FitStatus::kSingular: return "singular";
        case FitStatus::kDiverged: return "diverged";
    }
    return "?";
}

const char* add_status_name(AddStatus status) {
    switch (status) {
        case AddStatus::kAdded: return "added";
        case AddStatus::kNotFinite: return "not-finite";
        case AddStatus::kTimeNotIncreasing: return "time-not-increasing";
        case AddStatus::kCovarianceNotPositive: return "covariance-not-positive";
    }
    return "?";
}

Eigen::Vector3d gravity_in_base(const RobotConfig& robot) {
    return robot.T_world_base().linear().transpose() * Eigen::Vector3d(0.0, 0.0, -9.81);
}

TrajectoryFitter::TrajectoryFitter(const PerceptionConfig& config, const Eigen::Vector3d& gravity_base)
    : config_(config), gravity_(gravity_base) {}

void TrajectoryFitter::reset() {
    first_ = 0;
    count_ = 0;
    have_estimate_ = false;
}

AddStatus TrajectoryFitter::add(const Observation& observation) {
    if (!std::isfinite(observation.t) || !observation.p.allFinite() || !finite(observation.covariance)) {
        return AddStatus::kNotFinite;
    }
    if (count_ > 0 && !(observation.t > at(count_ - 1).t)) return AddStatus::kTimeNotIncreasing;
    const Eigen::Matrix3d& c = observation.covariance;
    if (!c.isApprox(c.transpose(), 1e-9)) return AddStatus::kCovarianceNotPositive;
    const Eigen::LLT<Eigen::Matrix3d> llt(c);
    if (llt.info() != Eigen::Success) return AddStatus::kCovarianceNotPositive;
    const Eigen::Matrix3d information = llt.solve(Eigen::Matrix3d::Identity());
    if (!finite(information)) return AddStatus::kCovarianceNotPositive;

    if (count_ == kCapacity) {
        first_ = (first_ + 1) % kCapacity;
        --count_;
    }
    Stored& slot = window_[(first_ + count_) % kCapacity];
    slot.t = observation.t;
    slot.p = observation.p;
    slot.covariance = c;
    slot.information = information;
    ++count_;
    return AddStatus::kAdded;
}

Observation TrajectoryFitter::observation(int i) const {
    const Stored& s = at(i);
    return Observation{s.t, s.p, s.covariance};
}

double TrajectoryFitter::robust_weight(double squared_residual) const {
    const double c = config_.robust_scale;
    if (config_.robust_loss == RobustLoss::kCauchy) return 1.0 / (1.0 + squared_residual / (c * c));
    const double r = std::sqrt(squared_residual);
    return r <= c ? 1.0 : c / r;
}

void TrajectoryFitter::start_estimate(TrajectoryEstimate& out) const {
    out = TrajectoryEstimate{};
    out.gravity = gravity_;
    out.observations = count_;
    out.t_ref = count_ > 0 ? at(0).t : 0.0;
}

// p_i = p0 + tau_i v0 + g tau_i^2 / 2 is linear in (p0, v0): one 6x6 solve.
FitStatus TrajectoryFitter::fit_linear(LinearWeights weights, TrajectoryEstimate& out) const {
    start_estimate(out);
    using Matrix6d = Eigen::Matrix<double, 6, 6>;
    using Vector6d = Eigen::Matrix<double, 6, 1>;
    Matrix6d normal = Matrix6d::Zero();
    Matrix6d meat = Matrix6d::Zero();  // sum A^T W C W A: the observations' spread through the weights
    Vector6d rhs = Vector6d::Zero();
    Eigen::Matrix<double, 3, 6> a;
    a.leftCols<3>().setIdentity();
    for (int i = 0; i < count_; ++i) {
        const Stored& s = at(i);
        const double tau = s.t - out.t_ref;
        a.rightCols<3>() = tau * Eigen::Matrix3d::Identity();
        const Eigen::Vector3d y = s.p - 0.5 * tau * tau * gravity_;
        const Eigen::Matrix3d w = weights == LinearWeights::kInformation ? s.information : Eigen::Matrix3d::Identity();
        const Eigen::Matrix<double, 3, 6> wa = w * a;
        normal.noalias() += a.transpose() * wa;
        rhs.noalias() += wa.transpose() * y;
        if (weights == LinearWeights::kUniform) meat.noalias() += a.transpose() * s.covariance * a;
    }
    const Eigen::LDLT<Matrix6d> ldlt(normal);
    if (ldlt.info() != Eigen::Success || !ldlt.isPositive() ||
        !(ldlt.vectorD().minCoeff() > 1e-12 * ldlt.vectorD().maxCoeff())) {
        out.status = FitStatus::kSingular;
        return out.status;
    }
    const Vector6d x = ldlt.solve(rhs);
    const Matrix6d inverse = ldlt.solve(Matrix6d::Identity());
    out.start.p = x.head<3>();
    out.start.v = x.tail<3>();
    out.covariance.topLeftCorner<6, 6>() =
        weights == LinearWeights::kInformation ? inverse : Matrix6d(inverse * meat * inverse);
    double chi_square = 0.0;
    for (int i = 0; i < count_; ++i) {
        const Stored& s = at(i);
        const double tau = s.t - out.t_ref;
        const Eigen::Vector3d e = s.p - (out.start.p + tau * out.start.v + 0.5 * tau * tau * gravity_);
        chi_square += e.dot(s.information * e);
    }
    out.chi_square = chi_square;
    out.inliers = count_;
    out.status = x.allFinite() ? FitStatus::kOk : FitStatus::kSingular;
    return out.status;
}

FitStatus TrajectoryFitter::fit_paper_parabola(TrajectoryEstimate& out) const {
    if (count_ < config_.min_observations) {
        start_estimate(out);
        return out.status;
    }
    return fit_linear(LinearWeights::kUniform, out);
}

FitStatus TrajectoryFitter::fit(TrajectoryEstimate& out) {
    start_estimate(out);
    if (count_ < config_.min_observations) return out.status;
    const double t_ref = at(0).t;
    const int steps = config_.integrator_steps;

    if (!have_estimate_) {
        if (fit_linear(LinearWeights::kInformation, out) != FitStatus::kOk) return out.status;
        theta_ << out.start.p, out.start.v, config_.drag ? config_.drag_prior : 0.0;
    } else if (estimate_t_ref_ != t_ref) {
        // The window dropped its oldest observation: move the previous estimate to the new start.
        BallState s{theta_.head<3>(), theta_.segment<3>(3)};
        DragModel(gravity_, theta_[kK]).advance(t_ref - estimate_t_ref_, steps, s);
        theta_.head<3>() = s.p;
        theta_.segment<3>(3) = s.v;
    }

    const bool prior = config_.drag && config_.drag_prior_sigma > 0.0;
    const double prior_information = prior ? 1.0 / (config_.drag_prior_sigma * config_.drag_prior_sigma) : 0.0;
    ParameterMatrix normal;
    for (int iteration = 0; iteration < config_.gauss_newton_iterations; ++iteration) {
        // The normal equations block by block (residual Jacobian [I | S], S = dp/d(v0, k)),
        // summed in fixed-size blocks and assembled once.
        Eigen::Matrix3d info_sum = Eigen::Matrix3d::Zero();
        Eigen::Matrix<double, 3, 4> cross_sum = Eigen::Matrix<double, 3, 4>::Zero();
        Eigen::Matrix4d sens_sum = Eigen::Matrix4d::Zero();
        Eigen::Vector3d rhs_p = Eigen::Vector3d::Zero();
        Eigen::Vector4d rhs_s = Eigen::Vector4d::Zero();
        double chi_square = 0.0;
        int inliers = 0;
        const DragModel model(gravity_, theta_[kK]);
        BallTangent y = BallTangent::at_start(BallState{theta_.head<3>(), theta_.segment<3>(3)});
        double tau = 0.0;
        for (int i = 0; i < count_; ++i) {
            const Stored& s = at(i);
            const double tau_i = s.t - t_ref;
            if (i > 0) model.advance(tau_i - tau, steps, y);
            tau = tau_i;
            const Eigen::Vector3d e = s.p - y.x.p;
            const Eigen::Vector3d we = s.information * e;
            const double r2 = e.dot(we);
            const double w = robust_weight(r2);
            chi_square += r2;
            if (w >= 0.5) ++inliers;
            const Eigen::Matrix3d w_info = w * s.information;
            Eigen::Matrix<double, 3, 4> ws;
            ws.noalias() = w_info * y.dp_dvk;
            info_sum += w_info;
            cross_sum += ws;
            // S^T copied to column-major first: the 4x3 x 3x4 product then vectorises.
            const Eigen::Matrix<double, 4, 3> st = y.dp_dvk.transpose();
            sens_sum.noalias() += st * ws;
            rhs_p += w * we;
            rhs_s.noalias() += st * (w * we);
        }
        normal.topLeftCorner<3, 3>() = info_sum;
        normal.topRightCorner<3, 4>() = cross_sum;
        normal.bottomLeftCorner<4, 3>() = cross_sum.transpose();
        normal.bottomRightCorner<4, 4>() = sens_sum;
        ParameterVector rhs;
        rhs << rhs_p, rhs_s;
        if (prior) {
            normal(kK, kK) += prior_information;
            rhs[kK] += prior_information * (config_.drag_prior - theta_[kK]);
        }
        if (!config_.drag) {
            normal.row(kK).setZero();
            normal.col(kK).setZero();
            normal(kK, kK) = 1.0;
            rhs[kK] = 0.0;
        }
        const Eigen::LDLT<ParameterMatrix> ldlt(normal);
        if (ldlt.info() != Eigen::Success || !ldlt.isPositive() ||
            !(ldlt.vectorD().minCoeff() > 1e-12 * ldlt.vectorD().maxCoeff())) {
            have_estimate_ = false;
            out.status = FitStatus::kSingular;
            return out.status;
        }
        theta_ += ldlt.solve(rhs);
        out.chi_square = chi_square;
        out.inliers = inliers;
        if (iteration + 1 == config_.gauss_newton_iterations) {
            out.covariance = ldlt.solve(ParameterMatrix::Identity());
            if (!config_.drag) out.covariance(kK, kK) = 0.0;
        }
    }
    if (!theta_.allFinite() || theta_.segment<3>(3).norm() > kMaxSpeed || std::abs(theta_[kK]) > kMaxDrag ||
        !out.covariance.allFinite()) {
        have_estimate_ = false;
        out.status = FitStatus::kDiverged;
        return out.status;
    }
    have_estimate_ = true;
    estimate_t_ref_ = t_ref;
    out.start.p = theta_.head<3>();
    out.start.v = theta_.segment<3>(3);
    out.k = theta_[kK];
    out.status = FitStatus::kOk;
    return out.status;
}

}  // namespace parry::fit
