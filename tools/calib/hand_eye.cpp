#include "calib/hand_eye.hpp"

#include <Eigen/Eigenvalues>
#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "parry/kinematics.hpp"

namespace parry::calib {

namespace {

constexpr double kMetresPerRadian = 0.1;  // weight of a rotation residual against a translation one
constexpr int kRefineIterations = 20;

Eigen::Isometry3d from_rotation_vector(const Eigen::Vector3d& rotation, const Eigen::Vector3d& translation) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    const double angle = rotation.norm();
    if (angle > 0.0) T.linear() = Eigen::AngleAxisd(angle, rotation / angle).toRotationMatrix();
    T.translation() = translation;
    return T;
}

Eigen::Vector3d rotation_vector(const Eigen::Matrix3d& R) {
    const Eigen::AngleAxisd aa(R);
    return aa.angle() * aa.axis();
}

cv::Mat to_cv(const Eigen::Matrix3d& R) {
    cv::Mat m(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) m.at<double>(r, c) = R(r, c);
    }
    return m;
}
cv::Mat to_cv(const Eigen::Vector3d& t) {
    cv::Mat m(3, 1, CV_64F);
    for (int r = 0; r < 3; ++r) m.at<double>(r, 0) = t[r];
    return m;
}

// The 12-vector residual of one sample: X * B_i versus A_i * Y, both as T_base_board.
struct Residual {
    Eigen::Vector3d position;
    Eigen::Vector3d rotation;
};
Residual residual(const HandEyeSample& s, const Eigen::Isometry3d& X, const Eigen::Isometry3d& Y) {
    const Eigen::Isometry3d predicted = X * s.T_camera_board;
    const Eigen::Isometry3d measured = s.T_base_tool0 * Y;
    return Residual{predicted.translation() - measured.translation(),
                    rotation_vector(measured.linear().transpose() * predicted.linear())};
}

// Right-multiplied perturbations: X <- X exp(dx), Y <- Y exp(dy), numerically differentiated.
Eigen::Isometry3d perturbed(const Eigen::Isometry3d& T, const Eigen::Matrix<double, 6, 1>& d) {
    return T * from_rotation_vector(d.head<3>(), d.tail<3>());
}

void refine(const std::vector<HandEyeSample>& samples, Eigen::Isometry3d& X, Eigen::Isometry3d& Y) {
    using Vector12 = Eigen::Matrix<double, 12, 1>;
    const auto stacked = [&](const Eigen::Isometry3d& x, const Eigen::Isometry3d& y, std::size_t i) {
        const Residual r = residual(samples[i], x, y);
        Eigen::Matrix<double, 6, 1> v;
        v << r.position, kMetresPerRadian * r.rotation;
        return v;
    };
    for (int iteration = 0; iteration < kRefineIterations; ++iteration) {
        Eigen::Matrix<double, 12, 12> normal = Eigen::Matrix<double, 12, 12>::Zero();
        Vector12 rhs = Vector12::Zero();
        constexpr double h = 1e-7;
        for (std::size_t i = 0; i < samples.size(); ++i) {
            const Eigen::Matrix<double, 6, 1> r0 = stacked(X, Y, i);
            Eigen::Matrix<double, 6, 12> J;
            for (int j = 0; j < 12; ++j) {
                Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Zero();
                d[j % 6] = h;
                const Eigen::Matrix<double, 6, 1> plus =
                    j < 6 ? stacked(perturbed(X, d), Y, i) : stacked(X, perturbed(Y, d), i);
                d[j % 6] = -h;
                const Eigen::Matrix<double, 6, 1> minus =
                    j < 6 ? stacked(perturbed(X, d), Y, i) : stacked(X, perturbed(Y, d), i);
                J.col(j) = (plus - minus) / (2 * h);
            }
            normal += J.transpose() * J;
            rhs -= J.transpose() * r0;
        }
        const Vector12 step = normal.ldlt().solve(rhs);
        if (!step.allFinite()) return;
        X = perturbed(X, step.head<6>());
        Y = perturbed(Y, step.tail<6>());
        if (step.norm() < 1e-14) return;
    }
}

}  // namespace

