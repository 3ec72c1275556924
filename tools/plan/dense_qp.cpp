#include "plan/dense_qp.hpp"

#include <Eigen/Cholesky>

namespace parry::plan {

DenseQp::DenseQp(const Eigen::MatrixXd& H, const Eigen::MatrixXd& A, double rho, double sigma)
    : H_(H), A_(A), rho_(rho), sigma_(sigma) {
    row_scale_.resize(A.rows());
    for (Eigen::Index r = 0; r < A.rows(); ++r) {
        const double norm = A.row(r).norm();
        row_scale_[r] = norm > 0.0 ? 1.0 / norm : 1.0;
        A_.row(r) *= row_scale_[r];
    }
    const Eigen::Index n = H.rows();
    const Eigen::LLT<Eigen::MatrixXd> kkt(H_ + sigma_ * Eigen::MatrixXd::Identity(n, n) + rho_ * A_.transpose() * A_);
    kkt_inverse_ = kkt.solve(Eigen::MatrixXd::Identity(n, n));
    kkt_inverse_At_ = kkt_inverse_ * A_.transpose();
}

DenseQp::State DenseQp::start_at(const Eigen::VectorXd& x) const {
    return State{x, A_ * x, Eigen::VectorXd::Zero(A_.rows())};
}

double DenseQp::solve(State& s, const Eigen::VectorXd& f, const Eigen::VectorXd& lower, const Eigen::VectorXd& upper,
                      int max_iterations, double tolerance) const {
    constexpr double kRelaxation = 1.6;  // OSQP's default over-relaxation
    const Eigen::VectorXd l = lower.cwiseProduct(row_scale_);
    const Eigen::VectorXd u = upper.cwiseProduct(row_scale_);
    auto primal_residual = [&] {
        const Eigen::VectorXd ax = A_ * s.x;
        return (ax - ax.cwiseMax(l).cwiseMin(u)).lpNorm<Eigen::Infinity>();
    };
    Eigen::VectorXd x_tilde, z_relaxed, z_next;
    const Eigen::VectorXd kkt_f = kkt_inverse_ * f;
    for (int k = 0; k < max_iterations; ++k) {
        x_tilde.noalias() = sigma_ * (kkt_inverse_ * s.x);
        x_tilde -= kkt_f;
        x_tilde.noalias() += kkt_inverse_At_ * (rho_ * s.z - s.y);
        z_relaxed = kRelaxation * (A_ * x_tilde) + (1.0 - kRelaxation) * s.z;
        s.x = kRelaxation * x_tilde + (1.0 - kRelaxation) * s.x;
        z_next = (z_relaxed + s.y / rho_).cwiseMax(l).cwiseMin(u);
        s.y += rho_ * (z_relaxed - z_next);
        const double dual_change = rho_ * (z_next - s.z).lpNorm<Eigen::Infinity>();
        s.z = z_next;
        if ((k + 1) % 10 == 0 && dual_change < tolerance && primal_residual() < tolerance) break;
    }
    return primal_residual();
}

}  // namespace parry::plan
