#pragma once
// The collision model shared by the offline table builder (millions of queries) and the firmware
// (online certification of the trajectories it generates): robot primitives on their links, the
// shield plate on tool0, and the static cell (floor, pedestal, obstacles), reduced at build time
// to a flat list of primitive pairs in the robot's base frame.
//
// Firmware-grade: fixed capacities (kMaxRobotPrimitives, kMaxObstacles,
// kMaxCollisionPairs), no allocation, no exceptions, no RTTI; build() reports bad input as a
// CollisionModelStatus plus an ErrorText. Queries are const, thread-safe and allocation-free, and
// their per-query scratch lives on the stack (about 10 KB).
//
// Speed: primitive distances are the hand-written exact closed forms / GJK of
// parry/collision_distance.hpp, not FCL: FCL costs 0.5–3.6 µs per primitive query here, while a
// whole-robot query over ~20 pairs costs 0.2–0.4 µs (tests/bench/collision_bench.cpp): bounds
// prune most pairs (src/core/collision_model.cpp).
//
// Bodies: 0 = base_link, 1..6 = link_1..link_6, 7 = tool0 (the shield and anything else on it).
// Poses are "body frame in the base frame" (base = base_link). base_link is the identity by
// definition, so body 0's primitives are posed once at build time.
//
// Margins (cell.toml [collision], board/README.md): a pair is "colliding" when its exact distance is <=
// its required gap, and clearance() reports the distance left beyond that gap:
//   * `margin` for robot vs floor, pedestal and obstacles (dress pack, cables, tracking error);
//     it applies to every robot primitive, the shield included;
//   * `self_margin` for robot vs robot pairs (the primitives already enclose the housings).
//
// Conservative modelling choices (each one only ever makes the robot look closer to a collision):
//   * the shield is an exact box (side × side × thickness) on tool0, front face at tool0 z =
//     offset, back face at offset − thickness, centred on the tool0 z axis.
//   * a vertical obstacle cylinder is modelled as the capsule on its axis from foot to top with the
//     cylinder's radius. The capsule contains the cylinder (it only adds a hemisphere of that radius
//     above the top and below the foot), so capsule distance <= cylinder distance.
//   * the pedestal is the box pedestal_half_xy × [−pedestal_height, 0] in the base frame.
//
// Default self-collision pairs (kDefaultSelfPairs; irb1600.md §3 takes the ROS-I SRDF's
// disabled list: base_link–link_1/link_2, link_2–link_4/5/6, link_3–link_5/6, adjacent links):
//   base_link, link_1  vs  link_3, link_4, link_5, link_6, shield
//   link_2, link_3, link_4 vs shield (link_3–shield is not in §3: with J5 bent back the plate
//                                    swings towards the elbow. link_4–shield needs the URDF's
//                                    forearm box, which stops at the J5 axis; the J5 housing is a
//                                    J5-coaxial capsule on link_5. The plate meets the box only
//                                    when J5 folds it back past about 90 degrees)
// Not checked by default:
//   shield vs link_5 / link_6 — rigidly related: the J5 housing capsule is coaxial with J5, so
//     the plate's back face keeps a constant 0.009 m from it, and link_6's capsule overlaps the
//     plate (the plate sits on the flange). Checking link_6 would make every pose "in collision".
// Default environment pairs (bit masks over bodies, changeable in the input):
//   floor, pedestal vs bodies 2..7 (link_1 only spins about the base z axis: constant distance)
//   obstacles       vs bodies 1..7 (base_link vs obstacles is static: static_clearance())
//
// Certifying a motion (certify_motion): the motion is sampled at a period h short enough that no
// joint can travel more than max_step_rad between two samples at its velocity limit v_j; a
// clearance of at least min_clearance + swept_margin(h) at every sample then proves clearance >=
// min_clearance at every instant: a certificate, not a sampled hope — as long as the motion keeps
// within the velocity limits between samples (the sample spacing is checked against them). The
// proof, and the margin for the sim cell's arm, are beside swept_margin in
// src/core/collision_model.cpp.
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>

