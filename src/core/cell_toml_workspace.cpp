// [domes], [[obstacles]], [collision] and [planner]
#include "core/cell_toml_reader.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>

namespace parry::cell_toml_detail {

bool Reader::read_domes(const toml::table& root, CellConfig& cell) {
    DomeConfig& domes = cell.domes;
    const toml::table* t = nullptr;
    if (!table(root, "", "domes", Need::kRequired, t)) return false;
    static constexpr const char* kKeys[] = {"center",      "inner_half", "outer_half",        "inner_faces",
                                            "outer_faces", "cell_size",  "targets_per_tunnel"};
    if (!check_keys(*t, "domes", kKeys, count_of(kKeys), "[domes]")) return false;
    if (!numbers(*t, "domes", "center", 3, kCoordinate, domes.center.data())) return false;
    if (!numbers(*t, "domes", "inner_half", 3, kBoxHalf, domes.inner_half.data())) return false;
    if (!numbers(*t, "domes", "outer_half", 3, kBoxHalf, domes.outer_half.data())) return false;
    static constexpr const char* kAxis = "xyz";
    for (int i = 0; i < 3; ++i) {
        if (domes.inner_half[i] < domes.outer_half[i]) continue;
        return fail(ConfigStatus::kInconsistent, element_line(*t, "inner_half", static_cast<std::size_t>(i)),
                    "domes.inner_half[%d] = %.10g is out of range: the inner dome must lie strictly inside the "
                    "outer one, so it must be < domes.outer_half[%d] (%.10g) along %c",
                    i, domes.inner_half[i], i, domes.outer_half[i], kAxis[i]);
    }
    // The protected object must fit inside the inner dome (which approximates it).
    const AxisBox& object = cell.protected_object;
    const toml::node* po_node = root.get("protected_object");
    const toml::table* po = po_node != nullptr ? po_node->as_table() : nullptr;
    for (int i = 0; i < 3; ++i) {
        const double lo = object.center[i] - object.half[i];
        const double hi = object.center[i] + object.half[i];
        const double dlo = domes.center[i] - domes.inner_half[i];
        const double dhi = domes.center[i] + domes.inner_half[i];
        constexpr double kSlack = 1e-9;  // m, rounding of values written to 3 decimals
        if (lo >= dlo - kSlack && hi <= dhi + kSlack) continue;
        return fail(ConfigStatus::kInconsistent,
                    po != nullptr ? element_line(*po, "half", static_cast<std::size_t>(i)) : 0,
                    "protected_object.half[%d]: the protected object spans %.10g .. %.10g along %c, outside the "
                    "inner dome (domes.center[%d] +- domes.inner_half[%d] = %.10g .. %.10g); the inner dome must "
                    "enclose it",
                    i, lo, hi, kAxis[i], i, i, dlo, dhi);
    }
    if (!faces(*t, "domes", "inner_faces", domes.inner_faces)) return false;
    if (!faces(*t, "domes", "outer_faces", domes.outer_faces)) return false;

    const toml::node* size = t->get("cell_size");
    if (size == nullptr) return missing(*t, "domes", "cell_size");
    constexpr Range kAnyLength{-1e300, 1e300, false, false, "m"};  // type and finiteness only
    double cell_size = 0.0;
    if (!number_value(*size, "domes.cell_size", kAnyLength, cell_size)) return false;
    if (!(cell_size > 0.0 && cell_size < cell.shield.side)) {
        return fail(ConfigStatus::kOutOfRange, line_of(*size),
                    "domes.cell_size = %.10g is out of range: must be > 0 and < shield.side (%.10g)", cell_size,
                    cell.shield.side);
    }
    domes.cell_size = cell_size;
    return integer(*t, "domes", "targets_per_tunnel", 1, kMaxTargetsPerTunnel, domes.targets_per_tunnel);
}

bool Reader::read_obstacles(const toml::table& root, CellConfig& cell) {
    cell.obstacle_count = 0;
    const toml::node* node = root.get("obstacles");
    if (node == nullptr) return true;
    const toml::array* array = node->as_array();
    if (array == nullptr) {
        return fail(ConfigStatus::kWrongType, line_of(*node),
                    "obstacles is %s: must be an array of tables, written [[obstacles]]", type_phrase(*node));
    }
    if (array->size() > static_cast<std::size_t>(kMaxObstacles)) {
        return fail(ConfigStatus::kOutOfRange, line_of(array->get(static_cast<std::size_t>(kMaxObstacles))),
                    "obstacles has %zu entries: at most %d are allowed (kMaxObstacles)", array->size(), kMaxObstacles);
    }
    for (std::size_t i = 0; i < array->size(); ++i) {
        const toml::node& element = *array->get(i);
        const Key base = indexed("obstacles", i);
        const toml::table* t = element.as_table();
        if (t == nullptr) {
            return fail(ConfigStatus::kWrongType, line_of(element), "%s is %s: must be a table ([[obstacles]])",
                        base.text, type_phrase(element));
        }
        Obstacle& o = cell.obstacles[i];
        o = Obstacle{};
        // The kind first: which other keys are allowed depends on it.
        if (t->get("kind") == nullptr) return missing(*t, base.text, "kind");
        int kind = 0;
        if (!choice(*t, base.text, "kind", kObstacleKindNames, count_of(kObstacleKindNames), kind)) return false;
        o.kind = static_cast<ObstacleKind>(kind);
        if (o.kind == ObstacleKind::kCylinder) {
            static constexpr const char* kKeys[] = {"kind", "name", "foot", "radius", "height"};
            if (!check_keys(*t, base.text, kKeys, count_of(kKeys), "an obstacle of kind \"cylinder\"")) {
                return false;
            }
        } else {
            static constexpr const char* kKeys[] = {"kind", "name", "center", "half"};
            if (!check_keys(*t, base.text, kKeys, count_of(kKeys), "an obstacle of kind \"box\"")) return false;
        }
        if (!identifier(*t, base.text, "name", o.name, sizeof o.name)) return false;
        for (std::size_t j = 0; j < i; ++j) {
            if (std::strcmp(cell.obstacles[j].name, o.name) != 0) continue;
            return fail(ConfigStatus::kInconsistent, line_of(t->get("name")),
                        "%s.name = \"%s\" is already the name of obstacles[%zu]: names must be unique", base.text,
                        o.name, j);
        }
        if (o.kind == ObstacleKind::kCylinder) {
            if (!numbers(*t, base.text, "foot", 3, kCoordinate, o.center.data()) ||
                !number(*t, base.text, "radius", kObstacleRadius, o.radius) ||
                !number(*t, base.text, "height", kObstacleHeight, o.height)) {
                return false;
            }
        } else {
            if (!numbers(*t, base.text, "center", 3, kCoordinate, o.center.data()) ||
                !numbers(*t, base.text, "half", 3, kObstacleHalf, o.half.data())) {
                return false;
            }
        }
        cell.obstacle_count = static_cast<int>(i) + 1;
    }
    return true;
}

bool Reader::read_collision(const toml::table& root, CollisionConfig& collision) {
    collision = CollisionConfig{};
    const toml::table* t = nullptr;
    if (!table(root, "", "collision", Need::kOptional, t)) return false;
    if (t == nullptr) return true;
    static constexpr const char* kKeys[] = {"margin", "self_margin", "max_joint_step", "floor"};
    return check_keys(*t, "collision", kKeys, count_of(kKeys), "[collision]") &&
           number(*t, "collision", "margin", kMargin, collision.margin, Need::kOptional) &&
           number(*t, "collision", "self_margin", kMargin, collision.self_margin, Need::kOptional) &&
           number(*t, "collision", "max_joint_step", kJointStep, collision.max_joint_step, Need::kOptional) &&
           boolean(*t, "collision", "floor", collision.floor, Need::kOptional);
}

bool Reader::read_planner(const toml::table& root, CellConfig& cell) {
    PlannerConfig& planner = cell.planner;
    planner = PlannerConfig{};
    const toml::table* t = nullptr;
    if (!table(root, "", "planner", Need::kOptional, t)) return false;
    if (t != nullptr) {
        static constexpr const char* kKeys[] = {"pose_tolerance_position", "pose_tolerance_angle", "max_duration"};
        if (!check_keys(*t, "planner", kKeys, count_of(kKeys), "[planner]") ||
            !number(*t, "planner", "pose_tolerance_position", kPositionTolerance, planner.pose_tolerance_position,
                    Need::kOptional) ||
            !number(*t, "planner", "pose_tolerance_angle", kAngleTolerance, planner.pose_tolerance_angle,
                    Need::kOptional) ||
            !number(*t, "planner", "max_duration", kMaxDuration, planner.max_duration, Need::kOptional)) {
            return false;
        }
    }
    // Whether a shield this far off still covers a tunnel is decided tunnel by tunnel, target
    // by target, by the coverage analysis (tables/CELL-SIZE.md), not by a rule of thumb here.
    return true;
}

}  // namespace parry::cell_toml_detail
