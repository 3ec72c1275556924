#include "sim/scripted_sensor.hpp"

#include <cstdio>

#include "parry/dome.hpp"
#include "parry/kinematics.hpp"
#include "sim/joint_reference.hpp"

namespace parry::sim {

ScriptedSensor::ScriptedSensor(const CellSetup& cell, double speed_fraction, double hold)
    : cell_(cell),
      speed_fraction_(speed_fraction),
      hold_(hold),
      setpoint_(cell.config.robot.home),
      goal_(cell.config.robot.home) {}

bool ScriptedSensor::perceive(const std::string& line) {
    double age = 0.0;
    Eigen::Vector3d p, v;
    if (std::sscanf(line.c_str(), "path %lf %lf %lf %lf %lf %lf %lf", &age, &p.x(), &p.y(), &p.z(), &v.x(), &v.y(),
                    &v.z()) != 7) {
        return false;
    }
    const JointVector& home = cell_.config.robot.home;
    const Eigen::Isometry3d T_home = forward_tool0(cell_.geometry(), home);
    const Eigen::Vector3d normal = T_home.linear().col(2);
    const Eigen::Vector3d face = T_home.translation() + cell_.config.shield.offset * normal;
    // Where the parabola crosses the shield's home plane (base frame, gravity along world -z).
    const Eigen::Vector3d g = cell_.T_world_base.linear().transpose() * Eigen::Vector3d(0.0, 0.0, -kGravity);
    double roots[2];
    const int n = quadratic_roots(0.5 * normal.dot(g), normal.dot(v), normal.dot(p - face), roots);
    double tau = -1.0;
    for (int i = 0; i < n; ++i) {
        if (roots[i] > 0.0 && (tau < 0.0 || roots[i] < tau)) tau = roots[i];
    }
    if (tau < 0.0) {
        ++unreachable_;
        return true;
    }
    Eigen::Isometry3d target = T_home;
    target.translation() = p + v * tau + 0.5 * g * tau * tau - cell_.config.shield.offset * normal;
    IkSolutions solutions;
    if (inverse_tool0(cell_.geometry(), cell_.limits(), target, solutions, home[3]) == 0) {
        ++unreachable_;
        return true;
    }
    goal_ = solutions.q[nearest_solution_to(solutions, home)];
    phase_ = Phase::kToGoal;
    return true;
}

bool ScriptedSensor::send(const EgmRobot& robot) {
    const double now =
        static_cast<double>(robot.feedback.time.sec) + 1e-6 * static_cast<double>(robot.feedback.time.usec);
    const JointVector& home = cell_.config.robot.home;
    const JointVector target = (phase_ == Phase::kToGoal || phase_ == Phase::kHold) ? goal_ : home;
    if (phase_ == Phase::kHold && now >= hold_until_) phase_ = Phase::kReturn;
    const JointVector step = target - setpoint_;
    const JointVector room = cell_.limits().velocity * (speed_fraction_ * 0.004);
    double scale = 1.0;
    for (int j = 0; j < kJointCount; ++j) {
        if (std::abs(step[j]) > room[j]) scale = std::min(scale, room[j] / std::abs(step[j]));
    }
    setpoint_ += scale * step;
    const JointVector speed = scale * step / 0.004;
    if (scale == 1.0) {
        if (phase_ == Phase::kToGoal) {
            phase_ = Phase::kHold;
            hold_until_ = now + hold_;
            ++goals_reached_;
        } else if (phase_ == Phase::kReturn) {
            phase_ = Phase::kHome;
        }
    }
    reply_ = joint_reference(setpoint_, speed, ++seqno_, robot.header.tm);
    have_reply_ = true;
    return true;
}

bool ScriptedSensor::receive_newest(EgmSensor& out, double) {
    if (!have_reply_) return false;
    out = reply_;
    have_reply_ = false;
    return true;
}

}  // namespace parry::sim
