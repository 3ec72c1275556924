#pragma once
// The fitted drag flight as a path TableQuery::fastest_alternative can test candidate shield
// poses against: world frame, on the observations' clock, marched like the dome crossings.
#include <Eigen/Core>

#include "predict/crossing_predictor.hpp"

namespace parry::predict {

class FittedPath {
public:
    FittedPath(const CrossingPredictor& predictor, const fit::TrajectoryEstimate& estimate)
        : predictor_(predictor), estimate_(estimate) {}

    [[nodiscard]] double plane_crossing(const Eigen::Vector3d& point, const Eigen::Vector3d& normal,
                                        double t_min) const {
        return predictor_.plane_crossing_time(estimate_, point, normal, t_min);
    }
    [[nodiscard]] Eigen::Vector3d position(double t) const { return predictor_.position(estimate_, t); }

private:
    const CrossingPredictor& predictor_;
    const fit::TrajectoryEstimate& estimate_;
};

}  // namespace parry::predict
