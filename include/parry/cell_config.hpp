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

// [robot.drives]: what the joint drives can do, for the physical simulated arm (parry-sim) and
// nothing else. Optional: a cell without it has drives.present = false.
struct DriveConfig {
    bool present = false;
    JointVector torque = JointVector::Zero();                      // Nm, the torque limit at rest
    JointVector torque_at_max_speed = JointVector::Constant(1.0);  // fraction of torque left at the velocity limit
    JointVector viscous = JointVector::Zero();                     // Nm s/rad
    JointVector coulomb = JointVector::Zero();                     // Nm
    JointVector armature = JointVector::Zero();                    // kg m^2, motor rotor inertia through the gear
    double servo_bandwidth = 15.0;                                 // Hz, the position loop's natural frequency
    JointVector tracking_limit = JointVector::Constant(0.2);       // rad, supervision: larger error stops the robot
};

struct RobotConfig {
    char urdf_path[kPathCapacity] = {};  // resolved relative to the cell.toml's folder
    char variant[32] = {};               // "6/1.2"
    InertialSet inertials = InertialSet::kPaperModel;
    Eigen::Vector2d base_xy = Eigen::Vector2d::Zero();           // world, m
    double base_yaw = 0.0;                                       // rad, about world z
    double pedestal_height = 0.0;                                // m: base_link origin height above floor
    Eigen::Vector2d pedestal_half_xy = Eigen::Vector2d::Zero();  // m, pedestal box, base frame
    JointVector home = JointVector::Zero();
    JointLimits limits;
    DriveConfig drives;

    [[nodiscard]] Eigen::Isometry3d T_world_base() const;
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
    double margin = 0.02;  // m, robot vs floor, pedestal and obstacles (dress pack, cables)
    // m, robot vs itself. The link primitives already enclose every vertex of the arm's housings,
    // and the dress pack moves with the arm, so self pairs need far less than the environment.
    double self_margin = 0.005;
    double max_joint_step = 0.02;  // rad, no joint moves more than this between two checks
    bool floor = true;             // the floor plane z = 0 is an obstacle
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
    // The controller's source port (its UdpUc device's "Local Port Number", egm.md §2.1): with a
    // port set, only datagrams from robot_address AND this port are accepted. 0 = any port (the
    // simulated controller binds a free one); a production cell should name it.
    int robot_port = 0;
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

// [camera]: the stereo camera and the ball detector's thresholds. An online setting like [egm]:
// NOT part of cell_hash() (cell_hash.hpp). Image sizes are per eye: a ZED 2i seen through V4L2
// delivers both eyes side by side in one YUYV image twice as wide (2x672x376 at 100 fps,
// 2x1280x720 at 60 fps). Frames: the camera frame is the LEFT eye's optical frame (OpenCV
// convention: x right, y down, z forward); T_base_camera places it in the robot's base frame.
enum class CameraSourceKind : std::uint8_t {
    kV4l2 = 0,    // a UVC device through V4L2 (mmap buffers)
    kReplay = 1,  // a recording (parry-sim camera --record), played at its recorded timestamps
    kShm = 2,     // shared memory written by the simulated cell (camera_frame.hpp)
};

enum class CalibrationFormat : std::uint8_t {
    kNominal = 0,     // no file: the nominal ZED 2i-like pair (stereo_calibration.hpp)
    kOpenCvYaml = 1,  // cv::FileStorage YAML from stereoCalibrate: K1 D1 K2 D2 R T [R1 R2 P1 P2 Q]
    kZedConf = 2,     // the ZED factory file SN<serial>.conf
};

inline constexpr int kShmNameCapacity = 64;

struct CameraConfig {
    CameraSourceKind source = CameraSourceKind::kShm;
    char device[kPathCapacity] = "/dev/video0";         // kV4l2
    char replay_path[kPathCapacity] = {};               // kReplay, resolved relative to the cell.toml's folder
    char shm_name[kShmNameCapacity] = "/parry-camera";  // kShm, a POSIX shm name
    // kShm: parryd acknowledges every frame it has processed and the simulator waits for it.
    bool lockstep = false;
    int width = 672;   // px, per eye
    int height = 376;  // px, per eye
    double fps = 100.0;
    CalibrationFormat calibration_format = CalibrationFormat::kNominal;
    char calibration_path[kPathCapacity] = {};  // resolved relative to the cell.toml's folder
    // The camera's mount comes from ONE of: `hand_eye`, the file `parry-calib handeye` writes
    // (hand_eye_file.hpp; resolved relative to the cell.toml's folder; loaded at start-up by
    // load_camera_hand_eye), or the inline [camera.T_base_camera] below. Both is an error.
    char hand_eye_path[kPathCapacity] = {};
    bool hand_eye_loaded = false;  // set by load_camera_hand_eye: T_base_camera() is the file's
    Eigen::Isometry3d hand_eye_T_base_camera = Eigen::Isometry3d::Identity();
    // T_base_camera as a translation (m) and roll-pitch-yaw (rad, URDF convention:
    // R = Rz(yaw) Ry(pitch) Rx(roll)). The default looks along base +x, 0.3 m above the base.
    Eigen::Vector3d base_camera_translation = Eigen::Vector3d(0.10, 0.0, 0.30);
    Eigen::Vector3d base_camera_rpy = Eigen::Vector3d(-1.5707963267948966, 0.0, -1.5707963267948966);
    // HSV band of the ball, OpenCV's scales: H 0..180 (a lower above the upper wraps through red),
    // S and V 0..255. The default is an orange ball.
    double hsv_lower[3] = {5.0, 140.0, 90.0};
    double hsv_upper[3] = {22.0, 255.0, 255.0};
    // The ball's colour, RGB 0..255 (the simulator renders it; the loader checks it is in the band).
    double ball_rgb[3] = {255.0, 120.0, 20.0};
    int min_pixels = 12;                                             // px per eye: smaller blobs are noise
    double depth_min = 0.5;                                          // m, along the optical axis
    double depth_max = 15.0;                                         // m; ZED 2i stereo depth beyond that is guesswork
    Eigen::Vector3d bounds_min = Eigen::Vector3d(-3.0, -8.0, -1.0);  // m, base frame
    Eigen::Vector3d bounds_max = Eigen::Vector3d(16.0, 8.0, 6.0);    // m, base frame
    double exposure = 0.002;             // s, shutter open time (motion blur); set on a V4L2 camera
    double gain = -1.0;                  // V4L2 camera's gain control (device units); < 0: left as it is
    double capture_latency = 0.010;      // s, mid-exposure to frame available
    int search_window_px = 48;           // px, half size of the tracked search window
    double centroid_sigma_px = 0.3;      // px, 1-sigma centroid noise (the covariance's input)
    double epipolar_tolerance_px = 3.0;  // px, allowed row mismatch of a rectified pair
    double sim_noise = 2.0;              // simulator only: sensor noise, 1-sigma in 8-bit counts
    int sim_distractors = 6;             // simulator only: ball-coloured clutter objects
    // simulator only: the distractors' colour (0..255); negative: the ball's own (ball_rgb)
    double sim_distractor_rgb[3] = {-1.0, -1.0, -1.0};

