#include "cell/cell_setup.hpp"

#include <vector>

#include "parry/cell_config_toml.hpp"
#include "parry/cell_hash.hpp"

namespace parry {
namespace {

void append_body(const LinkBody& body, int index, std::vector<LinkPrimitive>& out) {
    for (const CapsulePrimitive& capsule : body.capsules) {
        LinkPrimitive p;
        p.link = index;
        p.kind = PrimitiveKind::kCapsule;
        p.p0 = capsule.p0;
        p.p1 = capsule.p1;
        p.radius = capsule.radius;
        out.push_back(p);
    }
    for (const BoxPrimitive& box : body.boxes) {
        LinkPrimitive p;
        p.link = index;
        p.kind = PrimitiveKind::kBox;
        p.p0 = box.center;
        p.half = box.half_extents;
        p.rotation = box.rotation;
        out.push_back(p);
    }
}

}  // namespace

std::vector<LinkPrimitive> link_primitives(const RobotModel& robot) {
    std::vector<LinkPrimitive> primitives;
    append_body(robot.base_link, 0, primitives);
    for (int i = 0; i < kJointCount; ++i) append_body(robot.arm_links[static_cast<std::size_t>(i)], i + 1, primitives);
    return primitives;
}

bool load_cell_setup(const std::string& cell_toml, CellSetup& setup, std::string& error) {
    setup.config_path = cell_toml;
    ErrorText config_error;
    if (load_cell_config(cell_toml.c_str(), setup.config, config_error) != ConfigStatus::kOk) {
        error = config_error.c_str();
        return false;
    }
    setup.urdf_path = setup.config.robot.urdf_path;
    if (!load_robot_model(setup.urdf_path, setup.config.robot.inertials, setup.robot, error)) return false;
    // The URDF states what the arm can do; the cell may only be stricter.
    const JointLimits& urdf = setup.robot.limits;
    const JointLimits& cell = setup.config.robot.limits;
    for (int j = 0; j < kJointCount; ++j) {
        if (cell.lower[j] < urdf.lower[j] - 1e-9 || cell.upper[j] > urdf.upper[j] + 1e-9 ||
            cell.velocity[j] > urdf.velocity[j] + 1e-9) {
            error = cell_toml + ": robot.limits for joint " + std::to_string(j + 1) + " exceed the URDF's (" +
                    setup.urdf_path + "): the cell may only tighten them";
            return false;
        }
    }
    setup.T_world_base = setup.config.robot.T_world_base();
    const std::vector<LinkPrimitive> primitives = link_primitives(setup.robot);
    setup.collision = std::make_unique<CollisionModel>();
    ErrorText collision_error;
    if (setup.collision->build(collision_input_from_cell(setup.config, setup.robot.geometry, primitives),
                               collision_error) != CollisionModelStatus::kOk) {
        error = cell_toml + ": cannot build the collision model: " + collision_error.c_str();
        return false;
    }
    const DomeConfig& domes = setup.config.domes;
    setup.inner = DomeGrid::make(domes.center, domes.inner_half, domes.inner_faces, domes.cell_size);
    setup.outer = DomeGrid::make(domes.center, domes.outer_half, domes.outer_faces, domes.cell_size);

    // The same routine the firmware runs at boot, so both sides hash the same bytes.
    std::vector<unsigned char> scratch(kMaxUrdfBytes);
    const FileStatus read = cell_hash_from_urdf_file(setup.config, scratch.data(), scratch.size(), setup.cell_hash);
    if (read != FileStatus::kOk) {
        error = setup.urdf_path + ": cannot read the URDF to hash it: " + file_status_name(read);
        return false;
    }
    return true;
}

}  // namespace parry