#include "parry/cell_config.hpp"
#include "parry/collision_distance.hpp"
#include "parry/error_text.hpp"
#include "parry/joints.hpp"
#include "parry/kinematics.hpp"

namespace parry {

inline constexpr int kCollisionBodyCount = 8;  // base_link, link_1..link_6, tool0
inline constexpr int kBodyBase = 0;
inline constexpr int kBodyTool0 = 7;            // the shield's body
inline constexpr int kMaxRobotPrimitives = 32;  // including the shield
// Every robot pair plus every robot primitive against the floor, the pedestal and each obstacle:
// the most any input can produce, so building never runs out of pairs.
inline constexpr int kMaxCollisionPairs =
    kMaxRobotPrimitives * (kMaxRobotPrimitives - 1) / 2 + kMaxRobotPrimitives * (2 + kMaxObstacles);

enum class PrimitiveKind : std::uint8_t { kSphere = 0, kCapsule = 1, kBox = 2 };

// One robot collision primitive, in its link's frame. The host fills these from the URDF
// (link_primitives in tools/cell/cell_setup.hpp).
struct LinkPrimitive {
    int link = 0;  // body: 0 base_link, 1..6 link_i, 7 tool0
    PrimitiveKind kind = PrimitiveKind::kCapsule;
    Eigen::Vector3d p0 = Eigen::Vector3d::Zero();            // sphere centre / capsule start / box centre
    Eigen::Vector3d p1 = Eigen::Vector3d::Zero();            // capsule end
    double radius = 0.0;                                     // sphere / capsule radius; box: rounding (0)
    Eigen::Vector3d half = Eigen::Vector3d::Zero();          // box half-extents
    Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // box axes in the link frame
};

struct BodyPair {
    std::uint8_t a = 0;
    std::uint8_t b = 0;
};

// Bit i = body i.
using BodyMask = std::uint16_t;
[[nodiscard]] constexpr BodyMask body_bit(int body) { return static_cast<BodyMask>(1u << body); }
inline constexpr BodyMask kBodiesLink2ToTool0 = 0xFC;  // bodies 2..7
inline constexpr BodyMask kBodiesLink1ToTool0 = 0xFE;  // bodies 1..7

inline constexpr std::array<BodyPair, 13> kDefaultSelfPairs = {{
    {0, 3},
    {0, 4},
    {0, 5},
    {0, 6},
    {0, 7},
    {1, 3},
    {1, 4},
    {1, 5},
    {1, 6},
    {1, 7},
    {2, 7},
    {3, 7},
    {4, 7},
}};
[[nodiscard]] constexpr std::span<const BodyPair> default_self_pairs() { return kDefaultSelfPairs; }

// What build() reads. The spans are read during build() only: their storage need not outlive it.
struct CollisionModelInput {
    std::span<const LinkPrimitive> robot;  // link frames, exact (no margin included)
    double margin = 0.02;                  // m, required gap robot (incl. shield) vs environment
    double self_margin = 0.005;            // m, required gap between two robot primitives

    bool has_shield = true;
    ShieldConfig shield;

    Eigen::Isometry3d T_world_base = Eigen::Isometry3d::Identity();
    double pedestal_height = 0.0;                                // 0: no pedestal
    Eigen::Vector2d pedestal_half_xy = Eigen::Vector2d::Zero();  // base frame

    std::span<const Obstacle> obstacles;  // world frame, at most kMaxObstacles
    bool floor = true;                    // z_world <= 0 is solid

    std::span<const BodyPair> self_pairs = kDefaultSelfPairs;
    BodyMask floor_bodies = kBodiesLink2ToTool0;
    BodyMask pedestal_bodies = kBodiesLink2ToTool0;
    BodyMask obstacle_bodies = kBodiesLink1ToTool0;

