#pragma once
// Perception for now: an ORACLE that knows the simulated flight and tells parryd what a perfect
// fit of a gravity-only ballistic model would say, through parryd's test input
// (src/daemon/observation_input.hpp): one line `path AGE PX PY PZ VX VY VZ ball N` per throw, the
// ball N (1, 2, ... across the run) seen AGE s ago at P with velocity V, in the robot's BASE frame.
//
// The parabola is the least-squares gravity-only fit to the simulated drag flight NEAR THE DOMES:
// the flight samples from `fit_lead` before the ball enters D_o until it enters D_i, which is
// where the table's tunnels are looked up and the shield meets the ball. It is then evaluated at
// the observation time (the first sight, `sight_delay` after launch), and the line is due
// `age` later (age stands for the detection delay T_d).
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "parry/cell_config.hpp"
#include "sim/launcher.hpp"

namespace parry::sim {

struct OracleConfig {
    double age = 0.05;         // s: T_d, from observation to the line being written
    double sight_delay = 0.0;  // s after launch: the first sight
    double fit_lead = 0.1;     // s before D_o entry where the fitted window starts
};

struct OraclePrediction {
    double observed_at = 0.0;                           // s after launch
    double due_at = 0.0;                                // s after launch: observed_at + age
    Eigen::Vector3d p_world = Eigen::Vector3d::Zero();  // at observed_at
    Eigen::Vector3d v_world = Eigen::Vector3d::Zero();
    double fit_rms = 0.0;  // m, the parabola against the drag flight over the fitted window
    double fit_max = 0.0;  // m
    std::string line;      // "path ..." in the base frame, with '\n'
};

// `flight`: the throw's drag flight sampled every kFlightStep from launch, at least to D_i entry;
// `ball_id` the line's N.
[[nodiscard]] OraclePrediction oracle_prediction(const Throw& t, const std::vector<BallState>& flight,
                                                 const CellConfig& cell, const OracleConfig& config, int ball_id);

}  // namespace parry::sim
