#pragma once
// Everything the host tools know about one cell, loaded once: the validated config, the robot
// parsed from its URDF, the collision model, the two dome grids and the cell hash that ties a
// table to the exact inputs it was built from.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "cell/robot_model.hpp"
#include "parry/cell_config.hpp"
#include "parry/collision_model.hpp"
#include "parry/dome.hpp"

namespace parry {

struct CellSetup {
    std::string config_path;
    std::string urdf_path;  // resolved
    CellConfig config;
    RobotModel robot;
    std::unique_ptr<CollisionModel> collision;
    DomeGrid inner;
    DomeGrid outer;
    Eigen::Isometry3d T_world_base = Eigen::Isometry3d::Identity();
    std::uint64_t cell_hash = 0;

    [[nodiscard]] const ArmGeometry& geometry() const { return robot.geometry; }
    [[nodiscard]] const JointLimits& limits() const { return config.robot.limits; }
};

// Loads and cross-checks a cell.toml and its URDF. On failure `error` names the file and the
// problem and `setup` is left unusable.
[[nodiscard]] bool load_cell_setup(const std::string& cell_toml, CellSetup& setup, std::string& error);

// The robot's URDF collision primitives in the collision model's terms (body 0 = base_link,
// 1..6 = link_1..link_6).
[[nodiscard]] std::vector<LinkPrimitive> link_primitives(const RobotModel& robot);

}  // namespace parry
