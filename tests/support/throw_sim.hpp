#pragma once
// Synthetic flights for the perception tests and benches: a ball with quadratic drag launched
// from 6-12 m toward the inner dome, its true path integrated with a fine RK4 step (the
// reference), and what a stereo camera near the protected object reports at 100 fps: the
// position with noise whose covariance grows with range, sigma_depth = z^2 sigma_px / (f b),
// sigma_lateral = z sigma_px / f.
#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <vector>

#include "fit/drag_model.hpp"
#include "fit/observation.hpp"
#include "parry/dome.hpp"

namespace parry::sim_throw {

// The reference drag: 0.1 kg, 0.05 m ball, C_d 0.47, air 1.2 kg/m^3 (~0.0221 1/m).
inline double reference_drag() { return fit::sphere_drag_coefficient(0.05, 0.1, 1.2, 0.47); }

inline constexpr double kFineStep = 1e-4;  // s: the reference integrator's step

// The true state at `duration` after `start`, by RK4 steps of at most kFineStep.
inline fit::BallState fine_state(const fit::DragModel& model, fit::BallState start, double duration) {
    const int steps = std::max(1, static_cast<int>(std::ceil(std::abs(duration) / kFineStep)));
    model.advance(duration, steps, start);
    return start;
}

struct StereoCamera {
    Eigen::Isometry3d T_base_camera = Eigen::Isometry3d::Identity();  // camera z = optical axis
    double focal_px = 700.0;
    double baseline = 0.12;  // m
    double sigma_px = 0.3;

    [[nodiscard]] Eigen::Matrix3d covariance_in_base(const Eigen::Vector3d& p_base) const {
        const double z = std::max(0.3, (T_base_camera.inverse() * p_base).z());
        const double lateral = z * sigma_px / focal_px;
        const double depth = z * z * sigma_px / (focal_px * baseline);
        const Eigen::Matrix3d R = T_base_camera.linear();
        return R * Eigen::Vector3d(lateral * lateral, lateral * lateral, depth * depth).asDiagonal() * R.transpose();
    }
};

// A camera at world `position` looking along world +x (toward the thrower), image x = world -y.
inline StereoCamera forward_camera(const Eigen::Isometry3d& T_world_base, const Eigen::Vector3d& position,
                                   double focal_px) {
    Eigen::Matrix3d R_world_camera;
    R_world_camera.col(0) = -Eigen::Vector3d::UnitY();
    R_world_camera.col(1) = -Eigen::Vector3d::UnitZ();
    R_world_camera.col(2) = Eigen::Vector3d::UnitX();
    Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
    T_world_camera.linear() = R_world_camera;
    T_world_camera.translation() = position;
    StereoCamera camera;
    camera.T_base_camera = T_world_base.inverse() * T_world_camera;
    camera.focal_px = focal_px;
    return camera;
}

struct Flight {
    fit::BallState launch;  // base frame, at t_launch
    double t_launch = 0.0;  // s
    double k = 0.0;
    Eigen::Vector3d gravity = Eigen::Vector3d(0.0, 0.0, -9.81);  // base frame
    double distance = 0.0;                                       // m, horizontal launch distance from the dome centre
    double flight_time = 0.0;                                    // s, launch to the aim point

    [[nodiscard]] fit::DragModel model() const { return fit::DragModel(gravity, k); }
    [[nodiscard]] fit::BallState state_at(double t) const { return fine_state(model(), launch, t - t_launch); }
};

// A launch 6-12 m in front of the domes (azimuth +-0.5 rad about world +x, 0.8-1.8 m high) at
// 15-25 m/s mean horizontal speed, aimed (with drag) at a uniform point of the inner dome.
inline Flight random_flight(std::mt19937_64& rng, const DomeGrid& inner, const Eigen::Isometry3d& T_world_base,
                            double k, double min_distance = 6.0, double max_distance = 12.0) {
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    const auto between = [&](double lo, double hi) { return lo + (hi - lo) * unit(rng); };
    Flight f;
    f.k = k;
    const Eigen::Matrix3d R_base_world = T_world_base.linear().transpose();
    f.gravity = R_base_world * Eigen::Vector3d(0.0, 0.0, -9.81);
    f.distance = between(min_distance, max_distance);
    const double azimuth = between(-0.5, 0.5);
    const Eigen::Vector3d launch_world(inner.center.x() + f.distance * std::cos(azimuth),
                                       inner.center.y() + f.distance * std::sin(azimuth), between(0.8, 1.8));
    const Eigen::Vector3d aim_world(inner.center.x() + between(-1.0, 1.0) * inner.half.x(),
                                    inner.center.y() + between(-1.0, 1.0) * inner.half.y(),
                                    inner.center.z() + between(-1.0, 1.0) * inner.half.z());
    const Eigen::Vector3d launch = T_world_base.inverse() * launch_world;
    const Eigen::Vector3d aim = T_world_base.inverse() * aim_world;
    const Eigen::Vector3d span = aim - launch;
    const double horizontal = (aim_world - launch_world).head<2>().norm();
    f.flight_time = horizontal / between(15.0, 25.0);
    const double T = f.flight_time;
    // No-drag aim, then Newton on v0 through the drag model's own sensitivities.
    Eigen::Vector3d v0 = span / T - 0.5 * f.gravity * T;
    const fit::DragModel model = f.model();
    for (int i = 0; i < 8; ++i) {
        fit::BallTangent y = fit::BallTangent::at_start(fit::BallState{launch, v0});
        model.advance(T, 400, y);
        v0 += y.dp_dvk.leftCols<3>().lu().solve(aim - y.x.p);
    }
    f.launch = fit::BallState{launch, v0};
    f.t_launch = 1000.0;
    return f;
}

// Frames at `fps` from the launch until the ball enters the inner dome (world), with noise from
// `camera` (noiseless if `rng` is null; the covariance is reported either way).
inline std::vector<fit::Observation> observe(const Flight& f, const StereoCamera& camera,
                                             const Eigen::Isometry3d& T_world_base, const DomeGrid& inner, double fps,
                                             std::mt19937_64* rng, double first_frame_delay = 0.0) {
    std::vector<fit::Observation> frames;
    std::normal_distribution<double> normal(0.0, 1.0);
    const double dt = 1.0 / fps;
    fit::BallState s = fine_state(f.model(), f.launch, first_frame_delay);
    double t = f.t_launch + first_frame_delay;
    const int fine_steps = static_cast<int>(std::ceil(dt / kFineStep));
    for (int i = 0; i < 400; ++i) {
        if (inner.contains(T_world_base * s.p)) break;
        fit::Observation o;
        o.t = t;
        o.covariance = camera.covariance_in_base(s.p);
        o.p = s.p;
        if (rng != nullptr) {
            const Eigen::Matrix3d L = o.covariance.llt().matrixL();
            o.p += L * Eigen::Vector3d(normal(*rng), normal(*rng), normal(*rng));
        }
        frames.push_back(o);
        f.model().advance(dt, fine_steps, s);
        t += dt;
    }
    return frames;
}

}  // namespace parry::sim_throw
