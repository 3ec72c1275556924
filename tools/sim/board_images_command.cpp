// `parry-sim camera --board SPEC ...`: the images and robot poses of a hand-eye calibration in
// the simulated cell, what a user collects on the real one (board/irb1600-zed2i/COMMISSIONING.md).
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "calib/calibration_board.hpp"
#include "calib/flange_pose.hpp"
#include "parry/cell_config_toml.hpp"
#include "parry/hand_eye_file.hpp"
#include "parry/kinematics.hpp"
#include "parry/stereo_calibration.hpp"
#include "sim/board_camera.hpp"
#include "sim/camera_command.hpp"

namespace parry::sim {
namespace {

constexpr const char* kUsage =
    "usage: parry-sim camera --board SPEC --poses FILE --out DIR [--cell FILE] [--seed S] [--mount X,Y,Z,RX,RY,RZ]\n"
    "  Renders the left eye's view of a calibration board held on the flange, one image per robot pose:\n"
    "    --board SPEC   chessboard:COLUMNSxROWS:SQUARE (inner corners, square side in m), e.g. chessboard:7x6:0.03;\n"
    "    --poses FILE   joint angles, 6 per line (rad), '#' comments;\n"
    "    --out DIR      writes DIR/board-NN.png and DIR/poses.txt (tool0 in base as EGM feedback gives it:\n"
    "                   IMAGE X Y Z mm QW QX QY QZ); the camera stands where the cell's [camera] puts it;\n"
    "    --mount ...    the board on the flange, T_tool0_board: translation (m) and rotation vector (rad)\n"
    "                   of the board's frame (origin at its first inner corner); default: centred 0.02 m\n"
    "                   in front of the flange face, the printed face toward the wrist, turned 0.1 rad;\n"
    "    --cell FILE    default board/sim/cell.toml ([camera]: calibration, mount, sim noise); --seed S noise.\n";

Eigen::Isometry3d from_rotation_vector(const Eigen::Vector3d& r, const Eigen::Vector3d& t) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    if (r.norm() > 0.0) T.linear() = Eigen::AngleAxisd(r.norm(), r.normalized()).toRotationMatrix();
    T.translation() = t;
    return T;
}

bool parse_joint_list(const std::string& path, std::vector<JointVector>& out, std::string& error) {
    std::ifstream in(path);
    if (!in) {
        error = path + ": cannot open: " + std::strerror(errno);
        return false;
    }
    std::string line;
    for (int number = 1; std::getline(in, line); ++number) {
        const std::size_t hash = line.find('#');
        if (hash != std::string::npos) line.resize(hash);
        std::istringstream words(line);
        JointVector q;
        int got = 0;
        double v;
        while (words >> v) {
            if (got < 6) q[got] = v;
            ++got;
        }
        if (got == 0 && words.eof()) continue;
        if (got != 6 || !words.eof() || !q.allFinite()) {
            error = path + ":" + std::to_string(number) + ": expected 6 joint angles in rad";
            return false;
        }
        out.push_back(q);
    }
    if (out.empty()) {
        error = path + ": no poses";
        return false;
    }
    return true;
}

}  // namespace

