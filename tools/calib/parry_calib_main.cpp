// parry-calib: calibrating the cell: the camera against the robot (hand-eye), the ball's colour band,
// the joint acceleration limits.
//
//   parry-calib handeye --samples FILE --out FILE [--method M]
//   parry-calib handeye --images DIR --poses FILE --board SPEC [--cell CELL.toml] --out FILE [--method M]
//   parry-calib hsv --recording FILE (--truth CSV | --roi FILE) ... --out DIR [--cell CELL.toml] [--evaluate]
//   parry-calib frames --recording FILE --out DIR
//   parry-calib limits --cell CELL.toml --out DIR [--joints ...] [--poses ...]   (limits_command.hpp)
//
// handeye: the eye-to-hand calibration of the stereo camera against the robot base. From
// samples of robot poses and board poses (tools/calib/hand_eye.hpp for the format), or from a
// folder of images of a board on the flange and the robot pose of each (tools/calib/
// flange_pose.hpp; the board is found and its pose solved with the cell's left-eye calibration).
// Prints T_base_camera, the board on the flange, per-sample residuals and what it left out and
// why, and the [camera.T_base_camera] lines for the cell; writes the calibration file the
// firmware loads through [camera] hand_eye (include/parry/hand_eye_file.hpp). Exit status 0 ok,
// 1 bad input or no solution, 2 usage.
//
// hsv: the ball's colour band from a recording of it (tools/calib/hsv_calibration.hpp).
// frames: every frame of a recording as DIR/SEQUENCE.png, to mark the ball in for hsv --roi.
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "calib/hand_eye.hpp"
#include "calib/hand_eye_images.hpp"
#include "calib/hsv_calibration.hpp"
#include "calib/limits_command.hpp"
#include "parry/cell_config_toml.hpp"
#include "parry/command_line.hpp"
#include "parry/hand_eye_file.hpp"
#include "parry/stereo_calibration.hpp"

