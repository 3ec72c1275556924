#include "sim/ball_flight.hpp"

#include <numbers>

namespace parry::sim {

double drag_constant(double radius, double mass) {
    return 0.5 * kAirDensity * kDragCoefficient * std::numbers::pi * radius * radius / mass;
}

Eigen::Vector3d ball_acceleration(const Eigen::Vector3d& velocity, double drag) {
    return Eigen::Vector3d(0.0, 0.0, -kGravity) - drag * velocity.norm() * velocity;
}

BallState ball_step(const BallState& s, double dt, double drag) {
    const Eigen::Vector3d k1v = ball_acceleration(s.velocity, drag);
    const Eigen::Vector3d k1p = s.velocity;
    const Eigen::Vector3d v2 = s.velocity + 0.5 * dt * k1v;
    const Eigen::Vector3d k2v = ball_acceleration(v2, drag);
    const Eigen::Vector3d v3 = s.velocity + 0.5 * dt * k2v;
    const Eigen::Vector3d k3v = ball_acceleration(v3, drag);
    const Eigen::Vector3d v4 = s.velocity + dt * k3v;
    const Eigen::Vector3d k4v = ball_acceleration(v4, drag);
    BallState out;
    out.position = s.position + dt / 6.0 * (k1p + 2.0 * v2 + 2.0 * v3 + v4);
    out.velocity = s.velocity + dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
    return out;
}

std::vector<BallState> ball_flight(const BallState& start, double dt, int steps, double drag) {
    std::vector<BallState> states;
    states.reserve(static_cast<std::size_t>(steps) + 1);
    states.push_back(start);
    for (int i = 0; i < steps; ++i) states.push_back(ball_step(states.back(), dt, drag));
    return states;
}

}  // namespace parry::sim
