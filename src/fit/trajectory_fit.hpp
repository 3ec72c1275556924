#pragma once
// The ball's flight from its stereo observations: p0, v0 (at the oldest observation kept) and the
// drag coefficient k of p'' = g - k|p'|p', by a fixed number of Gauss-Newton iterations per frame
// on a fixed-capacity window, with robust (IRLS) weights on each observation's Mahalanobis
// residual. Also the paper's estimate (Ohno: unweighted least squares of a gravity-only
// parabola) on the same window, the baseline tests/bench/fit_accuracy_bench.cpp compares against.
//
//   TrajectoryFitter fitter(cell.perception, gravity_in_base(cell.robot));   // at start-up
//   fitter.reset();                                 // a new ball
//   if (fitter.add(observation) == AddStatus::kAdded && fitter.fit(estimate) == FitStatus::kOk) ...
//
// Firmware-grade: no allocation (the window is a member array), no exceptions, fixed work per
// frame: iterations x observations x integrator steps RK4 steps of the state and its tangent.
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cstdint>

#include "fit/drag_model.hpp"
#include "fit/observation.hpp"
#include "parry/cell_config.hpp"

namespace parry::fit {

enum class FitStatus : std::uint8_t {
    kOk = 0,
    kTooFewObservations,  // fewer than perception.min_observations in the window
    kSingular,            // the normal equations are not positive definite (degenerate geometry)
    kDiverged,            // the estimate left the physical range; the next frame starts over
};
[[nodiscard]] const char* fit_status_name(FitStatus status);

enum class AddStatus : std::uint8_t {
    kAdded = 0,
    kNotFinite,              // NaN or infinity in t, p or the covariance
    kTimeNotIncreasing,      // t <= the newest observation's: out of order or a duplicate frame
    kCovarianceNotPositive,  // not symmetric positive definite
};
[[nodiscard]] const char* add_status_name(AddStatus status);

// theta = (p0, v0, k) at t_ref, base frame; covariance is theta's (7x7; row and column of k are
// zero when k is not fitted).
struct TrajectoryEstimate {
    FitStatus status = FitStatus::kTooFewObservations;
    double t_ref = 0.0;  // s, capture time of the oldest observation in the window
    BallState start;     // p0, v0 at t_ref
    double k = 0.0;      // 1/m
    ParameterMatrix covariance = ParameterMatrix::Zero();
    Eigen::Vector3d gravity = Eigen::Vector3d(0.0, 0.0, -9.81);  // base frame
    int observations = 0;
    int inliers = 0;          // observations with robust weight >= 0.5
    double chi_square = 0.0;  // sum of squared Mahalanobis residuals at the last linearisation

    [[nodiscard]] DragModel model() const { return DragModel(gravity, k); }
    [[nodiscard]] ParameterVector parameters() const {
        ParameterVector theta;
        theta << start.p, start.v, k;
        return theta;
    }
};

// World gravity (0, 0, -9.81) expressed in the robot base frame.
[[nodiscard]] Eigen::Vector3d gravity_in_base(const RobotConfig& robot);

class TrajectoryFitter {
public:
    static constexpr int kCapacity = kPerceptionWindowCapacity;

    TrajectoryFitter(const PerceptionConfig& config, const Eigen::Vector3d& gravity_base);

    // Forget every observation and the estimate: the next ball.
    void reset();
    // Appends an observation (the oldest one drops out when the window is full).
    [[nodiscard]] AddStatus add(const Observation& observation);
    // The drag fit: warm-started from the previous frame's estimate, or on acquisition from the
    // weighted linear no-drag least-squares solution.
    [[nodiscard]] FitStatus fit(TrajectoryEstimate& out);
    // The paper's fit on the same window: gravity only, every observation weighted alike (its
    // covariance is the sandwich form through the observations' own covariances).
    [[nodiscard]] FitStatus fit_paper_parabola(TrajectoryEstimate& out) const;

    [[nodiscard]] int size() const { return count_; }
    // i = 0 is the oldest observation kept.
    [[nodiscard]] Observation observation(int i) const;

private:
    struct Stored {
        double t = 0.0;
        Eigen::Vector3d p = Eigen::Vector3d::Zero();
        Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();
        Eigen::Matrix3d information = Eigen::Matrix3d::Identity();  // covariance^-1
    };
    enum class LinearWeights : std::uint8_t { kUniform, kInformation };

    [[nodiscard]] const Stored& at(int i) const { return window_[(first_ + i) % kCapacity]; }
    [[nodiscard]] FitStatus fit_linear(LinearWeights weights, TrajectoryEstimate& out) const;
    [[nodiscard]] double robust_weight(double squared_residual) const;
    void start_estimate(TrajectoryEstimate& out) const;

    PerceptionConfig config_;
    Eigen::Vector3d gravity_;
    Stored window_[kCapacity];
    int first_ = 0;
    int count_ = 0;
    bool have_estimate_ = false;
    double estimate_t_ref_ = 0.0;
    ParameterVector theta_ = ParameterVector::Zero();
};

}  // namespace parry::fit
