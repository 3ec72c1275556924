#pragma once
// The ball's equation of motion with quadratic air drag, p'' = g - k |p'| p', and its fixed-step
// RK4 integration together with the variational equations, i.e. the sensitivities of the state
// to the fit parameters theta = (p0, v0, k) (the v0 ones to second order: see step()). Shared by
// the fit (residual Jacobians) and the prediction (crossing covariances), so both linearise the
// same way.
//
// The dynamics do not depend on position, so d(p, v)/d(p0) is (I, 0) at every time: only the
// four columns d/d(v0, k) are integrated (a quarter of the work of a full 6x7 tangent).
#include <Eigen/Core>
#include <cmath>

namespace parry::fit {

inline constexpr int kParameterCount = 7;  // p0 (3), v0 (3), k
using ParameterVector = Eigen::Matrix<double, kParameterCount, 1>;
using ParameterMatrix = Eigen::Matrix<double, kParameterCount, kParameterCount>;
using Sensitivity = Eigen::Matrix<double, 3, 4>;  // columns: d/dv0 (3), d/dk
using PointJacobian = Eigen::Matrix<double, 3, kParameterCount>;

struct BallState {
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    Eigen::Vector3d v = Eigen::Vector3d::Zero();
};

// A state with its sensitivities: dp_dvk = d p / d(v0, k), dv_dvk = d v / d(v0, k).
struct BallTangent {
    BallState x;
    Sensitivity dp_dvk = Sensitivity::Zero();
    Sensitivity dv_dvk = Sensitivity::Zero();

    // At the reference time itself: p = p0, v = v0.
    [[nodiscard]] static BallTangent at_start(const BallState& start) {
        BallTangent t;
        t.x = start;
        t.dv_dvk.leftCols<3>().setIdentity();
        return t;
    }
    // d p / d theta, the full 3x7 Jacobian of the position.
    [[nodiscard]] PointJacobian position_jacobian() const {
        PointJacobian j;
        j.leftCols<3>().setIdentity();
        j.rightCols<4>() = dp_dvk;
        return j;
    }
};

class DragModel {
public:
    DragModel(const Eigen::Vector3d& gravity, double k) : gravity_(gravity), k_(k) {}

    [[nodiscard]] Eigen::Vector3d acceleration(const Eigen::Vector3d& v) const { return gravity_ - k_ * v.norm() * v; }

