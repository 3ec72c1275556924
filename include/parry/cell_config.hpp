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

// [can]: the SocketCAN link to the cell's safety PLC (board/parry.dbc). Not part of cell_hash().
inline constexpr int kCanInterfaceCapacity = 108;  // a unix: test-bus path (sun_path) or an interface name
struct CanConfig {
    // "can0"-style interface name, or "unix:PATH": an AF_UNIX SOCK_SEQPACKET socket carrying one
    // struct can_frame per datagram (the test bus; the frame code is the same as on a real bus).
    char interface[kCanInterfaceCapacity] = "can0";
    // false: a missing bus (no CAN in the kernel, no such interface) is a warning and parryd runs
    // without it, enable taken as present. true: parryd refuses to start without the bus. Either
    // way, once the bus is open the PLC's enable frame is required and its e-stop obeyed.
    bool required = false;
    // s without a valid PARRY_COMMAND frame before the enable counts as lost (fault).
    double enable_timeout = 0.1;
};

// [realtime]: scheduling of parryd's threads and the control cycle's watchdogs. Not hashed.
enum class RunMode : std::uint8_t {
    kProduction = 0,   // missing real-time privileges (mlockall, SCHED_FIFO, affinity) refuse the start
    kDevelopment = 1,  // they are warnings (also parryd --dev)
};
struct RealtimeConfig {
    RunMode mode = RunMode::kProduction;
    int control_priority = 80;     // SCHED_FIFO 1..99
    int perception_priority = 70;  // SCHED_FIFO 1..99
    int control_cpu = -1;          // CPU index; -1: the last online CPU
    int perception_cpu = 0;        // CPU index; -1: the last online CPU
    int logger_cpu = 0;            // CPU index, SCHED_OTHER; -1: the last online CPU
    // s: the control cycle's own work (EgmRobot received to EgmSensor sent) above this is an
    // overrun and trips the cycle-overrun watchdog. Half the 4 ms EGM period by default.
    double cycle_budget = 0.002;
    // s without a camera frame while TRACKING before the perception watchdog trips.
    double perception_timeout = 0.1;
    // s between two re-verifications of the mapped table's checksums (logger thread, not RT).
    double table_check_period = 1.0;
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
    CanConfig can;  // not hashed
    RealtimeConfig realtime;  // not hashed
};

}  // namespace parry
