#include "calib/hand_eye_images.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

namespace parry::calib {

bool read_image_samples(const std::string& images_dir, const std::string& poses_path, const BoardSpec& board,
                        const CameraIntrinsics& eye, std::vector<ImageSample>& out, std::string& error) {
    out.clear();
    std::ifstream in(poses_path);
    if (!in) {
        error = poses_path + ": cannot open: " + std::strerror(errno);
        return false;
    }
    std::stringstream text;
    text << in.rdbuf();
    std::vector<FlangePose> poses;
    if (!parse_flange_poses(text.str(), poses_path, poses, error)) return false;
    if (poses.empty()) {
        error = poses_path + ": no poses (lines IMAGE X Y Z QW QX QY QZ)";
        return false;
    }
    for (const FlangePose& pose : poses) {
        ImageSample s;
        s.pose = pose;
        const std::string path = images_dir + "/" + pose.image;
        cv::Mat image = cv::imread(path, cv::IMREAD_GRAYSCALE);
        if (image.empty()) {
            s.reason = path + ": cannot read the image (missing, or not an image)";
        } else {
            s.view = detect_board(image, board, eye);
            if (!s.view.found) {
                s.reason = s.view.reason;
            } else if (s.view.reprojection_rms > kMaxReprojectionRms) {
                char text_rms[160];
                std::snprintf(text_rms, sizeof text_rms,
                              "corners reproject at %.2f px rms (more than %.1f px): a wrong board spec, a bent board "
                              "or motion blur",
                              s.view.reprojection_rms, kMaxReprojectionRms);
                s.reason = text_rms;
            } else {
                s.usable = true;
                s.sample.T_base_tool0 = pose.T_base_tool0;
                s.sample.T_camera_board = s.view.T_camera_board;
            }
        }
        out.push_back(s);
    }
    return true;
}

}  // namespace parry::calib