namespace {

constexpr double kDegreesPerRadian = 180.0 / 3.14159265358979323846;

int usage() {
    std::fprintf(
        stderr,
        "usage: parry-calib handeye --samples FILE --out FILE [--method park|tsai|horaud|andreff|daniilidis]\n"
        "       parry-calib handeye --images DIR --poses FILE --board SPEC [--cell CELL.toml] --out FILE [--method M]\n"
        "         SPEC: chessboard:COLUMNSxROWS:SQUARE (inner corners, square side in m), e.g. chessboard:7x6:0.03\n"
        "         --cell: its [camera] calibration gives the left eye's intrinsics (default board/sim/cell.toml)\n"
        "       --compare CELL.toml: also prints how far the result is from that cell's T_base_camera (in the\n"
        "         simulated cell: the truth)\n"
        "       parry-calib hsv --recording FILE --truth CSV [--recording FILE --truth CSV ...] --out DIR [--cell "
        "CELL.toml] [--evaluate]\n"
        "       parry-calib hsv --recording FILE --roi FILE [--recording FILE --roi FILE ...] --out DIR [--cell "
        "CELL.toml] [--evaluate]\n"
        "         proposes [camera] hsv_lower, hsv_upper, min_pixels from the recorded ball, writes DIR/band.toml and\n"
        "         mask PNGs; --evaluate: judges the cell's band. Each --recording is followed by where its ball is:\n"
        "         --truth CSV   its base-frame centre per frame (parry-sim camera --truth), or\n"
        "         --roi FILE    boxes marked by hand, a line per frame you are sure of: SEQUENCE,X,Y,W,H,X,Y,W,H (px,\n"
        "                       the ball's box in the left eye's own image, then in the right's: X,Y its top-left\n"
        "                       pixel, W,H its size, tight around the blurred ball, wholly inside the eye), or\n"
        "                       SEQUENCE alone (no ball anywhere in that frame); # starts a comment. Frames not\n"
        "                       listed are neither fitted nor judged\n"
        "       parry-calib frames --recording FILE --out DIR\n"
        "         writes every frame as DIR/SEQUENCE.png (both eyes side by side), to mark the ball in for --roi\n"
        "       parry-calib limits --cell CELL.toml --out DIR [--joints ...] [--poses ...] [--robot]  (its own "
        "--help)\n");
    return 2;
}

void print_pose(const char* name, const Eigen::Isometry3d& T) {
    const Eigen::AngleAxisd aa(T.linear());
    const Eigen::Vector3d t = T.translation();
    std::printf("%s: translation [%.6f, %.6f, %.6f] m, rotation %.4f deg about [%.5f, %.5f, %.5f]\n", name, t.x(),
                t.y(), t.z(), aa.angle() * kDegreesPerRadian, aa.axis().x(), aa.axis().y(), aa.axis().z());
}

// The cell's inline form: translation and roll-pitch-yaw, R = Rz(yaw) Ry(pitch) Rx(roll).
void print_cell_lines(const Eigen::Isometry3d& T) {
    const Eigen::Matrix3d R = T.linear();
    const Eigen::Vector3d t = T.translation();
    const double roll = std::atan2(R(2, 1), R(2, 2));
    const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
    const double yaw = std::atan2(R(1, 0), R(0, 0));
    std::printf(
        "for the cell, either [camera] hand_eye = \"<the --out file>\" or, inline:\n"
        "[camera.T_base_camera]\ntranslation = [%.6f, %.6f, %.6f]  # m\nrpy = [%.9f, %.9f, %.9f]  # rad\n",
        t.x(), t.y(), t.z(), roll, pitch, yaw);
}

bool read_text(const std::string& path, std::string& text) {
    std::ifstream in(path);
    if (!in) {
        std::fprintf(stderr, "parry-calib: %s: cannot open: %s\n", path.c_str(), std::strerror(errno));
        return false;
    }
    std::stringstream s;
    s << in.rdbuf();
    text = s.str();
    return true;
}

// The samples of --images/--poses/--board, with a line per image; false (message printed) when
// the input cannot be used at all.
bool image_samples(const std::string& images, const std::string& poses, const std::string& board_text,
                   const std::string& cell_path, std::vector<parry::calib::HandEyeSample>& samples,
                   std::vector<std::string>& names) {
    parry::calib::BoardSpec board;
    std::string error;
    if (!parry::calib::parse_board_spec(board_text, board, error)) {
        std::fprintf(stderr, "parry-calib: --board %s\n", error.c_str());
        return false;
    }
    parry::CellConfig cell;
    parry::StereoCalibration calibration;
    parry::ErrorText why;
    if (parry::load_cell_config(cell_path.c_str(), cell, why) != parry::ConfigStatus::kOk ||
        parry::load_stereo_calibration(cell.camera, calibration, why) != parry::CalibrationStatus::kOk) {
        std::fprintf(stderr, "parry-calib: %s\n", why.c_str());
        return false;
    }
    std::vector<parry::calib::ImageSample> found;
    if (!parry::calib::read_image_samples(images, poses, board, calibration.left, found, error)) {
        std::fprintf(stderr, "parry-calib: %s\n", error.c_str());
        return false;
    }
    std::printf("image  board  reprojection rms / max [px]\n");
    for (const parry::calib::ImageSample& s : found) {
        if (s.usable) {
            std::printf("%s  found  %.3f / %.3f\n", s.pose.image.c_str(), s.view.reprojection_rms,
                        s.view.reprojection_max);
            samples.push_back(s.sample);
            names.push_back(s.pose.image);
        } else {
            std::printf("%s  rejected: %s\n", s.pose.image.c_str(), s.reason.c_str());
        }
    }
    std::printf("%zu of %zu images usable\n", samples.size(), found.size());
    return true;
}

int handeye(int argc, char** argv) {
    std::string samples_path, out_path, method_name = "park", images, poses, board, cell = "board/sim/cell.toml",
                                        compare;
    for (int i = 0; i < argc; ++i) {
        const std::string arg = argv[i];
        if (i + 1 >= argc) return usage();
        const std::string value = argv[++i];
        if (arg == "--samples")
            samples_path = value;
        else if (arg == "--out")
            out_path = value;
        else if (arg == "--method")
            method_name = value;
        else if (arg == "--images")
            images = value;
        else if (arg == "--poses")
            poses = value;
        else if (arg == "--board")
            board = value;
        else if (arg == "--cell")
            cell = value;
        else if (arg == "--compare")
            compare = value;
        else
            return usage();
    }
    const bool from_images = !images.empty() || !poses.empty() || !board.empty();
    if (out_path.empty() || (from_images == !samples_path.empty())) return usage();
    if (from_images && (images.empty() || poses.empty() || board.empty())) {
        std::fprintf(stderr, "parry-calib: --images, --poses and --board go together\n");
        return usage();
    }
    parry::calib::HandEyeMethod method;
    if (!parry::calib::parse_hand_eye_method(method_name, method)) {
        std::fprintf(stderr, "parry-calib: --method %s: must be park, tsai, horaud, andreff or daniilidis\n",
                     method_name.c_str());
        return 2;
    }
    std::string error;
    std::vector<parry::calib::HandEyeSample> samples;
    std::vector<std::string> names;
    if (from_images) {
        if (!image_samples(images, poses, board, cell, samples, names)) return 1;
        if (samples.size() < 3) {
            std::fprintf(stderr,
                         "parry-calib: too few poses: %zu image(s) with the board found, hand-eye calibration needs at "
                         "least 3 (15 or more, turned about different axes, for millimetres)\n",
                         samples.size());
            return 1;
        }
    } else {
        std::string text;
        if (!read_text(samples_path, text)) return 1;
        if (!parry::calib::parse_hand_eye_samples(text, samples_path, samples, error)) {
            std::fprintf(stderr, "parry-calib: %s\n", error.c_str());
            return 1;
        }
        for (std::size_t i = 0; i < samples.size(); ++i) names.push_back(std::to_string(i + 1));
    }
    parry::calib::HandEyeSolution solution;
    std::vector<parry::calib::RejectedSample> rejected;
    if (!parry::calib::solve_hand_eye_rejecting(samples, method, solution, rejected, error)) {
        std::fprintf(stderr, "parry-calib: %s\n", error.c_str());
        return 1;
    }
    print_pose("T_base_camera", solution.T_base_camera);
    print_pose("T_tool0_board", solution.T_tool0_board);
    std::printf("sample  position [mm]  angle [deg]\n");
    for (std::size_t i = 0; i < samples.size(); ++i) {
        std::printf("%s  %.3f  %.4f", names[i].c_str(), solution.position_residuals[i] * 1e3,
                    solution.angle_residuals[i] * kDegreesPerRadian);
        for (const parry::calib::RejectedSample& r : rejected) {
            if (r.index == i) std::printf("  left out: %s", r.reason.c_str());
        }
        std::printf("\n");
    }
    const parry::HandEyeCalibration& c = solution.calibration;
    std::printf(
        "residuals over %d samples (%zu left out): position rms %.3f mm, max %.3f mm; angle rms %.4f deg, max "
        "%.4f deg\n",
        c.samples, rejected.size(), c.position_rms * 1e3, c.position_max * 1e3, c.angle_rms * kDegreesPerRadian,
        c.angle_max * kDegreesPerRadian);
    print_cell_lines(solution.T_base_camera);
    if (!compare.empty()) {
        parry::CellConfig other;
        parry::HandEyeCalibration loaded;
        parry::ErrorText why;
        if (parry::load_cell_config(compare.c_str(), other, why) != parry::ConfigStatus::kOk ||
            !parry::load_camera_hand_eye(other.camera, loaded, why)) {
            std::fprintf(stderr, "parry-calib: --compare %s\n", why.c_str());
            return 1;
        }
        const Eigen::Isometry3d off = other.camera.T_base_camera().inverse() * solution.T_base_camera;
        std::printf("differs from %s's T_base_camera by %.3f mm and %.4f deg\n", compare.c_str(),
                    off.translation().norm() * 1e3, Eigen::AngleAxisd(off.linear()).angle() * kDegreesPerRadian);
    }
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

void print_score(const char* what, const parry::calib::BandScore& s) {
    std::printf("%s: detection %.2f %% (%d of %d frames with the ball in view), false-blob frames %.2f %% (%d of %d)\n",
                what, 100.0 * s.detection_rate(), s.detected, s.visible, 100.0 * s.false_rate(), s.false_frames,
                s.frames);
}

// The band's masks of up to 8 frames spread over the recording, each beside its frame.
bool write_masks(const std::string& dir, const std::vector<parry::calib::RecordedFrame>& frames,
                 const parry::calib::ColourBand& band) {
    const std::size_t count = std::min<std::size_t>(8, frames.size());
    for (std::size_t k = 0; k < count; ++k) {
        const parry::calib::RecordedFrame& f = frames[k * (frames.size() - 1) / std::max<std::size_t>(1, count - 1)];
        const std::string stem = dir + "/" + std::to_string(f.sequence);
        if (!cv::imwrite(stem + "-mask.png", parry::calib::band_mask(f.bgr, band)) ||
            !cv::imwrite(stem + "-frame.png", f.bgr)) {
            std::fprintf(stderr, "parry-calib: cannot write %s-mask.png\n", stem.c_str());
            return false;
        }
    }
    std::printf("wrote the band's masks of %zu frames to %s/ (SEQUENCE-mask.png beside SEQUENCE-frame.png)\n", count,
                dir.c_str());
    return true;
}

// --out DIR and the folders above it; false (said on stderr) when it cannot be made.
bool make_out_dir(const std::string& dir) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) std::fprintf(stderr, "parry-calib: cannot create %s: %s\n", dir.c_str(), ec.message().c_str());
    return !ec;
}

