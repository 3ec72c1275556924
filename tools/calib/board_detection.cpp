#include "calib/board_detection.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace parry::calib {

namespace {

cv::Mat camera_matrix(const CameraIntrinsics& eye) {
    cv::Mat K(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) K.at<double>(r, c) = eye.K(r, c);
    }
    return K;
}

cv::Mat distortion(const CameraIntrinsics& eye) {
    cv::Mat D(1, kMaxDistortion, CV_64F);
    for (int i = 0; i < kMaxDistortion; ++i) D.at<double>(0, i) = eye.distortion[i];
    return D;
}

// The shortest distance between neighbouring corners, px: the scale of the sub-pixel window.
double corner_spacing(const std::vector<cv::Point2f>& corners, const BoardSpec& board) {
    double shortest = std::numeric_limits<double>::infinity();
    for (int r = 0; r < board.rows; ++r) {
        for (int c = 0; c < board.columns; ++c) {
            const cv::Point2f& p = corners[static_cast<std::size_t>(r * board.columns + c)];
            if (c + 1 < board.columns) {
                shortest =
                    std::min(shortest, cv::norm(p - corners[static_cast<std::size_t>(r * board.columns + c + 1)]));
            }
            if (r + 1 < board.rows) {
                shortest =
                    std::min(shortest, cv::norm(p - corners[static_cast<std::size_t>((r + 1) * board.columns + c)]));
            }
        }
    }
    return shortest;
}

}  // namespace

BoardView detect_board(const cv::Mat& grey, const BoardSpec& board, const CameraIntrinsics& eye) {
    BoardView view;
    std::vector<cv::Point2f> corners;
    const cv::Size pattern(board.columns, board.rows);
    if (!cv::findChessboardCorners(grey, pattern, corners,
                                   cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
        view.reason = "board not found: no " + std::to_string(board.columns) + "x" + std::to_string(board.rows) +
                      " grid of inner corners in the image (the whole board must be in view, not too oblique)";
        return view;
    }
    const double spacing = corner_spacing(corners, board);
    if (spacing < 6.0) {
        view.reason = "board too small in the image: corners " + std::to_string(spacing) +
                      " px apart (at least 6 px; bring it closer)";
        return view;
    }
    const int half_window = std::clamp(static_cast<int>(0.4 * spacing), 2, 11);
    cv::cornerSubPix(grey, corners, cv::Size(half_window, half_window), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-3));
    std::vector<cv::Point3f> object;
    for (const Eigen::Vector3d& p : board.corners()) {
        object.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
    }
    const cv::Mat K = camera_matrix(eye), D = distortion(eye);
    cv::Mat rvec, tvec;
    if (!cv::solvePnP(object, corners, K, D, rvec, tvec, false, cv::SOLVEPNP_ITERATIVE)) {
        view.reason = "cv::solvePnP found no board pose";
        return view;
    }
    std::vector<cv::Point2f> projected;
    cv::projectPoints(object, rvec, tvec, K, D, projected);
    double square_sum = 0.0;
    for (std::size_t i = 0; i < corners.size(); ++i) {
        const double e = cv::norm(projected[i] - corners[i]);
        square_sum += e * e;
        view.reprojection_max = std::max(view.reprojection_max, e);
        view.corners.emplace_back(corners[i].x, corners[i].y);
    }
    view.reprojection_rms = std::sqrt(square_sum / static_cast<double>(corners.size()));
    cv::Mat R;
    cv::Rodrigues(rvec, R);
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) view.T_camera_board.linear()(r, c) = R.at<double>(r, c);
        view.T_camera_board.translation()[r] = tvec.at<double>(r, 0);
    }
    view.found = true;
    return view;
}

}  // namespace parry::calib
