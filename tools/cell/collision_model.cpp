#include "cell/collision_model.hpp"

#include <algorithm>
#include <new>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace parry {

using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

const char* const kBodyNames[kCollisionBodyCount] = {"base_link", "link_1", "link_2", "link_3",
                                                     "link_4",    "link_5", "link_6", "tool0"};

void require(bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("CollisionModel: ") + what);
}

bool finite(const Vector3d& v) { return v.allFinite(); }

}  // namespace

std::vector<BodyPair> default_self_pairs() {
    std::vector<BodyPair> p;
    for (std::uint8_t a : {std::uint8_t{0}, std::uint8_t{1}}) {
        for (std::uint8_t b = 3; b <= 7; ++b) p.push_back({a, b});
    }
    for (std::uint8_t a = 2; a <= 4; ++a) p.push_back({a, 7});
    return p;
}

CollisionModelInput collision_input_from_cell(const CellConfig& cell,
                                              std::vector<LinkPrimitive> robot) {
    CollisionModelInput in;
    in.robot = std::move(robot);
    in.margin = cell.collision.margin;
    in.self_margin = cell.collision.self_margin;
    in.has_shield = true;
    in.shield = cell.shield;
    in.T_world_base = cell.robot.T_world_base();
    in.pedestal_height = cell.robot.pedestal_height;
    in.pedestal_half_xy = cell.robot.pedestal_half_xy;
    const int n = std::clamp(cell.obstacle_count, 0, kMaxObstacles);
    in.obstacles.assign(cell.obstacles, cell.obstacles + n);
    in.floor = cell.collision.floor;
    return in;
}