int frames(int argc, char** argv) {
    std::string recording, out_dir;
    for (int i = 0; i + 1 < argc; i += 2) {
        const std::string arg = argv[i];
        if (arg == "--recording")
            recording = argv[i + 1];
        else if (arg == "--out")
            out_dir = argv[i + 1];
        else
            return usage();
    }
    if (recording.empty() || out_dir.empty() || argc % 2 != 0) return usage();
    std::vector<parry::calib::RecordedFrame> all;
    std::string error;
    if (!parry::calib::read_recording(recording, all, error)) {
        std::fprintf(stderr, "parry-calib: %s\n", error.c_str());
        return 1;
    }
    if (!make_out_dir(out_dir)) return 1;
    for (const parry::calib::RecordedFrame& f : all) {
        const std::string path = out_dir + "/" + std::to_string(f.sequence) + ".png";
        if (!cv::imwrite(path, f.bgr)) {
            std::fprintf(stderr, "parry-calib: cannot write %s\n", path.c_str());
            return 1;
        }
    }
    std::printf("wrote %zu frames of %dx%d (eyes of %dx%d side by side) to %s/SEQUENCE.png, sequence %llu..%llu\n",
                all.size(), all[0].bgr.cols, all[0].bgr.rows, all[0].bgr.cols / 2, all[0].bgr.rows, out_dir.c_str(),
                static_cast<unsigned long long>(all.front().sequence),
                static_cast<unsigned long long>(all.back().sequence));
    return 0;
}

