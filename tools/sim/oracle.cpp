#include "sim/oracle.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace parry::sim {

OraclePrediction oracle_prediction(const Throw& t, const std::vector<BallState>& flight, const CellConfig& cell,
                                   const OracleConfig& config, int ball_id) {
    OraclePrediction out;
    out.observed_at = config.sight_delay;
    out.due_at = config.sight_delay + config.age;
    const auto first =
        static_cast<std::size_t>(std::max(0L, std::lround((t.crossing.outer_time - config.fit_lead) / kFlightStep)));
    const auto last =
        std::min(flight.size() - 1, static_cast<std::size_t>(std::lround(t.crossing.inner_time / kFlightStep)));
    // Per axis: y = p - g tau^2 / 2 = p0 + v0 tau, tau = t - observed_at; 2x2 normal equations.
    const Eigen::Vector3d g(0.0, 0.0, -kGravity);
    double s1 = 0.0, st = 0.0, stt = 0.0;
    Eigen::Vector3d sy = Eigen::Vector3d::Zero(), sty = Eigen::Vector3d::Zero();
    for (std::size_t i = first; i <= last; ++i) {
        const double tau = static_cast<double>(i) * kFlightStep - out.observed_at;
        const Eigen::Vector3d y = flight[i].position - 0.5 * g * tau * tau;
        s1 += 1.0;
        st += tau;
        stt += tau * tau;
        sy += y;
        sty += tau * y;
    }
    const double det = s1 * stt - st * st;
    out.p_world = (stt * sy - st * sty) / det;
    out.v_world = (s1 * sty - st * sy) / det;
    double sum_sq = 0.0;
    for (std::size_t i = first; i <= last; ++i) {
        const double tau = static_cast<double>(i) * kFlightStep - out.observed_at;
        const double e = (out.p_world + out.v_world * tau + 0.5 * g * tau * tau - flight[i].position).norm();
        sum_sq += e * e;
        out.fit_max = std::max(out.fit_max, e);
    }
    out.fit_rms = std::sqrt(sum_sq / s1);
    const Eigen::Isometry3d T_base_world = cell.robot.T_world_base().inverse();
    const Eigen::Vector3d p = T_base_world * out.p_world;
    const Eigen::Vector3d v = T_base_world.linear() * out.v_world;
    char line[256];
    std::snprintf(line, sizeof line, "path %.6f %.9f %.9f %.9f %.9f %.9f %.9f ball %d\n", config.age, p.x(), p.y(),
                  p.z(), v.x(), v.y(), v.z(), ball_id);
    out.line = line;
    return out;
}

}  // namespace parry::sim
