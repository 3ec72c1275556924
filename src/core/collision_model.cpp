// The collision model of include/parry/collision_model.hpp: primitives, poses, distance queries.
#include "parry/collision_model.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <new>

#include "core/collision_distance_kernels.hpp"

namespace parry {

namespace collision_detail {

inline constexpr const char* kBodyNames[kCollisionBodyCount] = {"base_link", "link_1", "link_2", "link_3",
                                                                "link_4",    "link_5", "link_6", "tool0"};

// Affine maps written out on the 4×4 column-major storage: Eigen's Block-of-Transform products
// go through a non-inlined generic path with store-forwarding stalls (3× slower here).
void xform_point(const double* m, const Eigen::Vector3d& v, Eigen::Vector3d& out) {
    out[0] = m[0] * v[0] + m[4] * v[1] + m[8] * v[2] + m[12];
    out[1] = m[1] * v[0] + m[5] * v[1] + m[9] * v[2] + m[13];
    out[2] = m[2] * v[0] + m[6] * v[1] + m[10] * v[2] + m[14];
}

void xform_axes(const double* m, const Eigen::Matrix3d& a, Eigen::Matrix3d& out) {
    for (int c = 0; c < 3; ++c) {
        const double x = a(0, c);
        const double y = a(1, c);
        const double z = a(2, c);
        out(0, c) = m[0] * x + m[4] * y + m[8] * z;
        out(1, c) = m[1] * x + m[5] * y + m[9] * z;
        out(2, c) = m[2] * x + m[6] * y + m[10] * z;
    }
}

// Distance from a point to a core (its sweep radius not subtracted); 0 for point cores is never
// needed since a point core's bounding sphere is already exact.
double point_core(const Eigen::Vector3d& p, const geom::Shape& y) {
    switch (y.kind) {
        case geom::CoreKind::kPoint: return (p - y.a).norm();
        case geom::CoreKind::kSegment: return std::sqrt(geom::kernels::point_segment_sq(p, y.a, y.b));
        case geom::CoreKind::kBox: return std::sqrt(geom::kernels::point_box_sq(p, y.a, y.axes, y.half));
    }
    return 0.0;
}

// A second, tighter lower bound for pairs whose bounding spheres overlap: x lies inside its
// bounding sphere (centre xc, radius xr), so dist(x, y) >= dist(xc, core y) − xr − y.radius,
// and symmetrically. Only elongated cores (segments, boxes) gain from it.
double refined_bound(const geom::Shape& x, const Eigen::Vector3d& xc, double xr, const geom::Shape& y,
                     const Eigen::Vector3d& yc, double yr) {
    double lb = -std::numeric_limits<double>::infinity();
    if (y.kind != geom::CoreKind::kPoint) lb = point_core(xc, y) - xr - y.radius;
    if (x.kind != geom::CoreKind::kPoint) lb = std::max(lb, point_core(yc, x) - yr - x.radius);
    return lb;
}

// base_link is never transformed (pose_all skips it), so its slot stays empty.
struct PoseTable {
    const Eigen::Isometry3d* p[kCollisionBodyCount] = {};
};
PoseTable from_arm(const Eigen::Isometry3d* frames) {
    PoseTable t;
    for (int i = 1; i < kCollisionBodyCount; ++i) t.p[i] = &frames[i - 1];
    return t;
}

}  // namespace collision_detail

CollisionModelInput collision_input_from_cell(const CellConfig& cell, const ArmGeometry& geometry,
                                              std::span<const LinkPrimitive> robot) {
    CollisionModelInput in;
    in.robot = robot;
    in.margin = cell.collision.margin;
    in.self_margin = cell.collision.self_margin;
    in.has_shield = true;
    in.shield = cell.shield;
    in.T_world_base = cell.robot.T_world_base();
    in.pedestal_height = cell.robot.pedestal_height;
    in.pedestal_half_xy = cell.robot.pedestal_half_xy;
    const int n = std::clamp(cell.obstacle_count, 0, kMaxObstacles);
    in.obstacles = std::span<const Obstacle>(cell.obstacles, static_cast<std::size_t>(n));
    in.floor = cell.collision.floor;
    in.geometry = geometry;
    in.max_velocity = cell.robot.limits.velocity;
    return in;
}

void CollisionModel::clear() {
    prim_count_ = 0;
    obstacle_count_ = 0;
    pair_count_ = 0;
    static_clearance_ = std::numeric_limits<double>::infinity();
    static_closest_ = CollisionText{};
}

CollisionModelStatus CollisionModel::reject(CollisionModelStatus status, ErrorText& error, const char* what) {
    clear();
    error.set("collision model: %s", what);
    return status;
}

bool CollisionModel::add_primitive(const LinkPrimitive& lp) {
    Prim p;
    p.body = lp.link;
    const double r = lp.radius;
    switch (lp.kind) {
        case PrimitiveKind::kSphere:
            p.local = geom::sphere(lp.p0, r);
            p.bound_centre = lp.p0;
            p.bound_radius = r;
            break;
        case PrimitiveKind::kCapsule:
            p.local = geom::capsule(lp.p0, lp.p1, r);
            p.bound_centre = 0.5 * (lp.p0 + lp.p1);
            p.bound_radius = 0.5 * (lp.p1 - lp.p0).norm() + r;
            break;
        case PrimitiveKind::kBox:
            p.local = geom::box(lp.p0, lp.rotation, lp.half, r);
            p.bound_centre = lp.p0;
            p.bound_radius = lp.half.norm() + r;
            break;
        default: return false;
    }
    prims_[prim_count_++] = p;
    return true;
}

void CollisionModel::name_primitives() {
    int per_body[kCollisionBodyCount] = {};
    for (int i = 0; i < prim_count_; ++i) per_body[prims_[i].body] += !prims_[i].shield;
    for (int i = 0; i < prim_count_; ++i) {
        const Prim& p = prims_[i];
        char* name = names_[i];
        if (p.shield) {
            std::snprintf(name, kPrimitiveNameCapacity, "shield");
        } else if (per_body[p.body] > 1) {
            int k = 0;
            for (int j = 0; j < i; ++j) k += (!prims_[j].shield && prims_[j].body == p.body);
            std::snprintf(name, kPrimitiveNameCapacity, "%s[%d]", collision_detail::kBodyNames[p.body], k);
        } else {
            std::snprintf(name, kPrimitiveNameCapacity, "%s", collision_detail::kBodyNames[p.body]);
        }
    }
}

void CollisionModel::compute_lever_arms() {
    // Body k's frame origin lies on joint k's axis (k = 1..6); tool0 shares link_6's origin. The
    // offset between consecutive origins is rigid, so its length at q = 0 holds everywhere.
    Eigen::Isometry3d frames[kArmFrameCount];
    forward_links(geometry_, JointVector::Zero(), frames);
    double offset[kCollisionBodyCount] = {};  // offset[k]: origin k to origin k + 1 (k = 1..6)
    for (int k = 1; k + 1 < kCollisionBodyCount; ++k) {
        offset[k] = (frames[k].translation() - frames[k - 1].translation()).norm();
    }
    double reach[kCollisionBodyCount];  // farthest primitive point from its body's origin
    for (double& r : reach) r = -1.0;   // no primitive
    for (int i = 0; i < prim_count_; ++i) {
        const Prim& p = prims_[i];
        reach[p.body] = std::max(reach[p.body], p.bound_centre.norm() + p.bound_radius);
    }
    for (int j = 1; j <= kJointCount; ++j) {
        double chain = 0.0;
        double arm = 0.0;
        for (int k = j; k < kCollisionBodyCount; ++k) {
            if (reach[k] >= 0.0) arm = std::max(arm, chain + reach[k]);
            chain += offset[k];
        }
        lever_arm_[j - 1] = arm;
    }
}

CollisionModelStatus CollisionModel::build(const CollisionModelInput& in, ErrorText& error) {
    using Eigen::Isometry3d;
    using Eigen::Matrix3d;
    using Eigen::Vector3d;
    constexpr CollisionModelStatus kInvalid = CollisionModelStatus::kInvalidInput;
    clear();
    error = ErrorText{};
    if (!(std::isfinite(in.margin) && in.margin >= 0.0)) return reject(kInvalid, error, "margin must be >= 0");
    if (!(std::isfinite(in.self_margin) && in.self_margin >= 0.0)) {
        return reject(kInvalid, error, "self_margin must be >= 0");
    }
    if (!(in.max_velocity.allFinite() && (in.max_velocity.array() >= 0.0).all())) {
        return reject(kInvalid, error, "joint speed limits must be finite and >= 0");
    }
    geometry_ = in.geometry;
    max_velocity_ = in.max_velocity;

    // ---- robot primitives
    const std::size_t robot_capacity = kMaxRobotPrimitives - (in.has_shield ? 1 : 0);
    if (in.robot.size() > robot_capacity) {
        return reject(CollisionModelStatus::kOverCapacity, error, "too many robot primitives (kMaxRobotPrimitives)");
    }
    for (const LinkPrimitive& lp : in.robot) {
        if (lp.link < 0 || lp.link >= kCollisionBodyCount) {
            return reject(kInvalid, error, "primitive link index not in 0..7");
        }
        if (!(lp.p0.allFinite() && lp.p1.allFinite() && lp.half.allFinite() && std::isfinite(lp.radius))) {
            return reject(kInvalid, error, "primitive has a non-finite number");
        }
        if (lp.radius < 0.0) return reject(kInvalid, error, "primitive radius must be >= 0");
        if (lp.kind == PrimitiveKind::kBox) {
            if (!(lp.half.array() >= 0.0).all()) {
                return reject(kInvalid, error, "box half-extents must be >= 0");
            }
            if (!((lp.rotation.transpose() * lp.rotation - Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-9)) {
                return reject(kInvalid, error, "box rotation must be orthonormal");
            }
        }
        if (!add_primitive(lp)) return reject(kInvalid, error, "unknown primitive kind");
    }
    if (in.has_shield) {
        const ShieldConfig& s = in.shield;
        if (!(std::isfinite(s.side) && s.side > 0.0)) return reject(kInvalid, error, "shield side must be > 0");
        if (!(std::isfinite(s.thickness) && s.thickness >= 0.0)) {
            return reject(kInvalid, error, "shield thickness must be >= 0");
        }
        if (!std::isfinite(s.offset)) return reject(kInvalid, error, "shield offset must be finite");
        Prim p;
        p.body = kBodyTool0;
        p.shield = true;
        const Vector3d centre(0.0, 0.0, s.offset - 0.5 * s.thickness);
        const Vector3d half(0.5 * s.side, 0.5 * s.side, 0.5 * s.thickness);
        p.local = geom::box(centre, Matrix3d::Identity(), half, 0.0);
        p.bound_centre = centre;
        p.bound_radius = half.norm();
        prims_[prim_count_++] = p;
    }
    name_primitives();

    // ---- environment, in the base frame
    const Isometry3d T_base_world = in.T_world_base.inverse();
    const Matrix3d R = T_base_world.linear();
    {
        // world z <= 0  <=>  (R_wb^T e_z) · x_b <= −t_wb.z
        const Vector3d n = in.T_world_base.linear().transpose() * Vector3d::UnitZ();
        floor_.normal = n.normalized();
        floor_.offset = -in.T_world_base.translation().z();
    }
    const bool has_pedestal =
        in.pedestal_height > 0.0 && in.pedestal_half_xy.x() > 0.0 && in.pedestal_half_xy.y() > 0.0;
    if (has_pedestal) {
        const Vector3d c(0.0, 0.0, -0.5 * in.pedestal_height);
        const Vector3d h(in.pedestal_half_xy.x(), in.pedestal_half_xy.y(), 0.5 * in.pedestal_height);
        pedestal_ = geom::box(c, Matrix3d::Identity(), h, 0.0);
        pedestal_bound_ = {c, h.norm()};
    }
    if (in.obstacles.size() > static_cast<std::size_t>(kMaxObstacles)) {
        return reject(CollisionModelStatus::kOverCapacity, error, "too many obstacles (kMaxObstacles)");
    }
    for (const Obstacle& o : in.obstacles) {
        geom::Shape s;
        Bound b{};
        if (o.kind == ObstacleKind::kCylinder) {
            if (!(std::isfinite(o.radius) && o.radius > 0.0 && std::isfinite(o.height) && o.height >= 0.0 &&
                  o.center.allFinite())) {
                return reject(kInvalid, error, "obstacle cylinder needs radius > 0, height >= 0");
            }
            // Conservative: the capsule on the axis foot→top with the cylinder's radius contains
            // the cylinder.
            const Vector3d foot = T_base_world * o.center;
            const Vector3d top = T_base_world * Vector3d(o.center + Vector3d(0.0, 0.0, o.height));
            s = geom::capsule(foot, top, o.radius);
            b = {0.5 * (foot + top), 0.5 * o.height + o.radius};
        } else {
            if (!((o.half.array() >= 0.0).all() && o.half.allFinite() && o.center.allFinite())) {
                return reject(kInvalid, error, "obstacle box half-extents must be >= 0");
            }
            const Vector3d c = T_base_world * o.center;
            s = geom::box(c, R, o.half, 0.0);  // world axes seen from the base frame
            b = {c, o.half.norm()};
        }
        obstacles_[obstacle_count_] = s;
        obstacle_bounds_[obstacle_count_] = b;
        std::snprintf(obstacle_names_[obstacle_count_], kObstacleNameCapacity, "%.*s", kObstacleNameCapacity - 1,
                      o.name);
        ++obstacle_count_;
    }

    // ---- pairs (kMaxCollisionPairs holds every pair these loops can make)
    const int np = prim_count_;
    bool seen[kMaxRobotPrimitives][kMaxRobotPrimitives] = {};
    for (const BodyPair& bp : in.self_pairs) {
        if (bp.a >= kCollisionBodyCount || bp.b >= kCollisionBodyCount) {
            return reject(kInvalid, error, "self pair body not in 0..7");
        }
        if (bp.a == bp.b) continue;
        for (int i = 0; i < np; ++i) {
            if (prims_[i].body != bp.a) continue;
            for (int j = 0; j < np; ++j) {
                if (prims_[j].body != bp.b) continue;
                const int lo = std::min(i, j);
                const int hi = std::max(i, j);
                if (seen[lo][hi]) continue;
                seen[lo][hi] = true;
                pairs_[pair_count_++] = {PairKind::kSelf, lo, hi, in.self_margin};
            }
        }
    }
    for (int i = 0; i < np; ++i) {
        const BodyMask bit = body_bit(prims_[i].body);
        if (in.floor && (in.floor_bodies & bit)) {
            pairs_[pair_count_++] = {PairKind::kFloor, i, 0, in.margin};
        }
        if (has_pedestal && (in.pedestal_bodies & bit)) {
            pairs_[pair_count_++] = {PairKind::kPedestal, i, 0, in.margin};
        }
        for (int k = 0; k < obstacle_count_; ++k) {
            if (in.obstacle_bodies & bit) pairs_[pair_count_++] = {PairKind::kObstacle, i, k, in.margin};
        }
    }

    // ---- static: base_link primitives vs obstacles
    for (int i = 0; i < np; ++i) {
        if (prims_[i].body != kBodyBase) continue;
        for (int k = 0; k < obstacle_count_; ++k) {
            const double d = geom::kernels::distance(prims_[i].local, obstacles_[k], in.margin);
            if (d < static_clearance_) {
                static_clearance_ = d;
                std::snprintf(static_closest_.text, sizeof static_closest_.text, "%s vs obstacle '%s'", names_[i],
                              obstacle_names_[k]);
            }
        }
    }
    compute_lever_arms();
    return CollisionModelStatus::kOk;
}

void CollisionModel::pose_all(PoseRef poses, geom::Shape* out, Bound* bounds) const {
    // The bounding-sphere centre is the core's centre (sphere centre, box centre, capsule
    // midpoint), so it comes from the posed core for free.
    for (int i = 0; i < prim_count_; ++i) {
        const Prim& p = prims_[i];
        // `out` may be raw storage: construct (Shape is trivially destructible).
        geom::Shape& s = *new (static_cast<void*>(out + i)) geom::Shape(p.local);
        bounds[i].radius = p.bound_radius;
        if (p.body == kBodyBase) {  // base_link is the base frame: nothing to transform
            bounds[i].centre = p.bound_centre;
            continue;
        }
        const double* m = poses[p.body]->data();
        collision_detail::xform_point(m, p.local.a, s.a);
        switch (p.local.kind) {
            case geom::CoreKind::kPoint: bounds[i].centre = s.a; break;
            case geom::CoreKind::kSegment:
                collision_detail::xform_point(m, p.local.b, s.b);
                bounds[i].centre = 0.5 * (s.a + s.b);
                break;
            case geom::CoreKind::kBox:
                collision_detail::xform_axes(m, p.local.axes, s.axes);
                bounds[i].centre = s.a;
                break;
        }
    }
}

double CollisionModel::pair_distance(const geom::Shape* posed, int pair) const {
    const CollisionPair& cp = pairs_[pair];
    switch (cp.kind) {
        case PairKind::kSelf: return geom::kernels::distance(posed[cp.a], posed[cp.b], cp.margin);
        case PairKind::kFloor: return geom::kernels::distance(posed[cp.a], floor_, cp.margin);
        case PairKind::kPedestal: return geom::kernels::distance(posed[cp.a], pedestal_, cp.margin);
        case PairKind::kObstacle: return geom::kernels::distance(posed[cp.a], obstacles_[cp.b], cp.margin);
    }
    return 0.0;
}

// A query poses each robot primitive once, computes a bounding-sphere lower bound for every pair,
// evaluates the pair with the smallest bound first, and then evaluates exactly only the pairs whose
// bound (and a second, tighter bound: the bounding sphere's centre against the other core) beats
// the running minimum.
double CollisionModel::query(PoseRef poses, double cap, int* which) const {
    using collision_detail::refined_bound;
    // Raw storage: default-constructing kMaxRobotPrimitives shapes would cost more than posing.
    union Slot {
        Slot() {}
        geom::Shape shape;
    };
    Slot slots[kMaxRobotPrimitives];
    geom::Shape* posed = &slots[0].shape;
    static_assert(sizeof(Slot) == sizeof(geom::Shape));
    Bound bounds[kMaxRobotPrimitives];
    pose_all(poses, posed, bounds);

    const int n = pair_count_;
    auto lower_bound = [&](int i) {
        const CollisionPair& cp = pairs_[i];
        const Bound& a = bounds[cp.a];
        switch (cp.kind) {
            case PairKind::kSelf: {
                const Bound& b = bounds[cp.b];
                return (a.centre - b.centre).norm() - a.radius - b.radius - cp.margin;
            }
            case PairKind::kFloor: return floor_.normal.dot(a.centre) - floor_.offset - a.radius - cp.margin;
            case PairKind::kPedestal:
                return (a.centre - pedestal_bound_.centre).norm() - a.radius - pedestal_bound_.radius - cp.margin;
            case PairKind::kObstacle: {
                const Bound& b = obstacle_bounds_[cp.b];
                return (a.centre - b.centre).norm() - a.radius - b.radius - cp.margin;
            }
        }
        return -std::numeric_limits<double>::infinity();
    };
    auto refined_lower_bound = [&](int i) {
        const CollisionPair& cp = pairs_[i];
        const Bound& a = bounds[cp.a];
        switch (cp.kind) {
            case PairKind::kSelf:
                return refined_bound(posed[cp.a], a.centre, a.radius, posed[cp.b], bounds[cp.b].centre,
                                     bounds[cp.b].radius) -
                       cp.margin;
            case PairKind::kPedestal:
                return refined_bound(posed[cp.a], a.centre, a.radius, pedestal_, pedestal_bound_.centre,
                                     pedestal_bound_.radius) -
                       cp.margin;
            case PairKind::kObstacle:
                return refined_bound(posed[cp.a], a.centre, a.radius, obstacles_[cp.b], obstacle_bounds_[cp.b].centre,
                                     obstacle_bounds_[cp.b].radius) -
                       cp.margin;
            case PairKind::kFloor: break;
        }
        return -std::numeric_limits<double>::infinity();
    };

    // The pair with the smallest lower bound first: it usually sets a tight running minimum.
    double lbs[kMaxCollisionPairs];
    int first = -1;
    double first_lb = std::numeric_limits<double>::infinity();
    for (int i = 0; i < n; ++i) {
        const double lb = lower_bound(i);
        lbs[i] = lb;
        if (lb < first_lb) {
            first_lb = lb;
            first = i;
        }
    }
    double best = cap;
    int best_pair = -1;
    if (first >= 0 && first_lb < best) {
        const double d = pair_distance(posed, first);
        if (d < best) {
            best = d;
            best_pair = first;
        }
    }
    if (best > 0.0) {  // nothing beats a collision
        for (int i = 0; i < n; ++i) {
            if (i == first) continue;
            if (lbs[i] >= best) continue;
            if (refined_lower_bound(i) >= best) continue;
            const double d = pair_distance(posed, i);
            if (d < best) {
                best = d;
                best_pair = i;
                if (best <= 0.0) break;
            }
        }
    }
    if (which) *which = best_pair;
    return best;
}

// Body i's pose is link_poses_in_base[i]; the arm frames start at link_1: the same table.
double CollisionModel::clearance(const Eigen::Isometry3d link_poses_in_base[8]) const {
    return clearance_arm(link_poses_in_base + 1);
}

double CollisionModel::clearance_capped(const Eigen::Isometry3d link_poses_in_base[8], double cap) const {
    return clearance_arm_capped(link_poses_in_base + 1, cap);
}

bool CollisionModel::in_collision(const Eigen::Isometry3d link_poses_in_base[8]) const {
    return in_collision_arm(link_poses_in_base + 1);
}

ClosestPair CollisionModel::closest_pair(const Eigen::Isometry3d link_poses_in_base[8]) const {
    return closest_pair_arm(link_poses_in_base + 1);
}

double CollisionModel::clearance_arm(const Eigen::Isometry3d arm_frames[7]) const {
    return clearance_arm_capped(arm_frames, std::numeric_limits<double>::infinity());
}

double CollisionModel::clearance_arm_capped(const Eigen::Isometry3d arm_frames[7], double cap) const {
    const collision_detail::PoseTable t = collision_detail::from_arm(arm_frames);
    return query(t.p, cap, nullptr);
}

bool CollisionModel::in_collision_arm(const Eigen::Isometry3d arm_frames[7]) const {
    return clearance_arm_capped(arm_frames, std::numeric_limits<double>::min()) <= 0.0;
}

ClosestPair CollisionModel::closest_pair_arm(const Eigen::Isometry3d arm_frames[7]) const {
    const collision_detail::PoseTable t = collision_detail::from_arm(arm_frames);
    ClosestPair c;
    c.distance = query(t.p, std::numeric_limits<double>::infinity(), &c.pair);
    return c;
}

double CollisionModel::clearance(const JointVector& q) const {
    return clearance_capped(q, std::numeric_limits<double>::infinity());
}

double CollisionModel::clearance_capped(const JointVector& q, double cap) const {
    Eigen::Isometry3d frames[kArmFrameCount];
    forward_links(geometry_, q, frames);
    return clearance_arm_capped(frames, cap);
}

// Why certify_motion certifies: the motion is sampled at a period h short enough that no
// joint can travel more than max_step_rad between two samples at its velocity limit v_j. Every
// point of the robot then moves little between samples: a point distal of joint j lies within
// R_j of joint j's axis (R_j, lever_arm(j): the chain's link offsets from joint j's origin plus
// the farthest primitive point of each distal body, a bound valid in every configuration), so
// while joint j turns by a_j the point moves at most Σ_j R_j a_j. That holds for self pairs too:
// seen from the lower body's frame only the joints between the two bodies move the upper one.
// Between two samples t_k and t_k+1, at any t each joint's travel splits as a_j (from t_k) plus
// b_j (to t_k+1) with a_j + b_j <= v_j h, so one of the two samples is within
// min(Σ R_j a_j, Σ R_j b_j) <= ½ h Σ_j R_j v_j of the robot at t (swept_margin(h)). Every pair's
// distance is 1-Lipschitz in the displacement of its bodies' points, so a clearance of at least
// min_clearance + swept_margin(h) at every sample proves clearance >= min_clearance at every
// instant: a certificate, not a sampled hope — as long as the motion keeps within the velocity
// limits between samples (the sample spacing is checked against them, which catches a sampler
// that breaks them at sample resolution, not between samples). For the IRB 1600-6/1.2 of
// board/sim/cell.toml (URDF primitives and shield: R = 1.87, 1.36, 0.88, 0.58, 0.28, 0.22 m;
// v = 150..450 deg/s) and max_step_rad = 0.02 rad (J6, the fastest joint, limits h to 2.55 ms)
// the margin is 23.2 mm; every joint stepping the full 0.02 rad would need ½ · 0.02 · Σ R_j =
// 52 mm.
double CollisionModel::swept_margin(double sample_period) const {
    double speed_times_arm = 0.0;
    for (int j = 0; j < kJointCount; ++j) speed_times_arm += lever_arm_[j] * max_velocity_[j];
    return 0.5 * sample_period * speed_times_arm;
}

CollisionText CollisionModel::pair_name(int pair) const {
    CollisionText s;
    if (pair < 0 || pair >= pair_count_) {
        std::snprintf(s.text, sizeof s.text, "no pair");
        return s;
    }
    const CollisionPair& cp = pairs_[pair];
    switch (cp.kind) {
        case PairKind::kSelf: std::snprintf(s.text, sizeof s.text, "%s vs %s", names_[cp.a], names_[cp.b]); break;
        case PairKind::kFloor: std::snprintf(s.text, sizeof s.text, "%s vs floor", names_[cp.a]); break;
        case PairKind::kPedestal: std::snprintf(s.text, sizeof s.text, "%s vs pedestal", names_[cp.a]); break;
        case PairKind::kObstacle:
            std::snprintf(s.text, sizeof s.text, "%s vs obstacle '%s'", names_[cp.a], obstacle_names_[cp.b]);
            break;
    }
    return s;
}

CollisionText CollisionModel::describe(const ClosestPair& c) const {
    CollisionText s;
    if (c.pair < 0) {
        std::snprintf(s.text, sizeof s.text, "no collision pair checked");
        return s;
    }
    s = pair_name(c.pair);
    const std::size_t used = std::strlen(s.text);
    if (c.distance <= 0.0) {
        std::snprintf(s.text + used, sizeof s.text - used, ": colliding");
    } else {
        std::snprintf(s.text + used, sizeof s.text - used, ": %.4f m", c.distance);
    }
    return s;
}

void CollisionModel::posed_primitives(const Eigen::Isometry3d link_poses_in_base[8], geom::Shape* out) const {
    const collision_detail::PoseTable t = collision_detail::from_arm(link_poses_in_base + 1);
    Bound bounds[kMaxRobotPrimitives];
    pose_all(t.p, out, bounds);
}

}  // namespace parry
