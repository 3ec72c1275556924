#pragma once
// The ball's flight in the simulated cell: gravity and quadratic air drag,
//   p'' = g − k ‖p'‖ p',   k = ½ ρ C_d A / m   (1/m),
// with ρ = 1.2 kg/m³, C_d = 0.47 (a smooth sphere), A = π r², m = 0.1 kg: k ≈ 0.0221 1/m for the
// paper's 0.05 m ball. The perception fit (another module) uses the same model. World frame, SI.
#include <Eigen/Core>
#include <vector>

namespace parry::sim {

inline constexpr double kAirDensity = 1.2;        // kg/m^3
inline constexpr double kDragCoefficient = 0.47;  // sphere
inline constexpr double kGravity = 9.81;          // m/s^2, along -z (world)

[[nodiscard]] double drag_constant(double radius, double mass);

struct BallState {
    Eigen::Vector3d position = Eigen::Vector3d::Zero();  // m, world
    Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // m/s, world
};

[[nodiscard]] Eigen::Vector3d ball_acceleration(const Eigen::Vector3d& velocity, double drag);

// One classical Runge-Kutta step of the drag flight.
[[nodiscard]] BallState ball_step(const BallState& state, double dt, double drag);

// The flight sampled every dt from `start` for `steps` steps (steps + 1 states).
[[nodiscard]] std::vector<BallState> ball_flight(const BallState& start, double dt, int steps, double drag);

}  // namespace parry::sim
