// Calibration files and stereo geometry against OpenCV: files written by cv::FileStorage are
// read back identically, projection matches cv::projectPoints, rectification cv::stereoRectify,
// triangulation cv::triangulatePoints; broken files fail naming the file, key and line.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <random>
#include <sstream>
#include <string>
#include <unistd.h>

#include "parry/cell_config_toml.hpp"
#include "parry/stereo_calibration.hpp"
#include "../repo_file.hpp"

namespace parry {
namespace {

namespace fs = std::filesystem;

struct TempFile {
    std::string path;
    explicit TempFile(const std::string& name) {
        path = (fs::temp_directory_path() / ("parry-calib-" + std::to_string(::getpid()) + "-" + name)).string();
    }
    ~TempFile() {
        std::error_code ignored;
        fs::remove(path, ignored);
    }
    void write(const std::string& text) const { std::ofstream(path) << text; }
    [[nodiscard]] std::string read() const {
        std::ifstream in(path);
        std::stringstream s;
        s << in.rdbuf();
        return s.str();
    }
};

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// A plausible ZED-like pair with distortion, as OpenCV matrices.
struct CvPair {
    cv::Mat K1, D1, K2, D2, R, T;
    cv::Size size{1280, 720};
};

CvPair make_pair(std::mt19937_64& rng, int distortion_count) {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    CvPair p;
    p.K1 = (cv::Mat_<double>(3, 3) << 530 + 5 * u(rng), 0, 640 + 8 * u(rng), 0, 530 + 5 * u(rng), 360 + 8 * u(rng), 0,
            0, 1);
    p.K2 = (cv::Mat_<double>(3, 3) << 530 + 5 * u(rng), 0, 640 + 8 * u(rng), 0, 530 + 5 * u(rng), 360 + 8 * u(rng), 0,
            0, 1);
    p.D1 = cv::Mat::zeros(1, distortion_count, CV_64F);
    p.D2 = cv::Mat::zeros(1, distortion_count, CV_64F);
    const double scale[8] = {0.05, 0.02, 0.001, 0.001, 0.005, 0.01, 0.005, 0.002};
    for (int i = 0; i < distortion_count; ++i) {
        p.D1.at<double>(0, i) = scale[i] * u(rng);
        p.D2.at<double>(0, i) = scale[i] * u(rng);
    }
    const cv::Mat rvec = (cv::Mat_<double>(3, 1) << 0.01 * u(rng), 0.01 * u(rng), 0.01 * u(rng));
    cv::Rodrigues(rvec, p.R);
    p.T = (cv::Mat_<double>(3, 1) << -0.12 + 0.002 * u(rng), 0.001 * u(rng), 0.001 * u(rng));
    return p;
}

Eigen::MatrixXd eigen(const cv::Mat& m) {
    cv::Mat d;
    m.convertTo(d, CV_64F);
    Eigen::MatrixXd e(d.rows, d.cols);
    for (int r = 0; r < d.rows; ++r) {
        for (int c = 0; c < d.cols; ++c) e(r, c) = d.at<double>(r, c);
    }
    return e;
}

void write_yaml(const std::string& path, const CvPair& p, bool rectification, int image_width = 0) {
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    if (image_width > 0) fs << "image_width" << image_width << "image_height" << p.size.height;
    fs << "K1" << p.K1 << "D1" << p.D1 << "K2" << p.K2 << "D2" << p.D2 << "R" << p.R << "T" << p.T;
    if (rectification) {
        cv::Mat R1, R2, P1, P2, Q;
        cv::stereoRectify(p.K1, p.D1, p.K2, p.D2, p.size, p.R, p.T, R1, R2, P1, P2, Q);
        fs << "R1" << R1 << "R2" << R2 << "P1" << P1 << "P2" << P2 << "Q" << Q;
    }
    fs << "calibration_note"
       << "written by the test";
}

void expect_same(const StereoCalibration& cal, const CvPair& p) {
    EXPECT_EQ(Eigen::MatrixXd(cal.left.K), eigen(p.K1));
    EXPECT_EQ(Eigen::MatrixXd(cal.right.K), eigen(p.K2));
    EXPECT_EQ(Eigen::MatrixXd(cal.R), eigen(p.R));
    EXPECT_EQ(Eigen::MatrixXd(cal.T), eigen(p.T));
    for (int i = 0; i < p.D1.cols; ++i) {
        EXPECT_EQ(cal.left.distortion[i], p.D1.at<double>(0, i)) << i;
        EXPECT_EQ(cal.right.distortion[i], p.D2.at<double>(0, i)) << i;
    }
    for (int i = p.D1.cols; i < kMaxDistortion; ++i) EXPECT_EQ(cal.left.distortion[i], 0.0);
}

TEST(OpenCvYaml, FilesWrittenByFileStorageReadBackIdentically) {
    std::mt19937_64 rng(1);
    for (const int count : {4, 5, 8}) {
        for (const bool rectification : {false, true}) {
            SCOPED_TRACE(count);
            const CvPair p = make_pair(rng, count);
            TempFile file("stereo.yaml");
            write_yaml(file.path, p, rectification, 1280);
            StereoCalibration cal;
            ErrorText error;
            ASSERT_EQ(load_opencv_stereo_yaml(file.path.c_str(), cal, error), CalibrationStatus::kOk) << error.c_str();
            expect_same(cal, p);
            EXPECT_EQ(cal.width, 1280);
            EXPECT_EQ(cal.height, 720);
            EXPECT_EQ(cal.has_rectification, rectification);
        }
    }
}

TEST(OpenCvYaml, SinglePrecisionMatricesAndColumnVectors) {
    std::mt19937_64 rng(2);
    CvPair p = make_pair(rng, 5);
    cv::Mat K1f, D1col;
    p.K1.convertTo(K1f, CV_32F);
    D1col = p.D1.t();
    TempFile file("float.yml");
    {
        cv::FileStorage fs(file.path, cv::FileStorage::WRITE);
        fs << "K1" << K1f << "D1" << D1col << "K2" << p.K2 << "D2" << p.D2 << "R" << p.R << "T" << p.T.t();
    }
    StereoCalibration cal;
    ErrorText error;
    ASSERT_EQ(load_opencv_stereo_yaml(file.path.c_str(), cal, error), CalibrationStatus::kOk) << error.c_str();
    EXPECT_EQ(Eigen::MatrixXd(cal.left.K), eigen(K1f));
    EXPECT_EQ(cal.left.distortion[4], p.D1.at<double>(0, 4));
    EXPECT_EQ(Eigen::MatrixXd(cal.T), eigen(p.T));
}

struct Broken {
    std::string from, to;  // text replacement in a valid file
    CalibrationStatus status;
    std::string names;  // what the message must name
    bool has_line;
};

TEST(OpenCvYaml, BrokenFilesSayWhatAndWhere) {
    std::mt19937_64 rng(3);
    const CvPair p = make_pair(rng, 5);
    TempFile file("broken.yaml");
    write_yaml(file.path, p, false);
    const std::string good = file.read();
    const Broken cases[] = {
        {"D2:", "D3:", CalibrationStatus::kMissingKey, "D2", false},
        {"%YAML:1.0", "# not yaml", CalibrationStatus::kSyntaxError, "%YAML", true},
        {"   rows: 3\n   cols: 3\n   dt: d\n   data: [ ", "   rows: 3\n   cols: 3\n   dt: d\n   data: [ abc, ",
         CalibrationStatus::kBadValue, "\"abc\" is not a number", true},
        {"dt: d", "dt: u", CalibrationStatus::kBadValue, "dt must be d or f", true},
        {"rows: 3", "rows: 2", CalibrationStatus::kBadValue, "K1", true},
        {"   rows: 1\n   cols: 5", "   rows: 1\n   cols: 6", CalibrationStatus::kBadValue, "D1", true},
        {"   rows: 1\n   cols: 5", "   rows: 1\n   cols: 3", CalibrationStatus::kBadValue, "D1", true},
    };
    for (const Broken& c : cases) {
        SCOPED_TRACE(c.to);
        std::string text = good;
        const std::size_t at = text.find(c.from);
        ASSERT_NE(at, std::string::npos) << "test text not found: " << c.from;
        text.replace(at, c.from.size(), c.to);
        file.write(text);
        StereoCalibration cal;
        ErrorText error;
        EXPECT_EQ(load_opencv_stereo_yaml(file.path.c_str(), cal, error), c.status) << error.c_str();
        const std::string message = error.c_str();
        EXPECT_EQ(message.rfind(file.path + ": ", 0), 0u) << message;
        EXPECT_TRUE(contains(message, c.names)) << message;
        EXPECT_EQ(contains(message, " (line "), c.has_line) << message;
    }
    {  // an unclosed data list
        std::string text = good.substr(0, good.find("]"));
        file.write(text);
        StereoCalibration cal;
        ErrorText error;
        EXPECT_EQ(load_opencv_stereo_yaml(file.path.c_str(), cal, error), CalibrationStatus::kSyntaxError);
        EXPECT_TRUE(contains(error.c_str(), "never closed")) << error.c_str();
    }
    {  // T in millimetres, as a calibration board measured in mm gives it
        CvPair mm = p;
        mm.T = p.T * 1000.0;
        write_yaml(file.path, mm, false);
        StereoCalibration cal;
        ErrorText error;
        EXPECT_EQ(load_opencv_stereo_yaml(file.path.c_str(), cal, error), CalibrationStatus::kBadValue);
        EXPECT_TRUE(contains(error.c_str(), "millimetres")) << error.c_str();
    }
    {
        StereoCalibration cal;
        ErrorText error;
        EXPECT_EQ(load_opencv_stereo_yaml("/nonexistent/stereo.yaml", cal, error), CalibrationStatus::kFileError);
        EXPECT_TRUE(contains(error.c_str(), "/nonexistent/stereo.yaml: cannot open")) << error.c_str();
    }
}

TEST(StereoGeometry, ProjectionMatchesOpenCv) {
    std::mt19937_64 rng(4);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (const int count : {5, 8}) {
        const CvPair p = make_pair(rng, count);
        CameraIntrinsics eye;
        eye.K = eigen(p.K1);
        for (int i = 0; i < count; ++i) eye.distortion[i] = p.D1.at<double>(0, i);
        std::vector<cv::Point3d> points;
        for (int i = 0; i < 200; ++i) points.emplace_back(2.0 * u(rng), 1.2 * u(rng), 1.0 + 5.0 * (u(rng) + 1.0));
        std::vector<cv::Point2d> projected;
        cv::projectPoints(points, cv::Mat::zeros(3, 1, CV_64F), cv::Mat::zeros(3, 1, CV_64F), p.K1, p.D1, projected);
        double worst = 0.0, worst_inverse = 0.0;
        for (std::size_t i = 0; i < points.size(); ++i) {
            const Eigen::Vector3d X(points[i].x, points[i].y, points[i].z);
            const Eigen::Vector2d ours = project_point(eye, X);
            worst = std::max(worst, (ours - Eigen::Vector2d(projected[i].x, projected[i].y)).norm());
            const Eigen::Vector2d n = undistort_pixel(eye, Eigen::Vector2d(projected[i].x, projected[i].y));
            worst_inverse = std::max(worst_inverse, (n - Eigen::Vector2d(X.x() / X.z(), X.y() / X.z())).norm());
        }
        EXPECT_LT(worst, 1e-9) << count << " coefficients";
        EXPECT_LT(worst_inverse, 1e-10) << count << " coefficients";
    }
}

TEST(StereoGeometry, RectificationAndTriangulationMatchOpenCv) {
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int trial = 0; trial < 5; ++trial) {
        const CvPair p = make_pair(rng, 5);
        TempFile file("tri.yaml");
        write_yaml(file.path, p, false);
        StereoCalibration cal;
        ErrorText error;
        ASSERT_EQ(load_opencv_stereo_yaml(file.path.c_str(), cal, error), CalibrationStatus::kOk) << error.c_str();
        const Rectification ours = make_rectification(cal);
        cv::Mat R1, R2, P1, P2, Q;
        cv::stereoRectify(p.K1, p.D1, p.K2, p.D2, p.size, p.R, p.T, R1, R2, P1, P2, Q);
        EXPECT_LT((Eigen::MatrixXd(ours.R1) - eigen(R1)).cwiseAbs().maxCoeff(), 1e-12);
        EXPECT_LT((Eigen::MatrixXd(ours.R2) - eigen(R2)).cwiseAbs().maxCoeff(), 1e-12);
        EXPECT_NEAR(ours.baseline, -P2.at<double>(0, 3) / P2.at<double>(0, 0), 1e-12);
        // The same calibration with OpenCV's own rectification in the file.
        write_yaml(file.path, p, true);
        StereoCalibration with_rect;
        ASSERT_EQ(load_opencv_stereo_yaml(file.path.c_str(), with_rect, error), CalibrationStatus::kOk);
        const Rectification theirs = make_rectification(with_rect);

        std::vector<cv::Point3d> points;
        for (int i = 0; i < 50; ++i) points.emplace_back(1.5 * u(rng), 0.8 * u(rng), 1.0 + 5.0 * (u(rng) + 1.0));
        std::vector<cv::Point2d> left, right;
        cv::Mat rvec;
        cv::Rodrigues(p.R, rvec);
        cv::projectPoints(points, cv::Mat::zeros(3, 1, CV_64F), cv::Mat::zeros(3, 1, CV_64F), p.K1, p.D1, left);
        cv::projectPoints(points, rvec, p.T, p.K2, p.D2, right);
        // OpenCV: undistort to normalised coordinates, triangulate with [I|0] and [R|T].
        std::vector<cv::Point2d> nl, nr;
        const cv::TermCriteria exact(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-15);
        cv::undistortPoints(left, nl, p.K1, p.D1, cv::noArray(), cv::noArray(), exact);
        cv::undistortPoints(right, nr, p.K2, p.D2, cv::noArray(), cv::noArray(), exact);
        cv::Mat Pl = cv::Mat::eye(3, 4, CV_64F), Pr(3, 4, CV_64F);
        p.R.copyTo(Pr(cv::Rect(0, 0, 3, 3)));
        p.T.copyTo(Pr(cv::Rect(3, 0, 1, 3)));
        cv::Mat homogeneous;
        cv::triangulatePoints(Pl, Pr, nl, nr, homogeneous);
        double worst_cv = 0.0, worst_ours = 0.0, worst_file = 0.0;
        for (std::size_t i = 0; i < points.size(); ++i) {
            const Eigen::Vector3d truth(points[i].x, points[i].y, points[i].z);
            const cv::Mat h = homogeneous.col(static_cast<int>(i));
            const Eigen::Vector3d oracle(h.at<double>(0) / h.at<double>(3), h.at<double>(1) / h.at<double>(3),
                                         h.at<double>(2) / h.at<double>(3));
            const auto triangulate = [&](const Rectification& r) {
                const Eigen::Vector2d l = rectify_pixel(cal.left, r.R1, r.f, r.cx_left, r.cy, {left[i].x, left[i].y});
                const Eigen::Vector2d rr =
                    rectify_pixel(cal.right, r.R2, r.f, r.cx_right, r.cy, {right[i].x, right[i].y});
                EXPECT_NEAR(l.y(), rr.y(), 1e-8);  // rows line up after rectification
                return triangulate_rectified(r, l, rr);
            };
            worst_cv = std::max(worst_cv, (oracle - truth).norm());
            worst_ours = std::max(worst_ours, (triangulate(ours) - oracle).norm());
            worst_file = std::max(worst_file, (triangulate(theirs) - oracle).norm());
        }
        EXPECT_LT(worst_cv, 1e-6);
        EXPECT_LT(worst_ours, 1e-6);
        EXPECT_LT(worst_file, 1e-6);
    }
}

const char* const kZedConf =
    "[LEFT_CAM_HD]\nfx=528.6\nfy=528.3\ncx=639.6\ncy=359.7\nk1=-0.0412\nk2=0.0101\np1=0.0002\np2=-0.0001\nk3=-0."
    "0048\n\n"
    "[RIGHT_CAM_HD]\nfx = 529.05\nfy = 528.7\ncx = 638.9\ncy = 360.5\nk1 = -0.0398\nk2 = 0.0094\np1 = -0.0001\np2 = "
    "0.0003\n"
    "k3 = -0.0043\n\n"
    "[LEFT_CAM_VGA]\nfx=264.3\nfy=264.15\ncx=335.3\ncy=187.4\nk1=-0.04\nk2=0.01\np1=0\np2=0\nk3=0\n\n"
    "[RIGHT_CAM_VGA]\nfx=264.5\nfy=264.35\ncx=334.95\ncy=187.8\nk1=-0.04\nk2=0.01\np1=0\np2=0\nk3=0\n\n"
    "[STEREO]\nBaseline=119.87\nTY=0.12\nTZ=-0.25\nCV_HD=0.0031\nRX_HD=0.0012\nRZ_HD=-0.0006\n"
    "CV_VGA=0.0021\nRX_VGA=0.0011\nRZ_VGA=-0.0005\n\n[MISC]\nSensor_ID=1\n";

TEST(ZedConf, ReadsTheResolutionsSections) {
    TempFile file("SN123.conf");
    file.write(kZedConf);
    StereoCalibration cal;
    ErrorText error;
    ASSERT_EQ(load_zed_conf(file.path.c_str(), 1280, 720, cal, error), CalibrationStatus::kOk) << error.c_str();
    EXPECT_EQ(cal.left.K(0, 0), 528.6);
    EXPECT_EQ(cal.right.K(1, 2), 360.5);
    EXPECT_EQ(cal.right.distortion[4], -0.0043);
    EXPECT_EQ(cal.right.distortion[3], 0.0003);
    // R is the rotation vector (RX, CV, RZ); T puts the right eye at (Baseline, TY, TZ) mm.
    cv::Mat R;
    cv::Rodrigues(cv::Mat(cv::Vec3d(0.0012, 0.0031, -0.0006)), R);
    EXPECT_LT((Eigen::MatrixXd(cal.R) - eigen(R)).cwiseAbs().maxCoeff(), 1e-15);
    const Eigen::Vector3d centre = -cal.R.transpose() * cal.T;
    EXPECT_LT((centre - Eigen::Vector3d(0.11987, 0.00012, -0.00025)).norm(), 1e-15);
    ASSERT_EQ(load_zed_conf(file.path.c_str(), 672, 376, cal, error), CalibrationStatus::kOk) << error.c_str();
    EXPECT_EQ(cal.left.K(0, 0), 264.3);
    EXPECT_EQ(cal.width, 672);
    // The board's own file loads at both of the ZED 2i's stereo modes used here.
    const std::string board = testing::repo_file("board/sim/zed2i-sim.conf");
    EXPECT_EQ(load_zed_conf(board.c_str(), 672, 376, cal, error), CalibrationStatus::kOk) << error.c_str();
    EXPECT_EQ(load_zed_conf(board.c_str(), 1280, 720, cal, error), CalibrationStatus::kOk) << error.c_str();
}

TEST(ZedConf, BrokenFilesSayWhatAndWhere) {
    TempFile file("SN124.conf");
    const std::string good = kZedConf;
    const Broken cases[] = {
        {"fy = 528.7\n", "", CalibrationStatus::kMissingKey, "missing key fy in [RIGHT_CAM_HD]", false},
        {"fx=528.6", "fx=5x8.6", CalibrationStatus::kBadValue, "[LEFT_CAM_HD] fx = \"5x8.6\" is not a number", true},
        {"RZ_HD=-0.0006\n", "", CalibrationStatus::kMissingKey, "RZ_HD", false},
        {"Baseline=119.87", "Baseline=1198.7", CalibrationStatus::kBadValue, "baseline", false},
        {"[STEREO]", "[STEREO", CalibrationStatus::kSyntaxError, "without ]", true},
        {"Sensor_ID=1", "Sensor_ID", CalibrationStatus::kSyntaxError, "key = value", true},
    };
    for (const Broken& c : cases) {
        SCOPED_TRACE(c.to);
        std::string text = good;
        const std::size_t at = text.find(c.from);
        ASSERT_NE(at, std::string::npos) << c.from;
        text.replace(at, c.from.size(), c.to);
        file.write(text);
        StereoCalibration cal;
        ErrorText error;
        EXPECT_EQ(load_zed_conf(file.path.c_str(), 1280, 720, cal, error), c.status) << error.c_str();
        const std::string message = error.c_str();
        EXPECT_EQ(message.rfind(file.path + ": ", 0), 0u) << message;
        EXPECT_TRUE(contains(message, c.names)) << message;
        EXPECT_EQ(contains(message, " (line "), c.has_line) << message;
    }
    file.write(good);
    StereoCalibration cal;
    ErrorText error;
    EXPECT_EQ(load_zed_conf(file.path.c_str(), 800, 600, cal, error), CalibrationStatus::kBadValue);
    EXPECT_TRUE(contains(error.c_str(), "800x600")) << error.c_str();
}

TEST(LoadStereoCalibration, ChecksTheImageSizeOfTheCell) {
    std::mt19937_64 rng(6);
    const CvPair p = make_pair(rng, 5);
    TempFile file("sized.yaml");
    write_yaml(file.path, p, false, 1280);
    CameraConfig camera;
    camera.width = 672;
    camera.height = 376;
    camera.calibration_format = CalibrationFormat::kOpenCvYaml;
    std::snprintf(camera.calibration_path, sizeof camera.calibration_path, "%s", file.path.c_str());
    StereoCalibration cal;
    ErrorText error;
    EXPECT_EQ(load_stereo_calibration(camera, cal, error), CalibrationStatus::kBadValue);
    EXPECT_TRUE(contains(error.c_str(), "1280x720")) << error.c_str();
    camera.width = 1280;
    camera.height = 720;
    EXPECT_EQ(load_stereo_calibration(camera, cal, error), CalibrationStatus::kOk) << error.c_str();
    camera.calibration_format = CalibrationFormat::kNominal;
    ASSERT_EQ(load_stereo_calibration(camera, cal, error), CalibrationStatus::kOk);
    EXPECT_NEAR(make_rectification(cal).baseline, 0.12, 1e-15);
}

TEST(LoadStereoCalibration, TheBoardCellsNameTheirFiles) {
    CellConfig cell;
    ErrorText error;
    ASSERT_EQ(load_cell_config(testing::repo_file("board/sim/cell.toml").c_str(), cell, error), ConfigStatus::kOk)
        << error.c_str();
    EXPECT_EQ(cell.camera.calibration_format, CalibrationFormat::kZedConf);
    StereoCalibration cal;
    ASSERT_EQ(load_stereo_calibration(cell.camera, cal, error), CalibrationStatus::kOk) << error.c_str();
    EXPECT_NEAR(make_rectification(cal).baseline, 0.11987, 1e-6);
    // The real cell's template names a factory file that each site copies in (SITE:).
    ASSERT_EQ(load_cell_config(testing::repo_file("board/irb1600-zed2i/cell.toml").c_str(), cell, error),
              ConfigStatus::kOk)
        << error.c_str();
    EXPECT_EQ(cell.camera.source, CameraSourceKind::kV4l2);
    const CalibrationStatus status = load_stereo_calibration(cell.camera, cal, error);
    if (status != CalibrationStatus::kOk) {
        EXPECT_EQ(status, CalibrationStatus::kFileError);
        EXPECT_TRUE(contains(error.c_str(), "SN00000000.conf: cannot open calibration file")) << error.c_str();
    }
}

}  // namespace
}  // namespace parry