    // For the joint-space queries (clearance(q), certify_motion): the arm the primitives sit on,
    // and its joint speed limits (rad/s; all zero: certify_motion refuses every motion).
    ArmGeometry geometry = irb1600_6_12_geometry();
    JointVector max_velocity = JointVector::Zero();
};

// Everything from the cell except the robot primitives and the arm's lengths (the URDF's). The
// result refers to cell.obstacles and to `robot`.
[[nodiscard]] CollisionModelInput collision_input_from_cell(const CellConfig& cell, const ArmGeometry& geometry,
                                                            std::span<const LinkPrimitive> robot);

enum class CollisionModelStatus : std::uint8_t {
    kOk = 0,
    kInvalidInput = 1,  // a non-finite or negative size, a body index out of 0..7, ...
    kOverCapacity = 2,  // more than kMaxRobotPrimitives primitives or kMaxObstacles obstacles
};

enum class PairKind : std::uint8_t { kSelf = 0, kFloor = 1, kPedestal = 2, kObstacle = 3 };

// One checked primitive pair. `a` is always a robot primitive index; `b` is a robot primitive
// (kSelf), an obstacle index (kObstacle), or unused.
struct CollisionPair {
    PairKind kind = PairKind::kSelf;
    int a = 0;
    int b = 0;
    double margin = 0.0;  // m, required gap: subtracted from the exact distance
};

struct ClosestPair {
    int pair = -1;                                              // index into pairs(); -1 when the model checks no pair
    double distance = std::numeric_limits<double>::infinity();  // m, 0 when colliding
    [[nodiscard]] bool colliding() const { return pair >= 0 && distance <= 0.0; }
};

// A pair's name or a query's explanation, as a value.
struct CollisionText {
    char text[128] = {};
    [[nodiscard]] const char* c_str() const { return text; }
};

enum class CertifyStatus : std::uint8_t {
    kCertified = 0,        // clearance >= min_clearance at every instant of the motion
    kColliding = 1,        // a sample lacks min_clearance + swept margin: `time` is the first
    kBudgetExceeded = 2,   // the motion needs more than max_samples samples; nothing evaluated
    kTooFast = 3,          // two samples farther apart than the joint speed limits allow
    kInvalidArgument = 4,  // a non-finite or non-positive argument or position, or no speed limits
};

struct CertifyResult {
    CertifyStatus status = CertifyStatus::kInvalidArgument;
    double time = 0.0;           // s, kColliding / kTooFast / a non-finite position: that sample's
                                 // time; the motion before the previous sample is certified
    int samples = 0;             // how many the motion needs (kBudgetExceeded: at least that)
    double sample_period = 0.0;  // s, between two samples
    double swept_margin = 0.0;   // m, required at every sample beyond min_clearance
};

class CollisionModel {
public:
    // An empty model: no pair, clearance +inf, until build() succeeds.
    CollisionModel() = default;

    // On failure the model is left empty and `error` says what is wrong.
    [[nodiscard]] CollisionModelStatus build(const CollisionModelInput& input, ErrorText& error);

    // Minimum clearance over all checked pairs — a pair's clearance is its exact distance minus
    // its margin, clamped at 0 — so 0 means some pair is within its required gap (or touching /
    // overlapping); +inf if no pair is checked. poses[i] = body i in the base frame (poses[0],
    // base_link, is ignored: it is the identity).
    [[nodiscard]] double clearance(const Eigen::Isometry3d link_poses_in_base[8]) const;
    // min(clearance, cap): exact below cap, and faster, since pairs whose lower bound is >= cap are
    // skipped. Use it when only "is clearance >= cap" matters.
    [[nodiscard]] double clearance_capped(const Eigen::Isometry3d link_poses_in_base[8], double cap) const;
    // True iff some checked pair has clearance 0 (distance <= its margin). Stops at the first.
    [[nodiscard]] bool in_collision(const Eigen::Isometry3d link_poses_in_base[8]) const;
    // The pair attaining clearance() (ties: lowest pair index among those evaluated).
    [[nodiscard]] ClosestPair closest_pair(const Eigen::Isometry3d link_poses_in_base[8]) const;