bool parse_hand_eye_method(const std::string& name, HandEyeMethod& out) {
    const struct {
        const char* name;
        HandEyeMethod method;
    } kMethods[] = {{"tsai", HandEyeMethod::kTsai},
                    {"park", HandEyeMethod::kPark},
                    {"horaud", HandEyeMethod::kHoraud},
                    {"andreff", HandEyeMethod::kAndreff},
                    {"daniilidis", HandEyeMethod::kDaniilidis}};
    for (const auto& m : kMethods) {
        if (name == m.name) {
            out = m.method;
            return true;
        }
    }
    return false;
}

bool parse_hand_eye_samples(const std::string& text, const std::string& name, std::vector<HandEyeSample>& out,
                            std::string& error) {
    out.clear();
    std::istringstream lines(text);
    std::string line;
    int number = 0;
    const ArmGeometry geometry = irb1600_6_12_geometry();
    while (std::getline(lines, line)) {
        ++number;
        const std::size_t hash = line.find('#');
        if (hash != std::string::npos) line.resize(hash);
        std::istringstream words(line);
        std::string kind;
        if (!(words >> kind)) continue;
        const std::string where = name + ":" + std::to_string(number) + ": ";
        double robot[6];
        if (kind != "joints" && kind != "tool0") {
            error = where + "a sample starts with \"joints\" or \"tool0\", not \"" + kind + "\"";
            return false;
        }
        for (double& v : robot) {
            if (!(words >> v) || !std::isfinite(v)) {
                error = where + kind + " needs 6 finite numbers";
                return false;
            }
        }
        std::string board_word;
        double board[6];
        if (!(words >> board_word) || board_word != "board") {
            error = where + "expected \"board rx ry rz tx ty tz\" after the robot pose";
            return false;
        }
        for (double& v : board) {
            if (!(words >> v) || !std::isfinite(v)) {
                error = where + "board needs 6 finite numbers (rvec rad, tvec m)";
                return false;
            }
        }
        std::string extra;
        if (words >> extra) {
            error = where + "unexpected \"" + extra + "\" at the end of the line";
            return false;
        }
        HandEyeSample s;
        if (kind == "joints") {
            JointVector q;
            for (int j = 0; j < 6; ++j) q[j] = robot[j];
            s.T_base_tool0 = forward_tool0(geometry, q);
        } else {
            s.T_base_tool0 = from_rotation_vector(Eigen::Vector3d(robot[3], robot[4], robot[5]),
                                                  Eigen::Vector3d(robot[0], robot[1], robot[2]));
        }
        s.T_camera_board = from_rotation_vector(Eigen::Vector3d(board[0], board[1], board[2]),
                                                Eigen::Vector3d(board[3], board[4], board[5]));
        out.push_back(s);
    }
    if (out.size() < 3) {
        error = name + ": " + std::to_string(out.size()) + " samples: hand-eye calibration needs at least 3";
        return false;
    }
    return true;
}

