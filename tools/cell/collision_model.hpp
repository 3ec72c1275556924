#pragma once
// The collision model the offline table builder queries millions of times: robot primitives on
// their links, the shield plate on tool0, and the static cell (floor, pedestal, obstacles), reduced
// at construction to a flat list of primitive pairs in the robot's base frame.
//
// Speed: primitive distances are the hand-written exact closed forms / GJK of cell/distance.hpp,
// not FCL: FCL costs 0.5–3.6 µs per primitive query here, while a whole-robot query over ~20
// pairs costs 0.2–0.4 µs (tests/bench/collision_bench.cpp). A query poses each robot primitive
// once, computes a bounding-sphere lower bound for every pair, evaluates the pair with the smallest
// bound first, and then evaluates exactly only the pairs whose bound (and a second, tighter bound:
// the bounding sphere's centre against the other core) beats the running minimum. No allocation
// per query; queries are const and thread-safe.
//
// Bodies: 0 = base_link, 1..6 = link_1..link_6, 7 = tool0 (the shield and anything else on it).
// Poses are "body frame in the base frame" (base = base_link). base_link is the identity by
// definition, so body 0's primitives are posed once at construction.
//
// Margins (cell.toml [collision], README): a pair is "colliding" when its exact distance is <=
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
// Default self-collision pairs (default_self_pairs(); irb1600.md §3 takes the ROS-I SRDF's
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
#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "cell/distance.hpp"
#include "parry/cell_config.hpp"

namespace parry {

inline constexpr int kCollisionBodyCount = 8;  // base_link, link_1..link_6, tool0
inline constexpr int kBodyBase = 0;
inline constexpr int kBodyTool0 = 7;           // the shield's body
inline constexpr int kMaxRobotPrimitives = 32;  // including the shield
inline constexpr int kMaxCollisionPairs = 1536;  // per-query scratch lives on the stack

enum class PrimitiveKind : std::uint8_t { kSphere = 0, kCapsule = 1, kBox = 2 };

// One robot collision primitive, in its link's frame. Fill from RobotModel's capsules/boxes.
struct LinkPrimitive {
    int link = 0;  // body: 0 base_link, 1..6 link_i, 7 tool0
    PrimitiveKind kind = PrimitiveKind::kCapsule;
    Eigen::Vector3d p0 = Eigen::Vector3d::Zero();  // sphere centre / capsule start / box centre
    Eigen::Vector3d p1 = Eigen::Vector3d::Zero();  // capsule end
    double radius = 0.0;                           // sphere / capsule radius; box: rounding (0)
    Eigen::Vector3d half = Eigen::Vector3d::Zero();            // box half-extents
    Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();    // box axes in the link frame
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

[[nodiscard]] std::vector<BodyPair> default_self_pairs();

struct CollisionModelInput {
    std::vector<LinkPrimitive> robot;  // link frames, exact (no margin included)
    double margin = 0.02;              // m, required gap robot (incl. shield) vs environment
    double self_margin = 0.005;        // m, required gap between two robot primitives

    bool has_shield = true;
    ShieldConfig shield;

    Eigen::Isometry3d T_world_base = Eigen::Isometry3d::Identity();
    double pedestal_height = 0.0;                                 // 0: no pedestal
    Eigen::Vector2d pedestal_half_xy = Eigen::Vector2d::Zero();   // base frame

    std::vector<Obstacle> obstacles;  // world frame
    bool floor = true;                // z_world <= 0 is solid

    std::vector<BodyPair> self_pairs = default_self_pairs();
    BodyMask floor_bodies = kBodiesLink2ToTool0;
    BodyMask pedestal_bodies = kBodiesLink2ToTool0;
    BodyMask obstacle_bodies = kBodiesLink1ToTool0;
};

// Everything from the cell except the robot primitives (which come from RobotModel).
[[nodiscard]] CollisionModelInput collision_input_from_cell(const CellConfig& cell,
                                                            std::vector<LinkPrimitive> robot);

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
    int pair = -1;             // index into pairs(); -1 when the model checks no pair
    double distance = std::numeric_limits<double>::infinity();  // m, 0 when colliding
    [[nodiscard]] bool colliding() const { return pair >= 0 && distance <= 0.0; }
};

class CollisionModel {
public:
    // Throws std::invalid_argument on bad input (link index, negative sizes, too many primitives).
    explicit CollisionModel(const CollisionModelInput& input);