int board_images_command(int argc, char** argv) {
    std::string cell_path = "board/sim/cell.toml", board_text, poses_path, out_dir;
    std::uint64_t seed = 1;
    Eigen::Matrix<double, 6, 1> mount;
    bool mount_given = false;
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        const bool has_value = i + 1 < argc;
        if (arg == "--cell" && has_value)
            cell_path = argv[++i];
        else if (arg == "--board" && has_value)
            board_text = argv[++i];
        else if (arg == "--poses" && has_value)
            poses_path = argv[++i];
        else if (arg == "--out" && has_value)
            out_dir = argv[++i];
        else if (arg == "--seed" && has_value)
            seed = std::strtoull(argv[++i], nullptr, 10);
        else if (arg == "--mount" && has_value) {
            mount_given = std::sscanf(argv[++i], "%lf,%lf,%lf,%lf,%lf,%lf", &mount[0], &mount[1], &mount[2], &mount[3],
                                      &mount[4], &mount[5]) == 6 &&
                          mount.allFinite();
            if (!mount_given) {
                std::fprintf(stderr, "parry-sim camera: --mount takes X,Y,Z,RX,RY,RZ (m, rad)\n");
                return 2;
            }
        } else if (arg == "--help" || arg == "-h") {
            std::fputs(kUsage, stdout);
            return 0;
        } else {
            std::fprintf(stderr, "parry-sim camera: unknown or incomplete option %s\n%s", arg.c_str(), kUsage);
            return 2;
        }
    }
    if (board_text.empty() || poses_path.empty() || out_dir.empty()) {
        std::fprintf(stderr, "parry-sim camera: --board needs --poses FILE and --out DIR\n%s", kUsage);
        return 2;
    }
    std::string why;
    calib::BoardSpec board;
    if (!calib::parse_board_spec(board_text, board, why)) {
        std::fprintf(stderr, "parry-sim camera: %s\n", why.c_str());
        return 2;
    }
    std::vector<JointVector> joints;
    if (!parse_joint_list(poses_path, joints, why)) {
        std::fprintf(stderr, "parry-sim camera: %s\n", why.c_str());
        return 1;
    }
    CellConfig cell;
    ErrorText error;
    StereoCalibration calibration;
    HandEyeCalibration hand_eye;
    if (load_cell_config(cell_path.c_str(), cell, error) != ConfigStatus::kOk ||
        load_stereo_calibration(cell.camera, calibration, error) != CalibrationStatus::kOk ||
        !load_camera_hand_eye(cell.camera, hand_eye, error)) {
        std::fprintf(stderr, "parry-sim camera: %s\n", error.c_str());
        return 1;
    }
    const Eigen::Isometry3d T_tool0_board =
        mount_given ? from_rotation_vector(mount.tail<3>(), mount.head<3>())
                    : from_rotation_vector(Eigen::Vector3d(0.0, 0.0, 0.1), Eigen::Vector3d::Zero()) *
                          Eigen::Translation3d(Eigen::Vector3d(0.0, 0.0, 0.02) - board.centre());
    const Eigen::Isometry3d T_base_camera = cell.camera.T_base_camera();
    std::error_code ec;
    std::filesystem::create_directories(out_dir, ec);
    if (ec) {
        std::fprintf(stderr, "parry-sim camera: cannot create %s: %s\n", out_dir.c_str(), ec.message().c_str());
        return 1;
    }
    BoardCamera camera(calibration.left, cell.camera.width, cell.camera.height, cell.camera.sim_noise, seed);
    const ArmGeometry geometry = irb1600_6_12_geometry();
    std::string poses;
    const std::vector<Eigen::Vector3d> corners = board.corners();
    for (std::size_t k = 0; k < joints.size(); ++k) {
        char name[32];
        std::snprintf(name, sizeof name, "board-%02zu.png", k + 1);
        const Eigen::Isometry3d T_base_tool0 = forward_tool0(geometry, joints[k]);
        const Eigen::Isometry3d T_camera_board = T_base_camera.inverse() * T_base_tool0 * T_tool0_board;
        const cv::Mat image = camera.render(board, T_camera_board);
        const std::string path = out_dir + "/" + name;
        if (!cv::imwrite(path, image)) {
            std::fprintf(stderr, "parry-sim camera: cannot write %s\n", path.c_str());
            return 1;
        }
        poses += calib::format_flange_pose(name, T_base_tool0);
        int in_view = 0;
        for (const Eigen::Vector3d& p : corners) {
            const Eigen::Vector3d c = T_camera_board * p;
            const Eigen::Vector2d px = project_point(calibration.left, c);
            in_view += c.z() > 0.0 && px.x() >= 0.0 && px.y() >= 0.0 && px.x() < cell.camera.width &&
                       px.y() < cell.camera.height;
        }
        const Eigen::Vector3d normal = T_camera_board.linear().col(2);
        const double tilt =
            std::acos(std::clamp(normal.dot((T_camera_board * board.centre()).normalized()), -1.0, 1.0));
        std::printf(
            "%s: board centre %.3f m from the camera, face tilted %.1f deg from the view ray, %d of %zu corners in "
            "view\n",
            name, (T_camera_board * board.centre()).norm(), tilt * 180.0 / 3.14159265358979323846, in_view,
            corners.size());
    }
    const std::string poses_out = out_dir + "/poses.txt";
    std::ofstream p(poses_out);
    p << "# tool0 in the robot base frame per image, as EGM feedback gives it: IMAGE X Y Z (mm) QW QX QY QZ\n" << poses;
    p.close();
    if (!p) {
        std::fprintf(stderr, "parry-sim camera: cannot write %s\n", poses_out.c_str());
        return 1;
    }
    const Eigen::AngleAxisd mount_rotation(T_tool0_board.linear());
    std::printf(
        "parry-sim camera: %zu board images of %dx%d -> %s/ (poses.txt); board on the flange "
        "T_tool0_board: translation [%.4f, %.4f, %.4f] m, rotation vector [%.4f, %.4f, %.4f] rad\n",
        joints.size(), cell.camera.width, cell.camera.height, out_dir.c_str(), T_tool0_board.translation().x(),
        T_tool0_board.translation().y(), T_tool0_board.translation().z(),
        mount_rotation.angle() * mount_rotation.axis().x(), mount_rotation.angle() * mount_rotation.axis().y(),
        mount_rotation.angle() * mount_rotation.axis().z());
    return 0;
}

}  // namespace parry::sim
