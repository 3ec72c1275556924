// The online query of include/parry/table_query.hpp.
#include "parry/table_query.hpp"

#include <limits>

namespace parry {

double plane_crossing_time(const BallisticPath& path, const Eigen::Vector3d& point, const Eigen::Vector3d& normal,
                           double t_min) {
    // n.(p0 - c) + n.v0 t + n.g t^2 / 2 = 0
    const double a = 0.5 * normal.dot(path.gravity);
    const double b = normal.dot(path.v0);
    const double c = normal.dot(path.p0 - point);
    double roots[2];
    const int count = quadratic_roots(a, b, c, roots);
    double best = std::numeric_limits<double>::quiet_NaN();
    for (int i = 0; i < count; ++i) {
        if (roots[i] >= t_min && !(roots[i] >= best)) best = roots[i];
    }
    return best;
}

TableQuery::TableQuery(const TableView& table) : table_(table), outer_(table.outer_grid()), inner_(table.inner_grid()) {
    const double* m = table.dome().T_world_base;
    Eigen::Matrix3d rotation;
    rotation << m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8];
    R_world_base_ = rotation;
    t_world_base_ = Eigen::Vector3d(m[9], m[10], m[11]);
}

TableAnswer TableQuery::query_world(const BallisticPath& path) const {
    TableAnswer answer;
    answer.location = locate_tunnel(outer_, inner_, path);
    if (answer.location.status != LocateStatus::kFound) return answer;
    const std::uint32_t entry = table_.tunnel_entry(answer.location.outer_cell, answer.location.inner_cell);
    if (!table::is_trajectory(entry)) {
        answer.status = AnswerStatus::kUnreachable;
        answer.reason = table::unreachable_reason(entry);
        return answer;
    }
    answer.trajectory = table_.trajectory(entry);
    if (answer.trajectory == nullptr) {  // validated at load; kept for defence in depth
        answer.status = AnswerStatus::kUnreachable;
        return answer;
    }
    answer.status = AnswerStatus::kTrajectory;
    answer.trajectory_id = entry;
    answer.control_points = table_.control_points(*answer.trajectory);
    const double* c = answer.trajectory->shield_position;
    const double* n = answer.trajectory->shield_normal;
    answer.ball_at_shield_time = plane_crossing_time(path, Eigen::Vector3d(c[0], c[1], c[2]),
                                                     Eigen::Vector3d(n[0], n[1], n[2]), answer.location.outer.time);
    return answer;
}

BallisticPath TableQuery::to_world(const BallisticPath& path_in_base) const {
    BallisticPath world;
    world.p0 = R_world_base_ * path_in_base.p0 + t_world_base_;
    world.v0 = R_world_base_ * path_in_base.v0;
    world.gravity = R_world_base_ * path_in_base.gravity;
    return world;
}

}  // namespace parry
