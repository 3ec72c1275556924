#pragma once
// A small dense convex QP:  minimise 1/2 x'Hx + f'x  subject to  lower <= A x <= upper
// (equality rows have lower == upper), solved by ADMM in the operator-splitting form of OSQP
// (Stellato et al., "OSQP: an operator splitting solver for quadratic programs", 2020), written
// from the paper.
//
// Why our own and not NLopt/Ipopt: the trajectory optimiser solves thousands of tiny problems
// per tunnel (one per joint, <= 48 variables) that share one constraint matrix across the six
// joints and across every step of the duration search; only the bounds change. ADMM factors
// H + sigma I + rho A'A once per matrix and then costs two matrix-vector products per
// iteration, warm-started from the previous solve. A general NLP solver (NLopt SLQP, Ipopt)
// would rebuild and refactor per call and cost ~100x more. ADMM is only moderately accurate,
// which is fine here: every result the planner keeps is re-verified exactly (convex-hull
// bounds), so the solver only has to propose good points, never to certify them.
#include <Eigen/Core>

namespace parry::plan {

class DenseQp {
public:
    // Rows of A are scaled to unit norm inside (the bounds with them), so badly scaled rows
    // (B-spline derivatives of high order grow like n^k) do not slow ADMM down.
    DenseQp(const Eigen::MatrixXd& H, const Eigen::MatrixXd& A, double rho = 1.0, double sigma = 1e-6);

    // The iterate (x, z = A x, dual y). One per independent problem sharing this matrix; a
    // solve continues from it, so the previous solve's state is the next one's warm start.
    struct State {
        Eigen::VectorXd x, z, y;
    };
    [[nodiscard]] State start_at(const Eigen::VectorXd& x) const;

    // Iterates until the scaled primal residual and the dual change are below `tolerance` (or
    // max_iterations) and returns the scaled primal residual: the largest row violation.
    double solve(State& state, const Eigen::VectorXd& f, const Eigen::VectorXd& lower, const Eigen::VectorXd& upper,
                 int max_iterations, double tolerance) const;

    [[nodiscard]] int variables() const { return static_cast<int>(H_.rows()); }
    [[nodiscard]] int constraints() const { return static_cast<int>(A_.rows()); }

private:
    Eigen::MatrixXd H_;
    Eigen::MatrixXd A_;          // row-scaled
    Eigen::VectorXd row_scale_;  // A_ = diag(row_scale_) * A
    // (H + sigma I + rho A'A)^-1, and times A': the x-update as two dense products (faster than
    // triangular solves at these sizes).
    Eigen::MatrixXd kkt_inverse_;
    Eigen::MatrixXd kkt_inverse_At_;
    double rho_ = 1.0;
    double sigma_ = 1e-6;
};

}  // namespace parry::plan