int hsv(int argc, char** argv) {
    std::vector<std::string> recordings;
    std::vector<std::pair<bool, std::string>> wheres;  // per recording: (an ROI file?, its path)
    std::string out_dir, cell_path = "board/sim/cell.toml";
    bool evaluate = false;
    for (int i = 0; i < argc; ++i) {
        const std::string arg = argv[i];
        if (arg == "--evaluate") {
            evaluate = true;
            continue;
        }
        if (i + 1 >= argc) return usage();
        const std::string value = argv[++i];
        if (arg == "--recording")
            recordings.push_back(value);
        else if (arg == "--out")
            out_dir = value;
        else if (arg == "--truth")
            wheres.emplace_back(false, value);
        else if (arg == "--roi")
            wheres.emplace_back(true, value);
        else if (arg == "--cell")
            cell_path = value;
        else
            return usage();
    }
    if (recordings.empty() || out_dir.empty() || wheres.size() != recordings.size()) {
        std::fprintf(
            stderr,
            "parry-calib: hsv: every --recording FILE needs its --truth CSV or --roi FILE, in the same order\n");
        return usage();
    }
    parry::CellConfig cell;
    parry::StereoCalibration calibration;
    parry::HandEyeCalibration mount;
    parry::ErrorText why;
    if (parry::load_cell_config(cell_path.c_str(), cell, why) != parry::ConfigStatus::kOk ||
        parry::load_stereo_calibration(cell.camera, calibration, why) != parry::CalibrationStatus::kOk ||
        !parry::load_camera_hand_eye(cell.camera, mount, why)) {
        std::fprintf(stderr, "parry-calib: %s\n", why.c_str());
        return 1;
    }
    std::string error;
    std::vector<parry::calib::RecordedFrame> frames, first;
    std::vector<parry::calib::BallInFrame> balls;
    for (std::size_t r = 0; r < recordings.size(); ++r) {
        std::vector<parry::calib::RecordedFrame> these;
        std::vector<parry::calib::BallInFrame> where;
        if (!parry::calib::read_recording(recordings[r], these, error)) {
            std::fprintf(stderr, "parry-calib: %s\n", error.c_str());
            return 1;
        }
        if (these[0].bgr.cols != 2 * cell.camera.width || these[0].bgr.rows != cell.camera.height) {
            std::fprintf(stderr, "parry-calib: %s: frames of %dx%d, %s's [camera] gives %dx%d (two eyes of %dx%d)\n",
                         recordings[r].c_str(), these[0].bgr.cols, these[0].bgr.rows, cell_path.c_str(),
                         2 * cell.camera.width, cell.camera.height, cell.camera.width, cell.camera.height);
            return 1;
        }
        const auto& [is_roi, where_path] = wheres[r];
        const bool found =
            is_roi ? parry::calib::ball_from_roi(where_path, cell.camera.width, cell.camera.height, these, where, error)
                   : parry::calib::ball_from_truth(where_path, cell.camera, calibration, cell.ball_radius, these, where,
                                                   error);
        if (!found) {
            std::fprintf(stderr, "parry-calib: %s\n", error.c_str());
            return 1;
        }
        if (r == 0) first = these;
        frames.insert(frames.end(), these.begin(), these.end());
        balls.insert(balls.end(), where.begin(), where.end());
    }
    if (!make_out_dir(out_dir)) return 1;
    parry::calib::ColourBand band;
    if (evaluate) {
        for (int k = 0; k < 3; ++k) {
            band.lower[k] = cell.camera.hsv_lower[k];
            band.upper[k] = cell.camera.hsv_upper[k];
        }
        band.min_pixels = cell.camera.min_pixels;
        std::printf("%s's band: hsv_lower = [%.1f, %.1f, %.1f], hsv_upper = [%.1f, %.1f, %.1f], min_pixels = %d\n",
                    cell_path.c_str(), band.lower[0], band.lower[1], band.lower[2], band.upper[0], band.upper[1],
                    band.upper[2], band.min_pixels);
        print_score("on all frames", parry::calib::score_band(frames, balls, band));
        return write_masks(out_dir, first, band) ? 0 : 1;
    }
    parry::calib::Proposal proposal;
    if (!parry::calib::propose_band(frames, balls, proposal, error)) {
        std::fprintf(stderr, "parry-calib: %s\n", error.c_str());
        return 1;
    }
    band = proposal.band;
    char lines[512];
    std::snprintf(lines, sizeof lines,
                  "hsv_lower = [%.1f, %.1f, %.1f]\nhsv_upper = [%.1f, %.1f, %.1f]\nmin_pixels = %d\n",
                  std::floor(band.lower[0] * 10.0) / 10.0, std::floor(band.lower[1] * 10.0) / 10.0,
                  std::floor(band.lower[2] * 10.0) / 10.0, std::ceil(band.upper[0] * 10.0) / 10.0, band.upper[1],
                  band.upper[2], band.min_pixels);
    std::printf("fitted to %d core pixels of the ball in %d frames (the band %.0f robust sigmas beyond them):\n%s",
                proposal.core_pixels, proposal.fitted.visible, proposal.margin, lines);
    print_score("on the fitting frames (even sequence numbers)", proposal.fitted);
    print_score("expected (the other frames, not used for the fit)", proposal.expected);
    const std::string band_path = out_dir + "/band.toml";
    std::ofstream out(band_path);
    out << "# parry-calib hsv: the colour band for the cell's [camera], from " << recordings.size() << " recording(s)\n"
        << lines;
    out.close();
    if (!out) {
        std::fprintf(stderr, "parry-calib: %s: cannot write\n", band_path.c_str());
        return 1;
    }
    std::printf("wrote %s (paste into the cell's [camera])\n", band_path.c_str());
    return write_masks(out_dir, first, band) ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
    parry::LongOptions long_options(argc, argv);
    if (!long_options.apply(argc, argv, "parry-calib")) return 2;
    if (argc < 2) return usage();
    if (std::strcmp(argv[1], "handeye") == 0) return handeye(argc - 2, argv + 2);
    if (std::strcmp(argv[1], "hsv") == 0) return hsv(argc - 2, argv + 2);
    if (std::strcmp(argv[1], "frames") == 0) return frames(argc - 2, argv + 2);
    if (std::strcmp(argv[1], "limits") == 0) return parry::calib::limits_command(argc - 2, argv + 2);
    return usage();
}
