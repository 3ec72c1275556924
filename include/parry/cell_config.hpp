#pragma once
// The cell description as plain data: what board/<cell>/cell.toml says once it has been parsed
// and validated (include/parry/cell_config_toml.hpp does that). Fixed capacity, no pointers,
// so firmware can hold one in static memory.
//
// Frames: `world` has its origin on the floor (z = 0 is the floor, z up); the robot's
// `base` frame (URDF base_link) sits on top of the pedestal. Domes, the protected object and
// obstacles are given in `world`; T_world_base comes from the robot's pedestal and yaw.
#include <Eigen/Geometry>
#include <cstdint>

#include "parry/joints.hpp"

namespace parry {

inline constexpr int kPathCapacity = 256;
inline constexpr int kMaxObstacles = 16;

enum class InertialSet : std::uint8_t {
    kPaperModel = 0,   // the paper's MuJoCo model (irb1600.md §7), ~72 kg moving
    kEstimate250 = 1,  // the 250 kg engineering estimate (irb1600.md §2)
};

// Bit i set = face i is cut into cells. Face order is DomeFace's (dome.hpp).
using FaceMask = std::uint8_t;

struct RobotConfig {
    char urdf_path[kPathCapacity] = {};  // resolved relative to the cell.toml's folder
    char variant[32] = {};               // "6/1.2"
    InertialSet inertials = InertialSet::kPaperModel;
    Eigen::Vector2d base_xy = Eigen::Vector2d::Zero();  // world, m
    double base_yaw = 0.0;                               // rad, about world z
    double pedestal_height = 0.0;                        // m: base_link origin height above floor
    Eigen::Vector2d pedestal_half_xy = Eigen::Vector2d::Zero();  // m, pedestal box, base frame
    JointVector home = JointVector::Zero();
    JointLimits limits;