    // Same, with the 7 frames of parry::forward_links (link_1..link_6, tool0; base implied).
    [[nodiscard]] double clearance_arm(const Eigen::Isometry3d arm_frames[7]) const;
    [[nodiscard]] double clearance_arm_capped(const Eigen::Isometry3d arm_frames[7], double cap) const;
    [[nodiscard]] bool in_collision_arm(const Eigen::Isometry3d arm_frames[7]) const;
    [[nodiscard]] ClosestPair closest_pair_arm(const Eigen::Isometry3d arm_frames[7]) const;

    // Same, at a joint configuration of the input's arm geometry.
    [[nodiscard]] double clearance(const JointVector& q) const;
    [[nodiscard]] double clearance_capped(const JointVector& q, double cap) const;

    // Certifies the motion position_at(t), t in [0, duration] (position_at: double -> JointVector,
    // a motion within the input's max_velocity): see the file comment for why the samples prove
    // clearance >= min_clearance between them too. At most max_samples calls of position_at and
    // capped clearance queries, each of bounded time: a bounded-time check.
    template <class StateAt>
    [[nodiscard]] CertifyResult certify_motion(const StateAt& position_at, double duration, double max_step_rad,
                                               double min_clearance, int max_samples) const;
    // R_j, m: no robot point distal of joint j (1..6) is farther from its axis.
    [[nodiscard]] double lever_arm(int joint) const { return lever_arm_[joint - 1]; }
    // ½ h Σ_j R_j v_j, m: how far the robot can get from the nearer of two samples h apart.
    [[nodiscard]] double swept_margin(double sample_period) const;

    // "why unreachable": e.g. "shield vs obstacle 'pole_a': colliding" or
    // "link_3 vs floor: 0.0412 m".
    [[nodiscard]] CollisionText describe(const ClosestPair& c) const;
    [[nodiscard]] CollisionText pair_name(int pair) const;

    // base_link vs obstacles, with `margin` (constant, not part of the queries). +inf if none;
    // 0 means the cell is unusable.
    [[nodiscard]] double static_clearance() const { return static_clearance_; }
    [[nodiscard]] const char* static_closest() const { return static_closest_.c_str(); }

    [[nodiscard]] std::span<const CollisionPair> pairs() const {
        return {pairs_, static_cast<std::size_t>(pair_count_)};
    }
    [[nodiscard]] int robot_primitive_count() const { return prim_count_; }
    [[nodiscard]] int primitive_body(int robot_primitive) const { return prims_[robot_primitive].body; }
    [[nodiscard]] const char* primitive_name(int robot_primitive) const { return names_[robot_primitive]; }
    [[nodiscard]] const geom::Shape& environment_shape(int obstacle) const { return obstacles_[obstacle]; }

    // The robot primitives posed in the base frame (for drawings and tests). `out` holds
    // robot_primitive_count() shapes.
    void posed_primitives(const Eigen::Isometry3d link_poses_in_base[8], geom::Shape* out) const;

    // Clearance of one pair (exact distance − its margin, >= 0) for already posed primitives,
    // without pruning; for tests and reports.
    [[nodiscard]] double pair_distance(const geom::Shape* posed, int pair) const;

private:
    static constexpr int kPrimitiveNameCapacity = 16;  // "link_3[31]"
    static constexpr int kObstacleNameCapacity = static_cast<int>(sizeof(Obstacle{}.name));

