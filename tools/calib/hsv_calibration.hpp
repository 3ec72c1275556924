#pragma once
// The ball's colour band from recorded frames of the user's own ball: where the ball is in each
// frame (from a truth CSV of its base-frame centre, projected with the cell's calibration and
// mount; or from the boxes the user marked around it, an ROI file), the HSV of its core pixels (within 0.6 of its
// radius), candidate bands around them (their hue arc and low saturation and value, less 0.5 % strays, widened by 0-8
// robust sigmas), and per band the blobs it makes (8-connected in-band pixels per eye) and the min_pixels that keeps
// false blobs out.
//
// A frame's ball is *detected* when, in both eyes, an in-band blob of at least min_pixels
// touches the ball's disc; a frame holds a *false blob* when, in either eye, an in-band blob of
// at least min_pixels lies apart from the ball. (parryd's detector checks shape and stereo
// agreement on top; the band alone is judged here.) The band is fitted on the frames of even
// sequence number and judged on the others: the rates it prints are those of frames it did not see.
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "calib/recording_reader.hpp"
#include "parry/cell_config.hpp"
#include "parry/stereo_calibration.hpp"

namespace parry::calib {

struct BallInFrame {
    bool known = true;              // where the ball is (or that it is absent) is known; an
                                    // unmarked frame of an ROI file is neither fitted nor judged
    bool present = false;           // the truth has the ball at this frame
    bool visible = false;           // the whole ball inside both eyes and the depth band, and the truth
                                    // has it in the frames before and after (not launched or arriving
                                    // within the exposure)
    Eigen::Vector2d centre[2];      // px in each eye's own image, at the capture time
    Eigen::Vector2d swept[2][2];    // px, the centre at the exposure's start and end (motion blur)
    double radius[2] = {0.0, 0.0};  // px
};

// `csv`: lines sequence,capture_time,x_base,y_base,z_base (m; nan: no ball), a header line first,
// as `parry-sim camera --truth` writes. One entry per frame, matched by sequence number; a frame
// the CSV lacks has no ball. False with `error` naming the file and line.
[[nodiscard]] bool ball_from_truth(const std::string& csv, const CameraConfig& camera,
                                   const StereoCalibration& calibration, double ball_radius,
                                   const std::vector<RecordedFrame>& frames, std::vector<BallInFrame>& out,
                                   std::string& error);

// `roi`: the ball as the user marked it in frames of the recording, one line per marked frame:
//   SEQUENCE,X,Y,W,H,X,Y,W,H   the ball's box in the left eye, then in the right eye (px, each
//                              eye's own image: X,Y its top-left pixel, W,H its size), drawn
//                              tight around the ball's image, blur included
//   SEQUENCE                   no ball anywhere in this frame
// Lines starting with # are comments. Frames the file does not list are left out (neither fitted
// nor judged): mark the frames you are sure of, with the ball wholly inside both eyes. The box's
// centre is the ball's, its shorter side the diameter, its longer side the blur. False with
// `error` naming the file and line (a malformed line, a box outside the eye, a sequence number
// the recording lacks, a frame listed twice).
[[nodiscard]] bool ball_from_roi(const std::string& roi, int eye_width, int eye_height,
                                 const std::vector<RecordedFrame>& frames, std::vector<BallInFrame>& out,
                                 std::string& error);

struct ColourBand {
    double lower[3] = {0.0, 0.0, 0.0};  // H S V, OpenCV scales; H lower > upper wraps
    double upper[3] = {180.0, 255.0, 255.0};
    int min_pixels = 1;
};

struct BandScore {
    int visible = 0, detected = 0;     // frames with the ball in view, and those detected
    int frames = 0, false_frames = 0;  // frames judged, and those holding a false blob
    [[nodiscard]] double detection_rate() const { return visible > 0 ? static_cast<double>(detected) / visible : 0.0; }
    [[nodiscard]] double false_rate() const { return frames > 0 ? static_cast<double>(false_frames) / frames : 0.0; }
};

inline constexpr double kMaxFalseRate = 0.001;  // frames with a false blob the proposal may keep

struct Proposal {
    ColourBand band;
    double margin = 0.0;  // robust sigmas of the core pixels the band reaches beyond them
    int core_pixels = 0;  // ball pixels the band was fitted to
    BandScore fitted;     // on the fitting frames
    BandScore expected;   // on the other frames
};

// False with `error` when the fitting frames show no ball to fit to.
[[nodiscard]] bool propose_band(const std::vector<RecordedFrame>& frames, const std::vector<BallInFrame>& balls,
                                Proposal& out, std::string& error);

// The band's score on every frame.
[[nodiscard]] BandScore score_band(const std::vector<RecordedFrame>& frames, const std::vector<BallInFrame>& balls,
                                   const ColourBand& band);

// The band's mask of a frame (255 in band, both eyes side by side), for the user to look at.
[[nodiscard]] cv::Mat band_mask(const cv::Mat& bgr, const ColourBand& band);

}  // namespace parry::calib