    [[nodiscard]] Eigen::Isometry3d T_world_base() const {
        Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
        T.translate(Eigen::Vector3d(base_xy.x(), base_xy.y(), pedestal_height));
        T.rotate(Eigen::AngleAxisd(base_yaw, Eigen::Vector3d::UnitZ()));
        return T;
    }
};

// A square plate rigidly mounted on tool0, its normal along tool0 z.
struct ShieldConfig {
    double side = 0.30;       // m
    double thickness = 0.01;  // m
    double offset = 0.01;     // m, tool0 origin to the plate's front face along tool0 z
    double mass = 1.0;        // kg
};

struct AxisBox {  // axis-aligned in world
    Eigen::Vector3d center = Eigen::Vector3d::Zero();
    Eigen::Vector3d half = Eigen::Vector3d::Zero();
};

struct DomeConfig {
    Eigen::Vector3d center = Eigen::Vector3d::Zero();  // world; both domes share it
    Eigen::Vector3d inner_half = Eigen::Vector3d::Zero();
    Eigen::Vector3d outer_half = Eigen::Vector3d::Zero();
    FaceMask inner_faces = 0;
    FaceMask outer_faces = 0;
    double cell_size = 0.0;      // m, upper bound on a cell's side; must be < shield side
    int targets_per_tunnel = 0;  // equidistant shield poses along each centerline
};

enum class ObstacleKind : std::uint8_t { kCylinder = 0, kBox = 1 };

struct Obstacle {
    ObstacleKind kind = ObstacleKind::kCylinder;
    char name[32] = {};
    // Cylinder: vertical, standing on `center` (its foot, world), `radius`, `height`.
    // Box: axis-aligned, `center` and `half` in world.
    Eigen::Vector3d center = Eigen::Vector3d::Zero();
    double radius = 0.0;
    double height = 0.0;
    Eigen::Vector3d half = Eigen::Vector3d::Zero();
};

struct CollisionConfig {
    double margin = 0.02;        // m, robot vs floor, pedestal and obstacles (dress pack, cables)
    // m, robot vs itself. The link primitives already enclose every vertex of the arm's housings,
    // and the dress pack moves with the arm, so self pairs need far less than the environment.
    double self_margin = 0.005;
    double max_joint_step = 0.02;  // rad, no joint moves more than this between two checks
    bool floor = true;           // the floor plane z = 0 is an obstacle
};

struct PlannerConfig {
    double pose_tolerance_position = 0.01;  // m, shield position error the cell size must absorb
    double pose_tolerance_angle = 0.02;     // rad, shield tilt error likewise
    double max_duration = 1.5;              // s, longer trajectories are recorded as too slow
};

// [egm]: the UDP link to the robot controller (ABB EGM, /work/shared/reference/egm.md). An online
// setting, not geometry: it is NOT part of cell_hash() (cell_hash.hpp), so retuning it never
// invalidates a flashed table. Addresses are IPv4 dotted-decimal text, checked by the loader.
inline constexpr int kIpv4TextCapacity = 16;  // "255.255.255.255" + NUL
inline constexpr int kEgmMinReceiveBufferBytes = 2048;
inline constexpr int kEgmMaxReceiveBufferBytes = 65536;

struct EgmConfig {
    // Where parryd (the EGM "sensor", the UDP server, egm.md §2.1) listens. "0.0.0.0" = every
    // interface. The defaults are the simulated controller on the same box (loopback).
    char listen_address[kIpv4TextCapacity] = "127.0.0.1";
    // UDP port; the controller's UdpUc device must name it as its Remote Port Number. 6510 is
    // ABB's example (egm.md §2.1). 0 is refused by the loader (EgmLink takes it: any free port).
    int port = 6510;
    // The robot controller: only datagrams from this address are accepted, every reply goes to
    // the source endpoint (address and port) of the newest one received (egm.md §2.1).
    char robot_address[kIpv4TextCapacity] = "127.0.0.1";
    // s: how far ahead of the robot's measured feedback the streamed setpoint is taken. The
    // controller lags the reference by 10-20 ms, "usually around 20 ms" from writing a position
    // to its effect on the robot (egm.md §2.2, ABB manual S5 §1.3): 0.020 s.
    double lookahead = 0.020;
    // EGM cycles (4 ms each, egm.md §2.2) without a valid EgmRobot before parryd's own watchdog
    // trips. Much shorter than the controller's \CommTimeout (about 1 s, egm.md §2.6/§2.7).
    int watchdog_cycles = 5;
    // bytes: the datagram receive buffer. The largest documented EgmRobot is 1160 B (RW7), so
    // at least 2048 (egm.md §1.3); a larger datagram is dropped as truncated.
    int receive_buffer_bytes = 2048;
};

// [perception]: the ball fit and the commit rule (src/fit/, src/predict/). An online setting like
// [egm]: NOT part of cell_hash(), retuning it never invalidates a flashed table.
enum class RobustLoss : std::uint8_t {
    kHuber = 0,   // weight min(1, c / r): bounded influence, convex
    kCauchy = 1,  // weight 1 / (1 + (r / c)^2): far outliers get almost no weight
};

// Observations the fit keeps (the newest ones; 1.28 s at 100 fps, longer than any flight).
inline constexpr int kPerceptionWindowCapacity = 128;

struct PerceptionConfig {
    // Gauss-Newton iterations per frame (fixed: the fit's time is the same every frame).
    int gauss_newton_iterations = 2;
    // RK4 steps between two consecutive observations (10 ms at 100 fps; one step is accurate to
    // ~1e-9 m there, see tests/unit/drag_fit_test.cpp).
    int integrator_steps = 1;
    // s: RK4 step of the forward prediction to the domes, and how far ahead it looks.
    double prediction_step = 0.005;
    double prediction_horizon = 1.5;
    RobustLoss robust_loss = RobustLoss::kCauchy;
    // Mahalanobis residual (in sigmas) beyond which an observation is down-weighted.
    double robust_scale = 3.0;
    // Commit once the probability that the ball crosses both chosen cells reaches this.
    double commit_probability = 0.95;
    // s: kept free between the commit and the latest start of the blocking trajectory (query,
    // first EGM setpoint, controller lag): commit when now >= arrival - block_time - margin.
    double deadline_margin = 0.05;
    int min_observations = 6;
    // Fit the drag coefficient k of p'' = g - k|p'|p' (false: gravity only, k = 0).
    bool drag = true;
    // 1/m: a Gaussian prior on k that keeps it defined from the first frames on; sigma 0 = none.
    // 0.0221 is the 0.1 kg, 0.05 m ball with C_d 0.47 in air of 1.2 kg/m^3.
    double drag_prior = 0.0221;
    double drag_prior_sigma = 0.01;
};

struct CellConfig {
    char name[64] = {};
    RobotConfig robot;
    ShieldConfig shield;
    AxisBox protected_object;
    DomeConfig domes;
    double ball_radius = 0.05;  // m
    Obstacle obstacles[kMaxObstacles];
    int obstacle_count = 0;
    CollisionConfig collision;
    PlannerConfig planner;
    EgmConfig egm;  // not hashed
    PerceptionConfig perception;  // not hashed
};

}  // namespace parry
