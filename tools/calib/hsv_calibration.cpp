#include "calib/hsv_calibration.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "parry/cell_config_toml.hpp"
#include "parry/hand_eye_file.hpp"
#include "parry/hsv_color.hpp"

namespace parry::calib {

namespace {

constexpr double kCoreFraction = 0.6;  // of the ball's radius: pixels not mixed with the background
constexpr double kTouchMargin = 1.5;   // px beyond the ball's radius where its blob may reach (blur)
constexpr double kLeaveOut = 0.005;    // of the core pixels, at each bound: stray pixels of the disc
// Widenings of the band beyond those bounds, in robust sigmas of the core pixels (1.4826 MAD,
// at least kMinSigma): the ball's colour moves with light, distance and blur, the band with it.
constexpr double kMargins[] = {0.0, 1.0, 2.0, 3.0, 4.0, 6.0, 8.0};
constexpr double kMinSigma[3] = {0.5, 2.0, 2.0};  // H S V, OpenCV units
constexpr int kMaxMinPixels = 400;

// In-band test of every 8-bit colour, the cell loader's own HSV conversion and band test.
class BandTable {
public:
    explicit BandTable(const ColourBand& band) : in_(std::size_t{1} << 24) {
        double rgb[3], hsv[3];
        for (int r = 0; r < 256; ++r) {
            for (int g = 0; g < 256; ++g) {
                for (int b = 0; b < 256; ++b) {
                    rgb[0] = r;
                    rgb[1] = g;
                    rgb[2] = b;
                    rgb_to_opencv_hsv(rgb, hsv);
                    in_[(static_cast<std::size_t>(b) << 16) | (static_cast<std::size_t>(g) << 8) | r] =
                        hsv_in_band(hsv, band.lower, band.upper) ? 255 : 0;
                }
            }
        }
    }
    [[nodiscard]] cv::Mat mask(const cv::Mat& bgr) const {
        cv::Mat out(bgr.rows, bgr.cols, CV_8U);
        for (int y = 0; y < bgr.rows; ++y) {
            const cv::Vec3b* in = bgr.ptr<cv::Vec3b>(y);
            std::uint8_t* o = out.ptr<std::uint8_t>(y);
            for (int x = 0; x < bgr.cols; ++x) {
                o[x] = in_[(static_cast<std::size_t>(in[x][0]) << 16) | (static_cast<std::size_t>(in[x][1]) << 8) |
                           in[x][2]];
            }
        }
        return out;
    }

private:
    std::vector<std::uint8_t> in_;
};

// Per frame: the ball's largest blob in each eye (0: none) and the largest blob apart from it.
struct FrameBlobs {
    int ball[2] = {0, 0};
    int stray = 0;
};

FrameBlobs blobs_of(const cv::Mat& mask, const BallInFrame& ball) {
    FrameBlobs out;
    const int eye_width = mask.cols / 2;
    for (int eye = 0; eye < 2; ++eye) {
        const cv::Mat eye_mask = mask(cv::Rect(eye * eye_width, 0, eye_width, mask.rows));
        cv::Mat labels, stats, centroids;
        const int n = cv::connectedComponentsWithStats(eye_mask, labels, stats, centroids, 8, CV_32S);
        std::vector<bool> touches(static_cast<std::size_t>(n), false);
        if (ball.present) {
            // The disc swept over the exposure: within r of the segment between its two ends.
            const double r = ball.radius[eye] + kTouchMargin;
            const Eigen::Vector2d a = ball.swept[eye][0], d = ball.swept[eye][1] - a;
            const int x0 = std::max(0, static_cast<int>(std::min(a.x(), a.x() + d.x()) - r));
            const int x1 = std::min(eye_width - 1, static_cast<int>(std::max(a.x(), a.x() + d.x()) + r));
            const int y0 = std::max(0, static_cast<int>(std::min(a.y(), a.y() + d.y()) - r));
            const int y1 = std::min(mask.rows - 1, static_cast<int>(std::max(a.y(), a.y() + d.y()) + r));
            for (int y = y0; y <= y1; ++y) {
                for (int x = x0; x <= x1; ++x) {
                    const Eigen::Vector2d p(x, y);
                    const double t =
                        d.squaredNorm() > 0.0 ? std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
                    if ((p - a - t * d).norm() <= r) touches[static_cast<std::size_t>(labels.at<int>(y, x))] = true;
                }
            }
        }
        for (int label = 1; label < n; ++label) {
            const int area = stats.at<int>(label, cv::CC_STAT_AREA);
            if (touches[static_cast<std::size_t>(label)])
                out.ball[eye] = std::max(out.ball[eye], area);
            else
                out.stray = std::max(out.stray, area);
        }
    }
    return out;
}

BandScore score_of(const std::vector<FrameBlobs>& blobs, const std::vector<BallInFrame>& balls,
                   const std::vector<std::size_t>& indices, int min_pixels) {
    BandScore s;
    for (std::size_t i : indices) {
        if (!balls[i].known) continue;
        ++s.frames;
        if (blobs[i].stray >= min_pixels) ++s.false_frames;
        if (!balls[i].visible) continue;
        ++s.visible;
        if (std::min(blobs[i].ball[0], blobs[i].ball[1]) >= min_pixels) ++s.detected;
    }
    return s;
}

double robust_sigma(const std::vector<double>& v, double centre) {
    std::vector<double> d;
    for (double x : v) d.push_back(std::abs(x - centre));
    std::sort(d.begin(), d.end());
    return 1.4826 * d[d.size() / 2];
}

double quantile(std::vector<double> v, double q) {
    std::sort(v.begin(), v.end());
    const auto i = static_cast<std::size_t>(std::floor(q * static_cast<double>(v.size() - 1)));
    return v[i];
}

// The shortest hue arc (OpenCV's 0..180, a circle) holding all but `left_out` of the hues at
// each side, as lower/upper (lower > upper when it wraps through 0).
void hue_arc(std::vector<double> hues, double left_out, double& lower, double& upper) {
    std::sort(hues.begin(), hues.end());
    const std::size_t n = hues.size();
    const auto keep =
        std::max<std::size_t>(1, n - static_cast<std::size_t>(std::floor(2.0 * left_out * static_cast<double>(n))));
    double best = 1e9;
    for (std::size_t i = 0; i < n; ++i) {
        const std::size_t j = (i + keep - 1) % n;
        double length = hues[j] - hues[i];
        if (j < i) length += 180.0;
        if (length < best) {
            best = length;
            lower = hues[i];
            upper = hues[j];
        }
    }
}

}  // namespace

bool ball_from_truth(const std::string& csv, const CameraConfig& camera, const StereoCalibration& calibration,
                     double ball_radius, const std::vector<RecordedFrame>& frames, std::vector<BallInFrame>& out,
                     std::string& error) {
    std::ifstream in(csv);
    if (!in) {
        error = csv + ": cannot open";
        return false;
    }
    std::map<std::uint64_t, Eigen::Vector3d> truth;
    std::string line;
    std::getline(in, line);  // the header
    for (int number = 2; std::getline(in, line); ++number) {
        if (line.empty()) continue;
        std::replace(line.begin(), line.end(), ',', ' ');
        std::istringstream words(line);
        unsigned long long sequence = 0;
        double t = 0.0;
        std::string x, y, z;
        if (!(words >> sequence >> t >> x >> y >> z)) {
            error = csv + ":" + std::to_string(number) + ": expected sequence,capture_time,x_base,y_base,z_base";
            return false;
        }
        truth[sequence] = Eigen::Vector3d(std::strtod(x.c_str(), nullptr), std::strtod(y.c_str(), nullptr),
                                          std::strtod(z.c_str(), nullptr));
    }
    const Eigen::Isometry3d camera_base = camera.T_base_camera().inverse();
    out.assign(frames.size(), BallInFrame{});
    int matched = 0;
    for (std::size_t i = 0; i < frames.size(); ++i) {
        const auto it = truth.find(frames[i].sequence);
        if (it == truth.end() || !it->second.allFinite()) continue;
        ++matched;
        BallInFrame& b = out[i];
        const Eigen::Vector3d left = camera_base * it->second;
        // The frames before and after must have the ball too: the launch or the arrival inside
        // an exposure leaves only part of it in the image.
        const auto has_ball = [&](std::uint64_t sequence) {
            const auto other = truth.find(sequence);
            return other != truth.end() && other->second.allFinite();
        };
        b.visible = ball_in_view(calibration, camera, ball_radius, left) && has_ball(frames[i].sequence - 1) &&
                    has_ball(frames[i].sequence + 1);
        // The velocity from the neighbouring frames' truth (the frame period apart), for the blur.
        Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
        const auto next = truth.find(frames[i].sequence + 1), previous = truth.find(frames[i].sequence - 1);
        const double period = i + 1 < frames.size() ? frames[i + 1].capture_time - frames[i].capture_time
                              : i > 0               ? frames[i].capture_time - frames[i - 1].capture_time
                                                    : 0.0;
        if (period > 0.0 && has_ball(frames[i].sequence + 1))
            velocity = (next->second - it->second) / period;
        else if (period > 0.0 && has_ball(frames[i].sequence - 1))
            velocity = (it->second - previous->second) / period;
        for (int eye = 0; eye < 2; ++eye) {
            const auto in_eye = [&](const Eigen::Vector3d& base) {
                const Eigen::Vector3d l = camera_base * base;
                return eye == 0 ? l : Eigen::Vector3d(calibration.R * l + calibration.T);
            };
            const Eigen::Vector3d c = in_eye(it->second);
            if (!(c.z() > ball_radius)) continue;
            const CameraIntrinsics& intrinsics = eye == 0 ? calibration.left : calibration.right;
            b.present = true;
            b.centre[eye] = project_point(intrinsics, c);
            b.radius[eye] = intrinsics.K(0, 0) * ball_radius / c.z();
            for (int end = 0; end < 2; ++end) {
                const Eigen::Vector3d e = in_eye(it->second + (end == 0 ? -0.5 : 0.5) * frames[i].exposure * velocity);
                b.swept[eye][end] = e.z() > ball_radius ? project_point(intrinsics, e) : b.centre[eye];
            }
        }
    }
    if (matched == 0) {
        error = csv + ": no line matches a frame of the recording by sequence number";
        return false;
    }
    return true;
}

bool ball_from_roi(const std::string& roi, int eye_width, int eye_height, const std::vector<RecordedFrame>& frames,
                   std::vector<BallInFrame>& out, std::string& error) {
    std::ifstream in(roi);
    if (!in) {
        error = roi + ": cannot open";
        return false;
    }
    std::map<std::uint64_t, std::size_t> index;
    for (std::size_t i = 0; i < frames.size(); ++i) index[frames[i].sequence] = i;
    BallInFrame unknown;
    unknown.known = false;
    out.assign(frames.size(), unknown);
    std::vector<bool> listed(frames.size(), false);
    std::string line;
    int marked = 0;
    for (int number = 1; std::getline(in, line); ++number) {
        const std::string where = roi + ":" + std::to_string(number) + ": ";
        if (line.empty() || line[0] == '#') continue;
        std::replace(line.begin(), line.end(), ',', ' ');
        std::istringstream words(line);
        unsigned long long sequence = 0;
        double box[8];
        int values = 0;
        if (!(words >> sequence)) {
            error = where + "expected SEQUENCE or SEQUENCE,X,Y,W,H,X,Y,W,H (px, the left eye's box then the right's)";
            return false;
        }
        while (values < 8 && words >> box[values]) ++values;
        words.clear();  // what stopped the numbers, if anything, is read as the rest
        std::string rest;
        const bool trailing = static_cast<bool>(words >> rest);
        if ((values != 0 && values != 8) || trailing) {
            error = where + "expected SEQUENCE or SEQUENCE,X,Y,W,H,X,Y,W,H (px, the left eye's box then the right's)";
            return false;
        }
        const auto it = index.find(sequence);
        if (it == index.end()) {
            error = where + "frame " + std::to_string(sequence) + " is not in the recording";
            return false;
        }
        if (listed[it->second]) {
            error = where + "frame " + std::to_string(sequence) + " is listed twice";
            return false;
        }
        listed[it->second] = true;
        ++marked;
        BallInFrame& b = out[it->second];
        b.known = true;
        if (values == 0) continue;  // no ball in this frame
        for (int eye = 0; eye < 2; ++eye) {
            const double x = box[4 * eye], y = box[4 * eye + 1], w = box[4 * eye + 2], h = box[4 * eye + 3];
            if (!(w >= 1.0 && h >= 1.0 && x >= 0.0 && y >= 0.0 && x + w <= eye_width && y + h <= eye_height)) {
                error = where + (eye == 0 ? "the left" : "the right") + " eye's box " + std::to_string(x) + "," +
                        std::to_string(y) + " " + std::to_string(w) + "x" + std::to_string(h) + " is not inside its " +
                        std::to_string(eye_width) + "x" + std::to_string(eye_height) + " image";
                return false;
            }
            // Pixel k's centre is at k: the box's pixels run from x to x + w - 1.
            const Eigen::Vector2d centre(x + 0.5 * (w - 1.0), y + 0.5 * (h - 1.0));
            const double blur = 0.5 * (std::max(w, h) - std::min(w, h));
            const Eigen::Vector2d along = w >= h ? Eigen::Vector2d(blur, 0.0) : Eigen::Vector2d(0.0, blur);
            b.centre[eye] = centre;
            b.radius[eye] = 0.5 * std::min(w, h);
            b.swept[eye][0] = centre - along;
            b.swept[eye][1] = centre + along;
        }
        b.present = true;
        b.visible = true;
    }
    if (marked == 0) {
        error = roi + ": marks no frame";
        return false;
    }
    return true;
}

cv::Mat band_mask(const cv::Mat& bgr, const ColourBand& band) { return BandTable(band).mask(bgr); }

BandScore score_band(const std::vector<RecordedFrame>& frames, const std::vector<BallInFrame>& balls,
                     const ColourBand& band) {
    const BandTable table(band);
    std::vector<FrameBlobs> blobs;
    std::vector<std::size_t> all;
    for (std::size_t i = 0; i < frames.size(); ++i) {
        blobs.push_back(blobs_of(table.mask(frames[i].bgr), balls[i]));
        all.push_back(i);
    }
    return score_of(blobs, balls, all, band.min_pixels);
}

bool propose_band(const std::vector<RecordedFrame>& frames, const std::vector<BallInFrame>& balls, Proposal& out,
                  std::string& error) {
    std::vector<std::size_t> fit, check;
    for (std::size_t i = 0; i < frames.size(); ++i) (frames[i].sequence % 2 == 0 ? fit : check).push_back(i);
    std::vector<double> h, s, v;
    for (std::size_t i : fit) {
        if (!balls[i].visible) continue;
        const int eye_width = frames[i].bgr.cols / 2;
        for (int eye = 0; eye < 2; ++eye) {
            const Eigen::Vector2d c = balls[i].centre[eye];
            const double r = std::max(0.5, kCoreFraction * balls[i].radius[eye]);
            for (int y = static_cast<int>(std::ceil(c.y() - r)); y <= static_cast<int>(std::floor(c.y() + r)); ++y) {
                for (int x = static_cast<int>(std::ceil(c.x() - r)); x <= static_cast<int>(std::floor(c.x() + r));
                     ++x) {
                    if (x < 0 || y < 0 || x >= eye_width || y >= frames[i].bgr.rows) continue;
                    if ((Eigen::Vector2d(x, y) - c).norm() > r) continue;
                    const cv::Vec3b p = frames[i].bgr.at<cv::Vec3b>(y, eye * eye_width + x);
                    const double rgb[3] = {static_cast<double>(p[2]), static_cast<double>(p[1]),
                                           static_cast<double>(p[0])};
                    double hsv[3];
                    rgb_to_opencv_hsv(rgb, hsv);
                    h.push_back(hsv[0]);
                    s.push_back(hsv[1]);
                    v.push_back(hsv[2]);
                }
            }
        }
    }
    if (h.empty()) {
        error = "no frame of even sequence number shows the whole ball in both eyes: nothing to fit the band to";
        return false;
    }
    // The core's bounds: the shortest hue arc and the low saturation and value quantiles.
    double hue_lower = 0.0, hue_upper = 0.0;
    hue_arc(h, kLeaveOut, hue_lower, hue_upper);
    const double hue_centre = std::fmod(hue_lower + 0.5 * std::fmod(hue_upper - hue_lower + 180.0, 180.0), 180.0);
    std::vector<double> hue_offsets;  // from the arc's centre, -90..90
    for (double x : h) hue_offsets.push_back(std::remainder(x - hue_centre, 180.0));
    const double sigma[3] = {std::max(kMinSigma[0], robust_sigma(hue_offsets, 0.0)),
                             std::max(kMinSigma[1], robust_sigma(s, quantile(s, 0.5))),
                             std::max(kMinSigma[2], robust_sigma(v, quantile(v, 0.5)))};
    const double s_lower = quantile(s, kLeaveOut), v_lower = quantile(v, kLeaveOut);
    // Each candidate band: the smallest min_pixels that detects the most fitting frames with at
    // most kMaxFalseRate of them holding a false blob (a far ball is a few pixels: every pixel
    // more loses the farthest throws first).
    // Of the bands, those detecting most; of them the middle one by margin (room both ways:
    // for the ball's colour on unseen frames, and for clutter near it).
    struct Candidate {
        ColourBand band;
        double margin;
        BandScore fitted;
    };
    std::vector<Candidate> best;
    for (double margin : kMargins) {
        ColourBand band;
        const double hue_width = std::fmod(hue_upper - hue_lower + 180.0, 180.0) + 2.0 * margin * sigma[0];
        if (hue_width >= 180.0) break;
        band.lower[0] = std::fmod(hue_lower - margin * sigma[0] + 180.0, 180.0);
        band.upper[0] = std::fmod(hue_upper + margin * sigma[0], 180.0);
        band.lower[1] = std::max(0.0, s_lower - margin * sigma[1]);
        band.lower[2] = std::max(0.0, v_lower - margin * sigma[2]);
        const BandTable table(band);
        std::vector<FrameBlobs> blobs(frames.size());
        for (std::size_t i : fit) blobs[i] = blobs_of(table.mask(frames[i].bgr), balls[i]);
        int best_detected = -1, low = 0;
        for (int m = 1; m <= kMaxMinPixels; ++m) {
            const BandScore sc = score_of(blobs, balls, fit, m);
            if (sc.false_rate() > kMaxFalseRate) continue;
            if (sc.detected > best_detected) {
                best_detected = sc.detected;
                low = m;
            }
        }
        if (best_detected < 0) continue;
        band.min_pixels = low;
        const BandScore fitted = score_of(blobs, balls, fit, band.min_pixels);
        if (!best.empty() && fitted.detected < best.front().fitted.detected) continue;
        if (!best.empty() && fitted.detected > best.front().fitted.detected) best.clear();
        best.push_back({band, margin, fitted});
    }
    const bool have = !best.empty();
    if (have) {
        const Candidate& chosen = best[(best.size() - 1) / 2];
        out.band = chosen.band;
        out.margin = chosen.margin;
        out.fitted = chosen.fitted;
    }
    if (!have) {
        error = "every candidate band leaves a false blob in more than 0.1 % of the frames at any min_pixels up to " +
                std::to_string(kMaxMinPixels) + ": the scene holds the ball's colour";
        return false;
    }
    out.core_pixels = static_cast<int>(h.size());
    const BandTable table(out.band);
    std::vector<FrameBlobs> blobs(frames.size());
    for (std::size_t i : check) blobs[i] = blobs_of(table.mask(frames[i].bgr), balls[i]);
    out.expected = score_of(blobs, balls, check, out.band.min_pixels);
    return true;
}

}  // namespace parry::calib
