#pragma once
// A stand-in for the flashed table in perception tests and benches: every tunnel of the domes
// has a trajectory (except those through `blocked_outer_cell`), all with the same block time,
// the shield's blocking plane parallel to the outer cell's face, `shield_depth` inside it, the
// plate centred where the line from the outer to the inner cell's centre crosses that plane
// (where the tunnel's flights cross it), stopping balls within `plate_reach` of its centre.
#include <Eigen/Geometry>
#include <cstdint>

#include "parry/dome.hpp"
#include "predict/intercept_tracker.hpp"

namespace parry::sim_throw {

class UniformTunnels final : public predict::TunnelTable {
public:
    UniformTunnels(const DomeGrid& outer, const DomeGrid& inner, const Eigen::Isometry3d& T_world_base,
                   double block_time, double shield_depth = 0.2, std::int32_t blocked_outer_cell = -1,
                   double plate_reach = 0.10)
        : outer_(outer),
          inner_(inner),
          T_world_base_(T_world_base),
          block_time_(block_time),
          shield_depth_(shield_depth),
          blocked_(blocked_outer_cell),
          plate_reach_(plate_reach) {}

    [[nodiscard]] const DomeGrid& outer() const override { return outer_; }
    [[nodiscard]] const DomeGrid& inner() const override { return inner_; }
    [[nodiscard]] Eigen::Isometry3d T_world_base() const override { return T_world_base_; }
    [[nodiscard]] predict::TunnelAnswer lookup(std::int32_t outer_cell, std::int32_t inner_cell) const override {
        predict::TunnelAnswer a;
        if (outer_cell == blocked_) {
            a.reason = table::Unreachable::kNoIk;
            return a;
        }
        a.has_trajectory = true;
        a.trajectory_id = static_cast<std::uint32_t>(outer_cell * inner_.cell_count + inner_cell);
        a.block_time = block_time_;
        a.shield_normal = face_normal(outer_.face_of_cell(outer_cell));
        const Eigen::Vector3d o = outer_.cell_center(outer_cell);
        const Eigen::Vector3d axis = inner_.cell_center(inner_cell) - o;
        const double sink = -a.shield_normal.dot(axis);  // how far the axis goes into the face
        a.shield_point = sink > shield_depth_ ? Eigen::Vector3d(o + (shield_depth_ / sink) * axis)
                                              : Eigen::Vector3d(o - shield_depth_ * a.shield_normal);
        return a;
    }
    [[nodiscard]] double plate_reach() const override { return plate_reach_; }

private:
    DomeGrid outer_;
    DomeGrid inner_;
    Eigen::Isometry3d T_world_base_;
    double block_time_;
    double shield_depth_;
    std::int32_t blocked_;
    double plate_reach_;
};

}  // namespace parry::sim_throw