bool solve_hand_eye(const std::vector<HandEyeSample>& samples, HandEyeMethod method, HandEyeSolution& out,
                    std::string& error) {
    if (samples.size() < 3) {
        error = "hand-eye calibration needs at least 3 samples, got " + std::to_string(samples.size());
        return false;
    }
    // Eye-to-hand: OpenCV's gripper->base poses replaced by base->gripper gives camera->base.
    std::vector<cv::Mat> R_robot, t_robot, R_board, t_board;
    for (const HandEyeSample& s : samples) {
        const Eigen::Isometry3d T_tool0_base = s.T_base_tool0.inverse();
        R_robot.push_back(to_cv(Eigen::Matrix3d(T_tool0_base.linear())));
        t_robot.push_back(to_cv(Eigen::Vector3d(T_tool0_base.translation())));
        R_board.push_back(to_cv(Eigen::Matrix3d(s.T_camera_board.linear())));
        t_board.push_back(to_cv(Eigen::Vector3d(s.T_camera_board.translation())));
    }
    const cv::HandEyeCalibrationMethod kCv[] = {cv::CALIB_HAND_EYE_TSAI, cv::CALIB_HAND_EYE_PARK,
                                                cv::CALIB_HAND_EYE_HORAUD, cv::CALIB_HAND_EYE_ANDREFF,
                                                cv::CALIB_HAND_EYE_DANIILIDIS};
    cv::Mat R_x, t_x;
    try {
        cv::calibrateHandEye(R_robot, t_robot, R_board, t_board, R_x, t_x, kCv[static_cast<int>(method)]);
    } catch (const cv::Exception& e) {
        error = std::string("cv::calibrateHandEye failed: ") + e.what();
        return false;
    }
    if (R_x.empty() || t_x.empty()) {
        error = "cv::calibrateHandEye found no solution (are the sample rotations all about one axis?)";
        return false;
    }
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) X.linear()(r, c) = R_x.at<double>(r, c);
        X.translation()[r] = t_x.at<double>(r, 0);
    }
    if (!X.matrix().allFinite()) {
        error = "cv::calibrateHandEye returned a non-finite transform (degenerate samples)";
        return false;
    }
    // Y from each sample, averaged (rotation: projection of the mean onto SO(3)).
    Eigen::Matrix3d rotation_sum = Eigen::Matrix3d::Zero();
    Eigen::Vector3d translation_sum = Eigen::Vector3d::Zero();
    for (const HandEyeSample& s : samples) {
        const Eigen::Isometry3d Y_i = s.T_base_tool0.inverse() * X * s.T_camera_board;
        rotation_sum += Y_i.linear();
        translation_sum += Y_i.translation();
    }
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(rotation_sum, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d fix = Eigen::Matrix3d::Identity();
    fix(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
    Eigen::Isometry3d Y = Eigen::Isometry3d::Identity();
    Y.linear() = svd.matrixU() * fix * svd.matrixV().transpose();
    Y.translation() = translation_sum / static_cast<double>(samples.size());

    refine(samples, X, Y);

    out = HandEyeSolution{};
    out.T_base_camera = X;
    out.T_tool0_board = Y;
    double position_square = 0.0, angle_square = 0.0;
    for (const HandEyeSample& s : samples) {
        const Residual r = residual(s, X, Y);
        out.position_residuals.push_back(r.position.norm());
        out.angle_residuals.push_back(r.rotation.norm());
        position_square += r.position.squaredNorm();
        angle_square += r.rotation.squaredNorm();
        out.calibration.position_max = std::max(out.calibration.position_max, r.position.norm());
        out.calibration.angle_max = std::max(out.calibration.angle_max, r.rotation.norm());
    }
    const double n = static_cast<double>(samples.size());
    out.calibration.T_base_camera = X;
    out.calibration.samples = static_cast<int>(samples.size());
    out.calibration.position_rms = std::sqrt(position_square / n);
    out.calibration.angle_rms = std::sqrt(angle_square / n);
    return true;
}

bool check_rotation_spread(const std::vector<HandEyeSample>& samples, std::string& error) {
    constexpr double kDegree = 3.14159265358979323846 / 180.0;
    constexpr double kMinRotation = 3.0 * kDegree, kMinSpread = 5.0 * kDegree;
    Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
    int motions = 0;
    for (std::size_t i = 0; i < samples.size(); ++i) {
        for (std::size_t j = i + 1; j < samples.size(); ++j) {
            const Eigen::AngleAxisd motion(samples[i].T_base_tool0.linear().transpose() *
                                           samples[j].T_base_tool0.linear());
            if (motion.angle() < kMinRotation) continue;
            scatter += motion.axis() * motion.axis().transpose();
            ++motions;
        }
    }
    if (motions == 0) {
        error = "degenerate poses: no two of the " + std::to_string(samples.size()) +
                " poses differ by 3 deg of rotation; turn the board between poses";
        return false;
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(scatter / motions);
    // The second largest eigenvalue: the mean squared sine of the axes' angle off the main axis.
    const double spread = std::asin(std::sqrt(std::max(0.0, eigen.eigenvalues()[1])));
    if (spread < kMinSpread) {
        char text[256];
        std::snprintf(text, sizeof text,
                      "degenerate poses: every rotation between the poses is about one axis of the flange (the axes "
                      "spread %.2f deg, less than 5 deg); tilt the board about a second axis too",
                      spread / kDegree);
        error = text;
        return false;
    }
    return true;
}

bool solve_hand_eye_rejecting(const std::vector<HandEyeSample>& samples, HandEyeMethod method, HandEyeSolution& out,
                              std::vector<RejectedSample>& rejected, std::string& error) {
    rejected.clear();
    std::vector<bool> kept(samples.size(), true);
    for (;;) {
        std::vector<HandEyeSample> used;
        for (std::size_t i = 0; i < samples.size(); ++i) {
            if (kept[i]) used.push_back(samples[i]);
        }
        if (!check_rotation_spread(used, error) || !solve_hand_eye(used, method, out, error)) return false;
        std::vector<double> combined;
        for (std::size_t i = 0; i < samples.size(); ++i) {
            const Residual r = residual(samples[i], out.T_base_camera, out.T_tool0_board);
            combined.push_back(std::hypot(r.position.norm(), kMetresPerRadian * r.rotation.norm()));
        }
        std::vector<double> of_kept;
        for (std::size_t i = 0; i < samples.size(); ++i) {
            if (kept[i]) of_kept.push_back(combined[i]);
        }
        const auto median = [](std::vector<double> v) {
            std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
            return v[v.size() / 2];
        };
        const double m = median(of_kept);
        for (double& v : of_kept) v = std::abs(v - m);
        const double sigma = std::max(1.4826 * median(of_kept), 1e-4);
        const double limit = m + 5.0 * sigma;
        std::size_t worst = samples.size();
        for (std::size_t i = 0; i < samples.size(); ++i) {
            if (kept[i] && combined[i] > limit && (worst == samples.size() || combined[i] > combined[worst])) worst = i;
        }
        // Out, residuals filled for every sample: those of the final solution.
        out.position_residuals.clear();
        out.angle_residuals.clear();
        for (std::size_t i = 0; i < samples.size(); ++i) {
            const Residual r = residual(samples[i], out.T_base_camera, out.T_tool0_board);
            out.position_residuals.push_back(r.position.norm());
            out.angle_residuals.push_back(r.rotation.norm());
        }
        if (worst == samples.size() || 3 * (rejected.size() + 1) > samples.size()) return true;
        char text[256];
        std::snprintf(text, sizeof text,
                      "hand-eye outlier: residual %.2f mm and %.3f deg, beyond the median %.2f mm + 5 robust sigmas "
                      "= %.2f mm (angles weighed 0.1 m per rad)",
                      out.position_residuals[worst] * 1e3, out.angle_residuals[worst] * 180.0 / 3.14159265358979323846,
                      m * 1e3, limit * 1e3);
        rejected.push_back({worst, text});
        kept[worst] = false;
    }
}

std::string format_hand_eye(const HandEyeCalibration& c) {
    const Eigen::Matrix3d R = c.T_base_camera.linear();
    const Eigen::Vector3d t = c.T_base_camera.translation();
    char text[2048];
    std::snprintf(text, sizeof text,
                  "# parry hand-eye calibration (parry-calib handeye): T_base_camera, the camera frame in the\n"
                  "# robot base frame. Format: include/parry/hand_eye_file.hpp.\n"
                  "format = %lld\n\n"
                  "[T_base_camera]\n"
                  "rotation = [%.17g, %.17g, %.17g, %.17g, %.17g, %.17g, %.17g, %.17g, %.17g]  # row-major\n"
                  "translation = [%.17g, %.17g, %.17g]  # m\n\n"
                  "[residuals]\n"
                  "samples = %d\n"
                  "position_rms = %.6g  # m\n"
                  "position_max = %.6g  # m\n"
                  "angle_rms = %.6g  # rad\n"
                  "angle_max = %.6g  # rad\n",
                  static_cast<long long>(kHandEyeFormat), R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0),
                  R(2, 1), R(2, 2), t[0], t[1], t[2], c.samples, c.position_rms, c.position_max, c.angle_rms,
                  c.angle_max);
    return text;
}

}  // namespace parry::calib