    [[nodiscard]] Eigen::Isometry3d T_base_camera() const;
};

// [perception]: the ball fit and the commit rule (src/fit/, src/predict/). An online setting like
// [egm]: NOT part of cell_hash(), retuning it never invalidates a flashed table.
enum class RobustLoss : std::uint8_t {
    kHuber = 0,   // weight min(1, c / r): bounded influence, convex
    kCauchy = 1,  // weight 1 / (1 + (r / c)^2): far outliers get almost no weight
};

// Observations the fit keeps (the newest ones; 1.28 s at 100 fps, longer than any flight).
inline constexpr int kPerceptionWindowCapacity = 128;

// How parryd acts on a ball: commit once to a table trajectory from rest at home, or move at the
// first prediction and re-aim at every fit (src/predict/aim_search.hpp).
enum class InterceptMode : std::uint8_t { kCommitOnce = 0, kContinuous = 1 };
inline constexpr const char* kInterceptModeNames[] = {"commit-once", "continuous"};

struct PerceptionConfig {
    InterceptMode mode = InterceptMode::kCommitOnce;
    // rad (largest joint): continuous mode re-aims only when the pose that stops the newest
    // prediction is this far from the current aim (or the current aim no longer stops it).
    double reaim_threshold = 0.02;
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
    // Also commit as soon as one trajectory (the most likely tunnel's or a neighbour's) stops every
    // crossing of that likelihood (src/predict/cover_check.hpp).
    bool commit_covers = true;
    // s: kept free between the commit and the latest start of the blocking trajectory (query,
    // first EGM setpoint, controller lag): commit at the last frame before now >= arrival -
    // block_time - margin.
    double deadline_margin = 0.05;
    int min_observations = 6;
    // Fit the drag coefficient k of p'' = g - k|p'|p' (false: gravity only, k = 0).
    bool drag = true;
    // 1/m: a Gaussian prior on k that keeps it defined from the first frames on; sigma 0 = none.
    // 0.0221 is the 0.1 kg, 0.05 m ball with C_d 0.47 in air of 1.2 kg/m^3.
    double drag_prior = 0.0221;
    double drag_prior_sigma = 0.01;
};

// [ball] restitution and friction: how the simulated ball bounces off the shield, the arm and the
// static cell (parry-sim's physical ball, tools/sim/ball_contact.hpp) and nothing else. Like
// [robot.drives] it is not part of cell_hash(): no table depends on it. Defaults and their
// derivation: board/README.md.
struct BallContactConfig {
    double restitution = 0.7;  // normal coefficient of restitution against a rigid, fixed surface
    double friction = 0.6;     // Coulomb coefficient of sliding friction
};

// [table]: how the table is trusted. Not hashed (the key signs tables, it does not shape them).
struct TableSigningConfig {
    // The Ed25519 public key (PEM) every table must be signed with (table_signature.hpp),
    // resolved relative to the cell.toml's folder; empty: tables are not required to be signed.
    char public_key_path[kPathCapacity] = {};
};

struct CellConfig {
    char name[64] = {};
    RobotConfig robot;
    ShieldConfig shield;
    AxisBox protected_object;
    DomeConfig domes;
    double ball_radius = 0.05;       // m
    BallContactConfig ball_contact;  // not hashed
    Obstacle obstacles[kMaxObstacles];
    int obstacle_count = 0;
    CollisionConfig collision;
    PlannerConfig planner;
    EgmConfig egm;                     // not hashed
    CameraConfig camera;               // not hashed
    CanConfig can;                     // not hashed
    RealtimeConfig realtime;           // not hashed
    PerceptionConfig perception;       // not hashed
    TableSigningConfig table_signing;  // not hashed
};

}  // namespace parry