CollisionModel::CollisionModel(const CollisionModelInput& in) {
    require(std::isfinite(in.margin) && in.margin >= 0.0, "margin must be >= 0");
    require(std::isfinite(in.self_margin) && in.self_margin >= 0.0, "self_margin must be >= 0");

    // ---- robot primitives
    int per_body[kCollisionBodyCount] = {};
    for (const LinkPrimitive& lp : in.robot) {
        require(lp.link >= 0 && lp.link < kCollisionBodyCount, "primitive link index not in 0..7");
        require(finite(lp.p0) && finite(lp.p1) && finite(lp.half) && std::isfinite(lp.radius),
                "primitive has a non-finite number");
        require(lp.radius >= 0.0, "primitive radius must be >= 0");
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
                require((lp.half.array() >= 0.0).all(), "box half-extents must be >= 0");
                require((lp.rotation.transpose() * lp.rotation - Matrix3d::Identity())
                                    .cwiseAbs()
                                    .maxCoeff() < 1e-9,
                        "box rotation must be orthonormal");
                p.local = geom::box(lp.p0, lp.rotation, lp.half, r);
                p.bound_centre = lp.p0;
                p.bound_radius = lp.half.norm() + r;
                break;
            default:
                require(false, "unknown primitive kind");
        }
        ++per_body[p.body];
        prims_.push_back(p);
    }
    if (in.has_shield) {
        const ShieldConfig& s = in.shield;
        require(std::isfinite(s.side) && s.side > 0.0, "shield side must be > 0");
        require(std::isfinite(s.thickness) && s.thickness >= 0.0, "shield thickness must be >= 0");
        require(std::isfinite(s.offset), "shield offset must be finite");
        Prim p;
        p.body = kBodyTool0;
        p.shield = true;
        const Vector3d centre(0.0, 0.0, s.offset - 0.5 * s.thickness);
        const Vector3d half(0.5 * s.side, 0.5 * s.side, 0.5 * s.thickness);
        p.local = geom::box(centre, Matrix3d::Identity(), half, 0.0);
        p.bound_centre = centre;
        p.bound_radius = half.norm();
        prims_.push_back(p);
    }
    require(static_cast<int>(prims_.size()) <= kMaxRobotPrimitives,
            "too many robot primitives (kMaxRobotPrimitives)");
    for (std::size_t i = 0; i < prims_.size(); ++i) {
        const Prim& p = prims_[i];
        std::string name = p.shield ? "shield" : kBodyNames[p.body];
        if (!p.shield && per_body[p.body] > 1) {
            int k = 0;
            for (std::size_t j = 0; j < i; ++j) k += (!prims_[j].shield && prims_[j].body == p.body);
            name += "[" + std::to_string(k) + "]";
        }
        names_.push_back(name);
    }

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
    for (const Obstacle& o : in.obstacles) {
        geom::Shape s;
        Bound b{};
        if (o.kind == ObstacleKind::kCylinder) {
            require(std::isfinite(o.radius) && o.radius > 0.0 && std::isfinite(o.height) &&
                        o.height >= 0.0 && finite(o.center),
                    "obstacle cylinder needs radius > 0, height >= 0");
            // Conservative: the capsule on the axis foot→top with the cylinder's radius contains
            // the cylinder.
            const Vector3d foot = T_base_world * o.center;
            const Vector3d top = T_base_world * Vector3d(o.center + Vector3d(0.0, 0.0, o.height));
            s = geom::capsule(foot, top, o.radius);
            b = {0.5 * (foot + top), 0.5 * o.height + o.radius};
        } else {
            require((o.half.array() >= 0.0).all() && finite(o.half) && finite(o.center),
                    "obstacle box half-extents must be >= 0");
            const Vector3d c = T_base_world * o.center;
            s = geom::box(c, R, o.half, 0.0);  // world axes seen from the base frame
            b = {c, o.half.norm()};
        }
        obstacles_.push_back(s);
        obstacle_bounds_.push_back(b);
        std::size_t len = 0;
        while (len < sizeof o.name && o.name[len] != '\0') ++len;
        obstacle_names_.emplace_back(o.name, len);
    }

    // ---- pairs
    const int np = static_cast<int>(prims_.size());
    std::vector<char> seen(static_cast<std::size_t>(np * np), 0);
    for (const BodyPair& bp : in.self_pairs) {
        require(bp.a < kCollisionBodyCount && bp.b < kCollisionBodyCount,
                "self pair body not in 0..7");
        if (bp.a == bp.b) continue;
        for (int i = 0; i < np; ++i) {
            if (prims_[i].body != bp.a) continue;
            for (int j = 0; j < np; ++j) {
                if (prims_[j].body != bp.b) continue;
                const int lo = std::min(i, j);
                const int hi = std::max(i, j);
                char& s = seen[static_cast<std::size_t>(lo * np + hi)];
                if (s) continue;
                s = 1;
                pairs_.push_back({PairKind::kSelf, lo, hi, in.self_margin});
            }
        }
    }
    for (int i = 0; i < np; ++i) {
        const BodyMask bit = body_bit(prims_[i].body);
        if (in.floor && (in.floor_bodies & bit)) {
            pairs_.push_back({PairKind::kFloor, i, 0, in.margin});
        }
        if (has_pedestal && (in.pedestal_bodies & bit)) {
            pairs_.push_back({PairKind::kPedestal, i, 0, in.margin});
        }
        for (int k = 0; k < static_cast<int>(obstacles_.size()); ++k) {
            if (in.obstacle_bodies & bit) pairs_.push_back({PairKind::kObstacle, i, k, in.margin});
        }
    }

    require(static_cast<int>(pairs_.size()) <= kMaxCollisionPairs,
            "too many collision pairs (kMaxCollisionPairs)");

    // ---- static: base_link primitives vs obstacles
    for (int i = 0; i < np; ++i) {
        if (prims_[i].body != kBodyBase) continue;
        for (int k = 0; k < static_cast<int>(obstacles_.size()); ++k) {
            const double d = geom::distance(prims_[i].local, obstacles_[k], in.margin);
            if (d < static_clearance_) {
                static_clearance_ = d;
                static_closest_ = names_[i] + " vs obstacle '" + obstacle_names_[k] + "'";
            }
        }
    }
}

const char* CollisionModel::primitive_name(int robot_primitive) const {
    return names_[robot_primitive].c_str();
}

namespace {
// Affine maps written out on the 4×4 column-major storage: Eigen's Block-of-Transform products
// go through a non-inlined generic path with store-forwarding stalls (3× slower here).
inline void xform_point(const double* m, const Vector3d& v, Vector3d& out) {
    out[0] = m[0] * v[0] + m[4] * v[1] + m[8] * v[2] + m[12];
    out[1] = m[1] * v[0] + m[5] * v[1] + m[9] * v[2] + m[13];
    out[2] = m[2] * v[0] + m[6] * v[1] + m[10] * v[2] + m[14];
}
inline void xform_axes(const double* m, const Matrix3d& a, Matrix3d& out) {
    for (int c = 0; c < 3; ++c) {
        const double x = a(0, c);
        const double y = a(1, c);
        const double z = a(2, c);
        out(0, c) = m[0] * x + m[4] * y + m[8] * z;
        out(1, c) = m[1] * x + m[5] * y + m[9] * z;
        out(2, c) = m[2] * x + m[6] * y + m[10] * z;
    }
}
}  // namespace

