#include "calib/flange_pose.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

namespace parry::calib {

std::string format_flange_pose(const std::string& image, const Eigen::Isometry3d& T_base_tool0) {
    Eigen::Quaterniond q(T_base_tool0.linear());
    if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // one of the two signs, as the controller reports it
    const Eigen::Vector3d p = T_base_tool0.translation() * 1e3;
    char line[256];
    std::snprintf(line, sizeof line, "%s %.4f %.4f %.4f %.9f %.9f %.9f %.9f\n", image.c_str(), p.x(), p.y(), p.z(),
                  q.w(), q.x(), q.y(), q.z());
    return line;
}

bool parse_flange_poses(const std::string& text, const std::string& name, std::vector<FlangePose>& out,
                        std::string& error) {
    out.clear();
    std::istringstream lines(text);
    std::string line;
    for (int number = 1; std::getline(lines, line); ++number) {
        const std::size_t hash = line.find('#');
        if (hash != std::string::npos) line.resize(hash);
        std::istringstream words(line);
        FlangePose pose;
        if (!(words >> pose.image)) continue;
        const std::string where = name + ":" + std::to_string(number) + ": ";
        double v[7];
        for (double& x : v) {
            if (!(words >> x) || !std::isfinite(x)) {
                error = where + "expected IMAGE X Y Z (mm) QW QX QY QZ, 7 finite numbers after the image name";
                return false;
            }
        }
        std::string extra;
        if (words >> extra) {
            error = where + "unexpected \"" + extra + "\" after the quaternion";
            return false;
        }
        Eigen::Quaterniond q(v[3], v[4], v[5], v[6]);
        if (std::abs(q.norm() - 1.0) > 1e-3) {
            error = where + "the quaternion's norm is " + std::to_string(q.norm()) + ", not 1";
            return false;
        }
        pose.T_base_tool0.linear() = q.normalized().toRotationMatrix();
        pose.T_base_tool0.translation() = Eigen::Vector3d(v[0], v[1], v[2]) * 1e-3;
        out.push_back(pose);
    }
    return true;
}

}  // namespace parry::calib
