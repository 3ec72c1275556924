#include "sim/egm_motion.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace parry::sim {

EgmMotion::EgmMotion(const EgmMotionConfig& config, const JointVector& start)
    : config_(config), q_(start), reference_(start) {}

void EgmMotion::add_reference(double answered_time, const JointVector& position, const JointVector& speed) {
    pending_.push_back({answered_time + config_.lag, position, speed});
}

void EgmMotion::step(double time, double dt) {
    // A rounding margin: a reference due "at" this step's time applies to it.
    while (!pending_.empty() && pending_.front().effective <= time + 1e-9) {
        reference_ = pending_.front().position;
        speed_ref_ = config_.position_only ? JointVector::Zero() : pending_.front().speed;
        pending_.pop_front();
    }
    const double k = config_.position_gain * config_.pos_corr_gain;
    const JointVector wanted = k * (reference_ - q_) + speed_ref_;
    utilization_ = 100.0 * (wanted.cwiseAbs().cwiseQuotient(config_.velocity_limit)).maxCoeff();
    if (config_.level == EgmFilterLevel::kFiltering) {
        const double alpha = 1.0 - std::exp(-2.0 * std::numbers::pi * config_.bandwidth * dt);
        filtered_ += alpha * (wanted - filtered_);
    } else {
        filtered_ = wanted;
    }
    const JointVector speed = filtered_.cwiseMax(-config_.velocity_limit).cwiseMin(config_.velocity_limit);
    qdd_ = (speed - qd_) / dt;
    qd_ = speed;
    q_ += qd_ * dt;
}

}  // namespace parry::sim