    struct Prim {
        geom::Shape local;  // in the body frame, exact
        int body = 0;
        bool shield = false;
        double bound_radius = 0;  // bounding sphere radius about bound_centre (incl. radius)
        Eigen::Vector3d bound_centre = Eigen::Vector3d::Zero();  // body frame
    };
    struct Bound {
        Eigen::Vector3d centre;
        double radius;
    };

    using PoseRef = const Eigen::Isometry3d* const*;
    void clear();
    [[nodiscard]] CollisionModelStatus reject(CollisionModelStatus status, ErrorText& error, const char* what);
    [[nodiscard]] bool add_primitive(const LinkPrimitive& lp);
    void name_primitives();
    void compute_lever_arms();
    void pose_all(PoseRef poses, geom::Shape* out, Bound* bounds) const;
    [[nodiscard]] double query(PoseRef poses, double cap, int* which) const;

    Prim prims_[kMaxRobotPrimitives];
    char names_[kMaxRobotPrimitives][kPrimitiveNameCapacity] = {};
    int prim_count_ = 0;
    geom::Shape obstacles_[kMaxObstacles];  // base frame
    Bound obstacle_bounds_[kMaxObstacles] = {};
    char obstacle_names_[kMaxObstacles][kObstacleNameCapacity] = {};
    int obstacle_count_ = 0;
    geom::Shape pedestal_;
    Bound pedestal_bound_{};
    geom::HalfSpace floor_;
    CollisionPair pairs_[kMaxCollisionPairs];
    int pair_count_ = 0;
    double static_clearance_ = std::numeric_limits<double>::infinity();
    CollisionText static_closest_;
    ArmGeometry geometry_;
    JointVector max_velocity_ = JointVector::Zero();
    double lever_arm_[kJointCount] = {};
};

template <class StateAt>
CertifyResult CollisionModel::certify_motion(const StateAt& position_at, double duration, double max_step_rad,
                                             double min_clearance, int max_samples) const {
    // A joint exactly at its speed limit reaches v_j·h only up to rounding.
    constexpr double kSpacingSlack = 1e-9;  // rad
    CertifyResult result;
    const double fastest = max_velocity_.maxCoeff();
    if (!(std::isfinite(duration) && duration >= 0.0 && std::isfinite(max_step_rad) && max_step_rad > 0.0 &&
          std::isfinite(min_clearance) && min_clearance >= 0.0 && max_samples >= 1 && fastest > 0.0)) {
        return result;
    }
    const double intervals = std::ceil(duration / (max_step_rad / fastest));
    if (!(intervals + 1.0 <= static_cast<double>(max_samples))) {
        result.status = CertifyStatus::kBudgetExceeded;
        result.samples = intervals + 1.0 < static_cast<double>(std::numeric_limits<int>::max())
                             ? static_cast<int>(intervals) + 1
                             : std::numeric_limits<int>::max();
        return result;
    }
    const int last = static_cast<int>(intervals);
    result.samples = last + 1;
    result.sample_period = last > 0 ? duration / intervals : 0.0;
    result.swept_margin = swept_margin(result.sample_period);
    const double required = min_clearance + result.swept_margin;
    JointVector previous = JointVector::Zero();
    double previous_time = 0.0;
    for (int k = 0; k <= last; ++k) {
        const double t = k == last ? duration : k * result.sample_period;
        const JointVector q = position_at(t);
        result.time = t;
        if (!q.allFinite()) {
            result.status = CertifyStatus::kInvalidArgument;
            return result;
        }
        if (k > 0 &&
            !(((q - previous).cwiseAbs().array() <= max_velocity_.array() * (t - previous_time) + kSpacingSlack)
                  .all())) {
            result.status = CertifyStatus::kTooFast;
            return result;
        }
        if (clearance_capped(q, required) < required) {
            result.status = CertifyStatus::kColliding;
            return result;
        }
        previous = q;
        previous_time = t;
    }
    result.status = CertifyStatus::kCertified;
    result.time = duration;
    return result;
}

}  // namespace parry
