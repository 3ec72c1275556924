// parry-calib: camera calibration for the cell.
//
//   parry-calib handeye --samples FILE --out FILE [--method park|tsai|horaud|andreff|daniilidis]
//   parry-calib limits --cell CELL.toml --out DIR [--joints ...] [--poses ...]   (limits_command.hpp)
//
// handeye: the eye-to-hand calibration of the stereo camera against the robot base from robot
// poses and board poses (tools/calib/hand_eye.hpp for the sample format). Prints T_base_camera,
// the board on the flange and per-sample residuals, writes the calibration file the firmware
// loads (include/parry/hand_eye_file.hpp). Exit status 0 ok, 1 bad input or no solution, 2 usage.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include "calib/hand_eye.hpp"
#include "calib/limits_command.hpp"
#include "parry/command_line.hpp"

namespace {

constexpr double kDegreesPerRadian = 180.0 / 3.14159265358979323846;

int usage() {
    std::fprintf(stderr,
                 "usage: parry-calib handeye --samples FILE --out FILE [--method park|tsai|horaud|andreff|daniilidis]\n");
    return 2;
}

void print_pose(const char* name, const Eigen::Isometry3d& T) {
    const Eigen::AngleAxisd aa(T.linear());
    const Eigen::Vector3d t = T.translation();
    std::printf("%s: translation [%.6f, %.6f, %.6f] m, rotation %.4f deg about [%.5f, %.5f, %.5f]\n", name, t.x(),
                t.y(), t.z(), aa.angle() * kDegreesPerRadian, aa.axis().x(), aa.axis().y(), aa.axis().z());
}

int handeye(int argc, char** argv) {
    std::string samples_path, out_path, method_name = "park";
    for (int i = 0; i < argc; ++i) {
        const std::string arg = argv[i];
        if (i + 1 >= argc) return usage();
        if (arg == "--samples") {
            samples_path = argv[++i];
        } else if (arg == "--out") {
            out_path = argv[++i];
        } else if (arg == "--method") {
            method_name = argv[++i];
        } else {
            return usage();
        }
    }
    if (samples_path.empty() || out_path.empty()) return usage();
    parry::calib::HandEyeMethod method;
    if (!parry::calib::parse_hand_eye_method(method_name, method)) {
        std::fprintf(stderr, "parry-calib: --method %s: must be park, tsai, horaud, andreff or daniilidis\n",
                     method_name.c_str());
        return 2;
    }
    std::ifstream in(samples_path);
    if (!in) {
        std::fprintf(stderr, "parry-calib: %s: cannot open: %s\n", samples_path.c_str(), std::strerror(errno));
        return 1;
    }
    std::stringstream text;
    text << in.rdbuf();
    std::string error;
    std::vector<parry::calib::HandEyeSample> samples;
    parry::calib::HandEyeSolution solution;
    if (!parry::calib::parse_hand_eye_samples(text.str(), samples_path, samples, error) ||
        !parry::calib::solve_hand_eye(samples, method, solution, error)) {
        std::fprintf(stderr, "parry-calib: %s\n", error.c_str());
        return 1;
    }
    print_pose("T_base_camera", solution.T_base_camera);
    print_pose("T_tool0_board", solution.T_tool0_board);
    std::printf("sample  position [mm]  angle [deg]\n");
    for (std::size_t i = 0; i < samples.size(); ++i) {
        std::printf("%6zu  %13.3f  %11.4f\n", i + 1, solution.position_residuals[i] * 1e3,
                    solution.angle_residuals[i] * kDegreesPerRadian);
    }
    const parry::HandEyeCalibration& c = solution.calibration;
    std::printf("residuals over %d samples: position rms %.3f mm, max %.3f mm; angle rms %.4f deg, max %.4f deg\n",
                c.samples, c.position_rms * 1e3, c.position_max * 1e3, c.angle_rms * kDegreesPerRadian,
                c.angle_max * kDegreesPerRadian);
    std::ofstream out(out_path);
    out << parry::calib::format_hand_eye(c);
    out.close();
    if (!out) {
        std::fprintf(stderr, "parry-calib: %s: cannot write\n", out_path.c_str());
        return 1;
    }
    std::printf("wrote %s\n", out_path.c_str());
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    parry::LongOptions long_options(argc, argv);
    if (!long_options.apply(argc, argv, "parry-calib")) return 2;
    if (argc < 2) return usage();
    if (std::strcmp(argv[1], "handeye") == 0) return handeye(argc - 2, argv + 2);
    if (std::strcmp(argv[1], "limits") == 0) return parry::calib::limits_command(argc - 2, argv + 2);
    return usage();
}
