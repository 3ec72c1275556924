#pragma once
// The simulated cell as a MuJoCo model, generated at start-up as MJCF text from the cell (its
// config and the URDF it names) and loaded from memory (mjVFS + mj_loadXML).
//
// What goes in, and from where:
//   * bodies base_link, link_1..link_6 (hinge joint_1..joint_6, limits from the cell), tool0 (the
//     URDF's fixed flange->tool0 joints, a site "tool0" at its origin): the URDF's joint origins
//     and axes, and its inertials (the cell's declared set, checked by load_robot_model);
//   * collision geoms: exactly the primitives of the project's collision model
//     (parry/collision_model.hpp: the URDF's capsules/boxes, the shield box on tool0), no margin;
//   * the shield's mass (cell [shield] mass) as a box inertia on tool0;
//   * the static cell: floor plane z = 0, the pedestal box, the obstacles (a cylinder obstacle is
//     a MuJoCo cylinder here, the physical shape; the planner's capsule is its conservative hull);
//   * the balls: free bodies, spheres of [ball] radius, 0.1 kg (kBallMass), one by default, up to
//     kMaxBalls for volleys (several in flight at once); they pass through each other.
// Contacts are explicit <pair>s only (every geom has contype = conaffinity = 0), the same pairs
// the collision model checks (default_self_pairs, floor/pedestal vs bodies 2..7, obstacles vs
// bodies 1..7) plus the ball against everything (but the primitives of link 6 and tool0, behind
// the shield), so the fused-base trap of URDF import
// (toolchain.md) cannot happen and every contact can be named.
#include <mujoco/mujoco.h>

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "cell/cell_setup.hpp"

namespace parry::sim {

inline constexpr double kBallMass = 0.1;       // kg, the paper's ball
inline constexpr int kMaxBalls = 4;            // ball bodies a model can hold
inline constexpr double kPhysicsStep = 0.001;  // s, MuJoCo's timestep (contacts are checked per step)

// What a MuJoCo contact pair is about.
enum class PairRole : std::uint8_t {
    kSelf = 0,    // robot vs robot
    kFloor,       // robot vs floor
    kPedestal,    // robot vs pedestal
    kObstacle,    // robot vs an obstacle
    kBallShield,  // the ball touches the shield
    kBallRobot,   // the ball touches the arm (not the shield)
    kBallStatic,  // the ball touches the floor, the pedestal or an obstacle
};

[[nodiscard]] std::string generate_mjcf(const CellSetup& cell, int balls = 1);

// MuJoCo ids of one ball's body, geom and free joint.
struct BallIds {
    int body = -1;
    int geom = -1;
    int qpos = -1;  // free joint: 3 position + 4 quaternion
    int dof = -1;   // 3 linear + 3 angular
};

// The loaded model with the ids the simulation needs. Owns mjModel and mjData.
class SimModel {
public:
    // Generates and loads, with `balls` ball bodies (1..kMaxBalls); nullptr with `error` set
    // (MuJoCo's message) on failure.
    [[nodiscard]] static std::unique_ptr<SimModel> load(const CellSetup& cell, std::string& error, int balls = 1);
    ~SimModel();
    SimModel(const SimModel&) = delete;
    SimModel& operator=(const SimModel&) = delete;

    [[nodiscard]] mjModel* model() const { return model_; }
    [[nodiscard]] mjData* data() const { return data_; }
    [[nodiscard]] const std::string& mjcf() const { return mjcf_; }

    int joint_qpos[6] = {};  // qpos address of joint_1..joint_6
    int joint_dof[6] = {};   // dof address
    int link_body[7] = {};   // body id of link_1..link_6, tool0
    int tool0_site = -1;
    int shield_geom = -1;
    std::array<BallIds, kMaxBalls> balls{};  // the first ball_count are in the model
    int ball_count = 0;
    // Which ball `geom` is (0..ball_count-1), or -1 for any other geom.
    [[nodiscard]] int ball_of_geom(int geom) const;

    // Role of MuJoCo contact pair i (model()->npair entries).
    [[nodiscard]] PairRole pair_role(int pair) const { return pair_roles_[static_cast<std::size_t>(pair)]; }
    // Role of a detected contact, from its two geoms; kSelf..kBallStatic, or -1 if none matches.
    [[nodiscard]] int contact_role(int geom1, int geom2) const;
    [[nodiscard]] std::string geom_name(int geom) const;

private:
    SimModel() = default;
    mjModel* model_ = nullptr;
    mjData* data_ = nullptr;
    std::string mjcf_;
    std::vector<PairRole> pair_roles_;
};

}  // namespace parry::sim