void CollisionModel::pose_all(PoseRef poses, geom::Shape* out, Bound* bounds) const {
    // The bounding-sphere centre is the core's centre (sphere centre, box centre, capsule
    // midpoint), so it comes from the posed core for free.
    const int np = static_cast<int>(prims_.size());
    for (int i = 0; i < np; ++i) {
        const Prim& p = prims_[i];
        // `out` may be raw storage: construct (Shape is trivially destructible).
        geom::Shape& s = *new (static_cast<void*>(out + i)) geom::Shape(p.local);
        bounds[i].radius = p.bound_radius;
        if (p.body == kBodyBase) {  // base_link is the base frame: nothing to transform
            bounds[i].centre = p.bound_centre;
            continue;
        }
        const double* m = poses[p.body]->data();
        xform_point(m, p.local.a, s.a);
        switch (p.local.kind) {
            case geom::CoreKind::kPoint:
                bounds[i].centre = s.a;
                break;
            case geom::CoreKind::kSegment:
                xform_point(m, p.local.b, s.b);
                bounds[i].centre = 0.5 * (s.a + s.b);
                break;
            case geom::CoreKind::kBox:
                xform_axes(m, p.local.axes, s.axes);
                bounds[i].centre = s.a;
                break;
        }
    }
}

namespace {
// Distance from a point to a core (its sweep radius not subtracted); 0 for point cores is never
// needed since a point core's bounding sphere is already exact.
inline double point_core(const Vector3d& p, const geom::Shape& y) {
    switch (y.kind) {
        case geom::CoreKind::kPoint:
            return (p - y.a).norm();
        case geom::CoreKind::kSegment:
            return std::sqrt(geom::point_segment_sq(p, y.a, y.b));
        case geom::CoreKind::kBox:
            return std::sqrt(geom::point_box_sq(p, y.a, y.axes, y.half));
    }
    return 0.0;
}

// A second, tighter lower bound for pairs whose bounding spheres overlap: x lies inside its
// bounding sphere (centre xc, radius xr), so dist(x, y) >= dist(xc, core y) − xr − y.radius,
// and symmetrically. Only elongated cores (segments, boxes) gain from it.
inline double refined_bound(const geom::Shape& x, const Vector3d& xc, double xr,
                            const geom::Shape& y, const Vector3d& yc, double yr) {
    double lb = -std::numeric_limits<double>::infinity();
    if (y.kind != geom::CoreKind::kPoint) lb = point_core(xc, y) - xr - y.radius;
    if (x.kind != geom::CoreKind::kPoint) lb = std::max(lb, point_core(yc, x) - yr - x.radius);
    return lb;
}
}  // namespace

double CollisionModel::pair_distance(const geom::Shape* posed, int pair) const {
    const CollisionPair& cp = pairs_[pair];
    switch (cp.kind) {
        case PairKind::kSelf:
            return geom::distance(posed[cp.a], posed[cp.b], cp.margin);
        case PairKind::kFloor:
            return geom::distance(posed[cp.a], floor_, cp.margin);
        case PairKind::kPedestal:
            return geom::distance(posed[cp.a], pedestal_, cp.margin);
        case PairKind::kObstacle:
            return geom::distance(posed[cp.a], obstacles_[cp.b], cp.margin);
    }
    return 0.0;
}