    // Minimum clearance over all checked pairs — a pair's clearance is its exact distance minus
    // its margin, clamped at 0 — so 0 means some pair is within its required gap (or touching /
    // overlapping); +inf if no pair is checked. poses[i] = body i in the base frame (poses[0],
    // base_link, is ignored: it is the identity).
    [[nodiscard]] double clearance(const Eigen::Isometry3d link_poses_in_base[8]) const;
    // min(clearance, cap): exact below cap, and faster, since pairs whose lower bound is >= cap are
    // skipped. Use it when only "is clearance >= cap" matters.
    [[nodiscard]] double clearance_capped(const Eigen::Isometry3d link_poses_in_base[8],
                                          double cap) const;
    // True iff some checked pair has clearance 0 (distance <= its margin). Stops at the first.
    [[nodiscard]] bool in_collision(const Eigen::Isometry3d link_poses_in_base[8]) const;
    // The pair attaining clearance() (ties: lowest pair index among those evaluated).
    [[nodiscard]] ClosestPair closest_pair(const Eigen::Isometry3d link_poses_in_base[8]) const;

    // Same, with the 7 frames of parry::forward_links (link_1..link_6, tool0; base implied).
    [[nodiscard]] double clearance_arm(const Eigen::Isometry3d arm_frames[7]) const;
    [[nodiscard]] double clearance_arm_capped(const Eigen::Isometry3d arm_frames[7],
                                              double cap) const;
    [[nodiscard]] bool in_collision_arm(const Eigen::Isometry3d arm_frames[7]) const;
    [[nodiscard]] ClosestPair closest_pair_arm(const Eigen::Isometry3d arm_frames[7]) const;

    // "why unreachable": e.g. "shield vs obstacle 'pole_a': colliding" or
    // "link_3 vs floor: 0.0412 m".
    [[nodiscard]] std::string describe(const ClosestPair& c) const;
    [[nodiscard]] std::string pair_name(int pair) const;

    // base_link vs obstacles, with `margin` (constant, not part of the queries). +inf if none;
    // 0 means the cell is unusable.
    [[nodiscard]] double static_clearance() const { return static_clearance_; }
    [[nodiscard]] const std::string& static_closest() const { return static_closest_; }

    [[nodiscard]] const std::vector<CollisionPair>& pairs() const { return pairs_; }
    [[nodiscard]] int robot_primitive_count() const { return static_cast<int>(prims_.size()); }
    [[nodiscard]] int primitive_body(int robot_primitive) const { return prims_[robot_primitive].body; }
    [[nodiscard]] const char* primitive_name(int robot_primitive) const;
    [[nodiscard]] const geom::Shape& environment_shape(int obstacle) const { return obstacles_[obstacle]; }

    // The robot primitives posed in the base frame (for drawings and tests). `out` holds
    // robot_primitive_count() shapes.
    void posed_primitives(const Eigen::Isometry3d link_poses_in_base[8], geom::Shape* out) const;

    // Clearance of one pair (exact distance − its margin, >= 0) for already posed primitives,
    // without pruning; for tests and reports.
    [[nodiscard]] double pair_distance(const geom::Shape* posed, int pair) const;

private:
    struct Prim {
        geom::Shape local;        // in the body frame, exact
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
    void pose_all(PoseRef poses, geom::Shape* out, Bound* bounds) const;
    double query(PoseRef poses, double cap, int* which) const;

    std::vector<Prim> prims_;
    std::vector<std::string> names_;       // per robot primitive
    std::vector<geom::Shape> obstacles_;   // base frame
    std::vector<Bound> obstacle_bounds_;
    std::vector<std::string> obstacle_names_;
    geom::Shape pedestal_;
    Bound pedestal_bound_{};
    geom::HalfSpace floor_;
    std::vector<CollisionPair> pairs_;
    double static_clearance_ = std::numeric_limits<double>::infinity();
    std::string static_closest_;
};

}  // namespace parry
