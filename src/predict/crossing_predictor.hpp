#pragma once
// Where and when the fitted flight crosses the outer dome D_o and the inner dome D_i, with the
// uncertainty of each crossing propagated from the fit's 7x7 covariance (linearised: the RK4
// sensitivities give d p(t) / d theta, the crossing time moves along the path as
// dt/dtheta = -n^T dp/dtheta / n^T v). From the crossing covariance: a lower bound on the
// probability that the ball really crosses the predicted cell (the union bound over the two
// in-face axes, exact for any correlation between them).
//
// The path is marched with fixed RK4 steps (perception.prediction_step) up to
// perception.prediction_horizon; inside a step the crossing is found on the cubic Hermite
// interpolant of the step's end states, which is as accurate as the step itself.
// Firmware-grade: no allocation, fixed maximum work.
#include <Eigen/Geometry>
#include <cstdint>

#include "fit/trajectory_fit.hpp"
#include "parry/cell_config.hpp"
#include "parry/dome.hpp"
#include "parry/tunnel_locate.hpp"

namespace parry::predict {

struct DomeCrossing {
    bool found = false;
    int face = -1;
    std::int32_t cell = -1;                                      // -1 when the face is not cut
    double time = 0.0;                                           // s, on the observations' clock
    double time_sigma = 0.0;                                     // s
    Eigen::Vector3d point = Eigen::Vector3d::Zero();             // world, on the face
    Eigen::Vector3d velocity = Eigen::Vector3d::Zero();          // world
    Eigen::Matrix3d point_covariance = Eigen::Matrix3d::Zero();  // world, m^2 (rank 2: in the face)
    double cell_probability = 0.0;                               // lower bound on P(the crossing lies in `cell`)
};

struct CrossingPrediction {
    LocateStatus status = LocateStatus::kMissesOuter;
    DomeCrossing outer;
    DomeCrossing inner;
    double tunnel_probability = 0.0;  // lower bound on P(both crossings in their cells)
};

// Where and when the path crosses a plane (e.g. the shield's blocking plane), and the joint
// linearised uncertainty of that point and time.
struct PlaneCrossing {
    bool found = false;
    double time = 0.0;                                   // s, on the observations' clock
    Eigen::Vector3d point = Eigen::Vector3d::Zero();     // world, on the plane
    Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // world
    // Of (point (world), time): m^2, m s, s^2; rank <= 3 (the point moves in the plane).
    Eigen::Matrix4d covariance = Eigen::Matrix4d::Zero();
};

// P(x in [lo, hi]) for x ~ N(mean, sigma^2); an indicator when sigma is zero.
[[nodiscard]] double interval_probability(double mean, double sigma, double lo, double hi);

class CrossingPredictor {
public:
    CrossingPredictor(const DomeGrid& outer, const DomeGrid& inner, const Eigen::Isometry3d& T_world_base,
                      const PerceptionConfig& config);

    [[nodiscard]] LocateStatus predict(const fit::TrajectoryEstimate& estimate, CrossingPrediction& out) const;

    // The first time (observations' clock) after `after` at which the path crosses the plane
    // through `point` against its `normal` (world), e.g. the shield's blocking plane; NaN when
    // it does not within the horizon.
    [[nodiscard]] double plane_crossing_time(const fit::TrajectoryEstimate& estimate, const Eigen::Vector3d& point,
                                             const Eigen::Vector3d& normal, double after) const;

    // The same crossing with its uncertainty (the march also carries the sensitivities, about
    // twice the work); false (and out.found false) when there is none within the horizon.
    [[nodiscard]] bool plane_crossing(const fit::TrajectoryEstimate& estimate, const Eigen::Vector3d& point,
                                      const Eigen::Vector3d& normal, double after, PlaneCrossing& out) const;

    // Where the path is (world) at time `t` of the observations' clock, marched with the same
    // steps as the crossings (t before the window's start: its start).
    [[nodiscard]] Eigen::Vector3d position(const fit::TrajectoryEstimate& estimate, double t) const;

    [[nodiscard]] const DomeGrid& outer() const { return outer_; }
    [[nodiscard]] const DomeGrid& inner() const { return inner_; }

private:
    // The step in which the path first enters the plane's negative side after `after`: its ends
    // (a: the march's start on input), the fraction s, and the crossing (world).
    template <class State>
    struct PlaneStep {
        State a, b;
        double s = 0.0;
        double time = 0.0;
        Eigen::Vector3d point = Eigen::Vector3d::Zero();
        Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
    };
    template <class State>
    [[nodiscard]] bool march_to_plane(const fit::TrajectoryEstimate& estimate, const Eigen::Vector3d& point,
                                      const Eigen::Vector3d& normal, double after, PlaneStep<State>& hit) const;

    DomeGrid outer_;
    DomeGrid inner_;
    Eigen::Matrix3d R_world_base_;
    Eigen::Vector3d t_world_base_;
    double step_;
    int step_count_;
};

}  // namespace parry::predict