    void step(double h, BallState& x) const {
        const Eigen::Vector3d a1 = acceleration(x.v);
        const Eigen::Vector3d v2 = x.v + 0.5 * h * a1;
        const Eigen::Vector3d a2 = acceleration(v2);
        const Eigen::Vector3d v3 = x.v + 0.5 * h * a2;
        const Eigen::Vector3d a3 = acceleration(v3);
        const Eigen::Vector3d v4 = x.v + h * a3;
        const Eigen::Vector3d a4 = acceleration(v4);
        x.p += (h / 6.0) * (x.v + 2.0 * v2 + 2.0 * v3 + v4);
        x.v += (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
    }

    // The state and the k-sensitivity take the RK4 step; the v0-sensitivities a second-order
    // (midpoint) step on the stage velocities RK4 already has: they follow the homogeneous
    // s' = A s with |A| ~ k |v| < 1/s, whose midpoint error per step, ~ h^3 |A|^3 |s| / 6, is
    // 1e-7 of the sensitivity at 10 ms steps (the k column has the forcing -|v| v, which the
    // midpoint rule would get only to ~1e-4). Half the 3x3 tangent work of RK4.
    // flatten: at the firmware's -O2, g++ leaves the chained 3x4 Eigen expressions of this step
    // as out-of-line calls, and this step is most of the fit's time.
    [[gnu::flatten]] void step(double h, BallTangent& y) const {
        Derivative d1, d2;
        derivative(y.x.v, y.dv_dvk, d1);
        const Eigen::Vector3d v2 = y.x.v + 0.5 * h * d1.a;
        Sensitivity s2 = y.dv_dvk;
        s2.noalias() += (0.5 * h) * d1.ds;
        derivative(v2, s2, d2);
        const Eigen::Vector3d v3 = y.x.v + 0.5 * h * d2.a;
        const Eigen::Vector3d a3 = acceleration(v3);
        const Eigen::Vector3d sk3 = y.dv_dvk.col(3) + 0.5 * h * d2.ds.col(3);
        const Eigen::Vector3d dk3 = k_derivative(v3, sk3);
        const Eigen::Vector3d v4 = y.x.v + h * a3;
        const Eigen::Vector3d a4 = acceleration(v4);
        const Eigen::Vector3d sk4 = y.dv_dvk.col(3) + h * dk3;
        const Eigen::Vector3d dk4 = k_derivative(v4, sk4);
        const double w = h / 6.0;
        y.x.p += w * (y.x.v + 2.0 * v2 + 2.0 * v3 + v4);
        y.x.v += w * (d1.a + 2.0 * d2.a + 2.0 * a3 + a4);
        // v0 columns: p-sensitivity h s + h^2/2 s'(h/2), the integral of s to the same order.
        y.dp_dvk.leftCols<3>().noalias() += h * y.dv_dvk.leftCols<3>() + (0.5 * h * h) * d2.ds.leftCols<3>();
        y.dv_dvk.leftCols<3>().noalias() += h * d2.ds.leftCols<3>();
        y.dp_dvk.col(3) += w * (y.dv_dvk.col(3) + 2.0 * s2.col(3) + 2.0 * sk3 + sk4);
        y.dv_dvk.col(3) += w * (d1.ds.col(3) + 2.0 * d2.ds.col(3) + 2.0 * dk3 + dk4);
    }

    // `steps` equal RK4 steps over `duration` (negative: backwards in time).
    template <typename State>
    void advance(double duration, int steps, State& state) const {
        const double h = duration / steps;
        for (int i = 0; i < steps; ++i) step(h, state);
    }

    [[nodiscard]] const Eigen::Vector3d& gravity() const { return gravity_; }
    [[nodiscard]] double k() const { return k_; }

private:
    struct Derivative {
        Eigen::Vector3d a;
        Sensitivity ds;
    };

    // dv/dt = g - k|v|v; d(dv/dtheta)/dt = A dv/dtheta + d(dv/dt)/dk e_k with
    // A = -k (|v| I + v v^T / |v|).
    // The k column alone: A s - |v| v.
    [[nodiscard]] Eigen::Vector3d k_derivative(const Eigen::Vector3d& v, const Eigen::Vector3d& s) const {
        const double speed = v.norm();
        const double along = speed > 0.0 ? v.dot(s) / speed : 0.0;
        return -k_ * (speed * s + along * v) - speed * v;
    }

    void derivative(const Eigen::Vector3d& v, const Sensitivity& dv_dvk, Derivative& out) const {
        const double speed = v.norm();
        out.a = gravity_ - k_ * speed * v;
        const Eigen::Vector3d unit = speed > 0.0 ? Eigen::Vector3d(v / speed) : Eigen::Vector3d::Zero();
        // A s = -k (|v| s + v (unit . s)), column by column, without forming A.
        const Eigen::Matrix<double, 1, 4> along = unit.transpose() * dv_dvk;
        out.ds.noalias() = -k_ * (speed * dv_dvk + v * along);
        out.ds.col(3) -= speed * v;
    }

    Eigen::Vector3d gravity_;
    double k_;
};

// The drag coefficient of a smooth sphere: k = rho C_d A / (2 m), 1/m.
[[nodiscard]] inline double sphere_drag_coefficient(double radius, double mass, double air_density,
                                                    double drag_coefficient) {
    constexpr double kPi = 3.14159265358979323846;
    return 0.5 * air_density * drag_coefficient * kPi * radius * radius / mass;
}

}  // namespace parry::fit