double CollisionModel::query(PoseRef poses, double cap, int* which) const {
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

    const int n = static_cast<int>(pairs_.size());
    auto lower_bound = [&](int i) {
        const CollisionPair& cp = pairs_[i];
        const Bound& a = bounds[cp.a];
        switch (cp.kind) {
            case PairKind::kSelf: {
                const Bound& b = bounds[cp.b];
                return (a.centre - b.centre).norm() - a.radius - b.radius - cp.margin;
            }
            case PairKind::kFloor:
                return floor_.normal.dot(a.centre) - floor_.offset - a.radius - cp.margin;
            case PairKind::kPedestal:
                return (a.centre - pedestal_bound_.centre).norm() - a.radius -
                       pedestal_bound_.radius - cp.margin;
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
                return refined_bound(posed[cp.a], a.centre, a.radius, posed[cp.b],
                                     bounds[cp.b].centre, bounds[cp.b].radius) -
                       cp.margin;
            case PairKind::kPedestal:
                return refined_bound(posed[cp.a], a.centre, a.radius, pedestal_,
                                     pedestal_bound_.centre, pedestal_bound_.radius) -
                       cp.margin;
            case PairKind::kObstacle:
                return refined_bound(posed[cp.a], a.centre, a.radius, obstacles_[cp.b],
                                     obstacle_bounds_[cp.b].centre,
                                     obstacle_bounds_[cp.b].radius) -
                       cp.margin;
            case PairKind::kFloor:
                break;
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

namespace {
struct PoseTable {
    const Isometry3d* p[kCollisionBodyCount];
};
const Isometry3d& identity_pose() {
    static const Isometry3d kIdentity = Isometry3d::Identity();
    return kIdentity;
}
PoseTable from_links(const Isometry3d* poses) {
    PoseTable t{};
    t.p[0] = &identity_pose();
    for (int i = 1; i < kCollisionBodyCount; ++i) t.p[i] = &poses[i];
    return t;
}
PoseTable from_arm(const Isometry3d* frames) {
    PoseTable t{};
    t.p[0] = &identity_pose();
    for (int i = 1; i < kCollisionBodyCount; ++i) t.p[i] = &frames[i - 1];
    return t;
}
}  // namespace

double CollisionModel::clearance(const Isometry3d link_poses_in_base[8]) const {
    const PoseTable t = from_links(link_poses_in_base);
    return query(t.p, std::numeric_limits<double>::infinity(), nullptr);
}

double CollisionModel::clearance_capped(const Isometry3d link_poses_in_base[8], double cap) const {
    const PoseTable t = from_links(link_poses_in_base);
    return query(t.p, cap, nullptr);
}

bool CollisionModel::in_collision(const Isometry3d link_poses_in_base[8]) const {
    const PoseTable t = from_links(link_poses_in_base);
    return query(t.p, std::numeric_limits<double>::min(), nullptr) <= 0.0;
}

ClosestPair CollisionModel::closest_pair(const Isometry3d link_poses_in_base[8]) const {
    const PoseTable t = from_links(link_poses_in_base);
    ClosestPair c;
    c.distance = query(t.p, std::numeric_limits<double>::infinity(), &c.pair);
    return c;
}

double CollisionModel::clearance_arm(const Isometry3d arm_frames[7]) const {
    const PoseTable t = from_arm(arm_frames);
    return query(t.p, std::numeric_limits<double>::infinity(), nullptr);
}

double CollisionModel::clearance_arm_capped(const Isometry3d arm_frames[7], double cap) const {
    const PoseTable t = from_arm(arm_frames);
    return query(t.p, cap, nullptr);
}

bool CollisionModel::in_collision_arm(const Isometry3d arm_frames[7]) const {
    const PoseTable t = from_arm(arm_frames);
    return query(t.p, std::numeric_limits<double>::min(), nullptr) <= 0.0;
}

ClosestPair CollisionModel::closest_pair_arm(const Isometry3d arm_frames[7]) const {
    const PoseTable t = from_arm(arm_frames);
    ClosestPair c;
    c.distance = query(t.p, std::numeric_limits<double>::infinity(), &c.pair);
    return c;
}

void CollisionModel::posed_primitives(const Isometry3d link_poses_in_base[8],
                                      geom::Shape* out) const {
    const PoseTable t = from_links(link_poses_in_base);
    Bound bounds[kMaxRobotPrimitives];
    pose_all(t.p, out, bounds);
}

std::string CollisionModel::pair_name(int pair) const {
    if (pair < 0 || pair >= static_cast<int>(pairs_.size())) return "no pair";
    const CollisionPair& cp = pairs_[pair];
    std::string s = names_[cp.a] + " vs ";
    switch (cp.kind) {
        case PairKind::kSelf:
            s += names_[cp.b];
            break;
        case PairKind::kFloor:
            s += "floor";
            break;
        case PairKind::kPedestal:
            s += "pedestal";
            break;
        case PairKind::kObstacle:
            s += "obstacle '" + obstacle_names_[cp.b] + "'";
            break;
    }
    return s;
}

std::string CollisionModel::describe(const ClosestPair& c) const {
    if (c.pair < 0) return "no collision pair checked";
    std::string s = pair_name(c.pair);
    if (c.distance <= 0.0) return s + ": colliding";
    char buf[48];
    std::snprintf(buf, sizeof buf, ": %.4f m", c.distance);
    return s + buf;
}

}  // namespace parry
