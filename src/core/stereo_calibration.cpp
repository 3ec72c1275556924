// The stereo calibration of include/parry/stereo_calibration.hpp: its sparse geometry, and the
// loaders of OpenCV YAML and ZED .conf, read line by line into fixed buffers.
#include "parry/stereo_calibration.hpp"

#include <Eigen/Geometry>
#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace parry {

const char* calibration_status_name(CalibrationStatus s) {
    switch (s) {
        case CalibrationStatus::kOk: return "ok";
        case CalibrationStatus::kFileError: return "file-error";
        case CalibrationStatus::kSyntaxError: return "syntax-error";
        case CalibrationStatus::kMissingKey: return "missing-key";
        case CalibrationStatus::kBadValue: return "bad-value";
    }
    return "?";
}

Eigen::Vector2d distort_normalized(const CameraIntrinsics& c, const Eigen::Vector2d& p) {
    const double* d = c.distortion;
    const double x = p.x(), y = p.y();
    const double r2 = x * x + y * y;
    const double radial = (1.0 + ((d[4] * r2 + d[1]) * r2 + d[0]) * r2) / (1.0 + ((d[7] * r2 + d[6]) * r2 + d[5]) * r2);
    return {x * radial + 2.0 * d[2] * x * y + d[3] * (r2 + 2.0 * x * x),
            y * radial + d[2] * (r2 + 2.0 * y * y) + 2.0 * d[3] * x * y};
}

Eigen::Vector2d project_point(const CameraIntrinsics& c, const Eigen::Vector3d& X) {
    const Eigen::Vector2d d = distort_normalized(c, Eigen::Vector2d(X.x() / X.z(), X.y() / X.z()));
    return {c.K(0, 0) * d.x() + c.K(0, 1) * d.y() + c.K(0, 2), c.K(1, 1) * d.y() + c.K(1, 2)};
}

bool ball_in_view(const StereoCalibration& calibration, const CameraConfig& camera, double ball_radius,
                  const Eigen::Vector3d& X_left) {
    if (!(X_left.z() >= camera.depth_min && X_left.z() <= camera.depth_max)) return false;
    for (int eye = 0; eye < 2; ++eye) {
        const Eigen::Vector3d c = eye == 0 ? X_left : Eigen::Vector3d(calibration.R * X_left + calibration.T);
        if (!(c.z() > ball_radius)) return false;
        const CameraIntrinsics& intrinsics = eye == 0 ? calibration.left : calibration.right;
        const double r = intrinsics.K(0, 0) * ball_radius / c.z();
        auto inside = [&](const Eigen::Vector2d& px) {
            return std::isfinite(px.x()) && std::isfinite(px.y()) && px.x() >= r && px.y() >= r &&
                   px.x() <= camera.width - 1 - r && px.y() <= camera.height - 1 - r;
        };
        const Eigen::Vector3d pinhole = intrinsics.K * (c / c.z());
        if (!inside(project_point(intrinsics, c)) || !inside(pinhole.head<2>())) return false;
    }
    return true;
}

Eigen::Vector2d undistort_pixel(const CameraIntrinsics& c, const Eigen::Vector2d& uv) {
    const double* d = c.distortion;
    const double yd = (uv.y() - c.K(1, 2)) / c.K(1, 1);
    const double xd = (uv.x() - c.K(0, 2) - c.K(0, 1) * yd) / c.K(0, 0);
    double x = xd, y = yd;
    for (int i = 0; i < 50; ++i) {
        const double r2 = x * x + y * y;
        const double inverse_radial =
            (1.0 + ((d[7] * r2 + d[6]) * r2 + d[5]) * r2) / (1.0 + ((d[4] * r2 + d[1]) * r2 + d[0]) * r2);
        const double dx = 2.0 * d[2] * x * y + d[3] * (r2 + 2.0 * x * x);
        const double dy = d[2] * (r2 + 2.0 * y * y) + 2.0 * d[3] * x * y;
        const double nx = (xd - dx) * inverse_radial;
        const double ny = (yd - dy) * inverse_radial;
        const bool settled = std::fabs(nx - x) + std::fabs(ny - y) < 1e-12;
        x = nx;
        y = ny;
        if (settled) break;
    }
    return {x, y};
}

Eigen::Matrix3d rotation_from_vector(const Eigen::Vector3d& v) {
    const double angle = v.norm();
    if (angle < 1e-300) return Eigen::Matrix3d::Identity();
    return Eigen::AngleAxisd(angle, v / angle).toRotationMatrix();
}

Rectification make_rectification(const StereoCalibration& cal) {
    Rectification r;
    if (cal.has_rectification) {
        r.R1 = cal.R1;
        r.R2 = cal.R2;
        r.f = cal.P1(0, 0);
        r.cx_left = cal.P1(0, 2);
        r.cx_right = cal.P2(0, 2);
        r.cy = cal.P1(1, 2);
        r.baseline = -cal.P2(0, 3) / cal.P2(0, 0);
        return r;
    }
    const Eigen::AngleAxisd whole(cal.R);
    const Eigen::Matrix3d half_back = rotation_from_vector(-0.5 * whole.angle() * whole.axis());
    const Eigen::Vector3d t = half_back * cal.T;
    const int axis = std::fabs(t.x()) > std::fabs(t.y()) ? 0 : 1;
    Eigen::Vector3d target = Eigen::Vector3d::Zero();
    target[axis] = t[axis] > 0.0 ? 1.0 : -1.0;
    Eigen::Vector3d w = t.cross(target);
    const double nw = w.norm();
    if (nw > 0.0) w *= std::acos(std::fabs(t[axis]) / t.norm()) / nw;
    const Eigen::Matrix3d turn = rotation_from_vector(w);
    r.R1 = turn * half_back.transpose();
    r.R2 = turn * half_back;
    r.f = cal.left.K(1, 1) < cal.right.K(1, 1) ? cal.left.K(1, 1) : cal.right.K(1, 1);
    r.cx_left = cal.left.K(0, 2);
    r.cx_right = cal.right.K(0, 2);
    r.cy = 0.5 * (cal.left.K(1, 2) + cal.right.K(1, 2));
    r.baseline = t.norm();
    return r;
}

Eigen::Vector2d rectify_pixel(const CameraIntrinsics& eye, const Eigen::Matrix3d& R_rect, double f, double cx,
                              double cy, const Eigen::Vector2d& uv) {
    const Eigen::Vector2d n = undistort_pixel(eye, uv);
    const Eigen::Vector3d ray = R_rect * Eigen::Vector3d(n.x(), n.y(), 1.0);
    return {f * ray.x() / ray.z() + cx, f * ray.y() / ray.z() + cy};
}

Eigen::Vector3d triangulate_rectified(const Rectification& r, const Eigen::Vector2d& left,
                                      const Eigen::Vector2d& right) {
    const double disparity = (left.x() - r.cx_left) - (right.x() - r.cx_right);
    const double z = r.f * r.baseline / disparity;
    const double v = 0.5 * (left.y() + right.y());
    const Eigen::Vector3d rectified((left.x() - r.cx_left) * z / r.f, (v - r.cy) * z / r.f, z);
    return r.R1.transpose() * rectified;
}

StereoCalibration nominal_stereo_calibration(int width, int height) {
    StereoCalibration cal;
    cal.width = width;
    cal.height = height;
    const double f = 530.0 * width / 1280.0;
    for (CameraIntrinsics* eye : {&cal.left, &cal.right}) {
        eye->K << f, 0.0, 0.5 * (width - 1), 0.0, f, 0.5 * (height - 1), 0.0, 0.0, 1.0;
    }
    cal.T = Eigen::Vector3d(-0.12, 0.0, 0.0);
    return cal;
}

namespace calibration_detail {

inline constexpr int kLineCapacity = 1024;
inline constexpr int kMaxImageSide = 65536;   // px, image_width / image_height
inline constexpr double kMaxBaseline = 1.0;   // m
inline constexpr double kMinBaseline = 0.01;  // m

[[nodiscard]] inline const char* skip_space(const char* p) {
    while (*p == ' ' || *p == '\t' || *p == '\r' || *p == '\n') ++p;
    return p;
}

// Reads lines, counts them, refuses over-long ones.
class LineReader {
public:
    LineReader(const char* path, ErrorText& error) : path_(path), error_(error) {}
    ~LineReader() {
        if (file_ != nullptr) std::fclose(file_);
    }
    LineReader(const LineReader&) = delete;
    LineReader& operator=(const LineReader&) = delete;

    [[nodiscard]] CalibrationStatus open() {
        file_ = std::fopen(path_, "rb");
        if (file_ == nullptr) {
            error_.set("%s: cannot open calibration file: %s", path_, std::strerror(errno));
            return CalibrationStatus::kFileError;
        }
        return CalibrationStatus::kOk;
    }
    // False at end of file or on error (status() tells).
    bool next(const char*& line) {
        if (std::fgets(buffer_, sizeof buffer_, file_) == nullptr) {
            if (std::ferror(file_) != 0) {
                status_ = CalibrationStatus::kFileError;
                error_.set("%s: cannot read calibration file: %s", path_, std::strerror(errno));
            }
            return false;
        }
        ++line_;
        const std::size_t n = std::strlen(buffer_);
        if (n + 1 == sizeof buffer_ && buffer_[n - 1] != '\n') {
            status_ = CalibrationStatus::kFileError;
            error_.set("%s: line too long: more than %d characters (line %d)", path_, kLineCapacity - 2, line_);
            return false;
        }
        line = buffer_;
        return true;
    }
    [[nodiscard]] int line_number() const { return line_; }
    [[nodiscard]] CalibrationStatus status() const { return status_; }

private:
    const char* path_;
    ErrorText& error_;
    std::FILE* file_ = nullptr;
    char buffer_[kLineCapacity] = {};
    int line_ = 0;
    CalibrationStatus status_ = CalibrationStatus::kOk;
};

// One top-level entry of an OpenCV YAML file: a matrix or a scalar (a 1x1 "matrix").
struct YamlEntry {
    char name[32] = {};
    int line = 0;
    int rows = 0;
    int cols = 0;
    int count = 0;  // numbers read from data
    double values[16] = {};
    bool is_matrix = false;
    bool single_precision = false;  // dt: f, the values are floats
};

// What both file parsers share: the file's name and the one way they report a problem in it.
class CalibrationFile {
public:
    CalibrationFile(const char* path, ErrorText& error) : path_(path), error_(error) {}

    [[gnu::format(printf, 4, 5)]] CalibrationStatus fail(CalibrationStatus status, int line, const char* format, ...) {
        va_list args;
        va_start(args, format);
        error_.set_at(path_, static_cast<unsigned>(line), format, args);
        va_end(args);
        return status;
    }

protected:
    const char* path_;
    ErrorText& error_;
};

class OpenCvYaml : public CalibrationFile {
public:
    static constexpr int kMaxEntries = 32;

    using CalibrationFile::CalibrationFile;

    [[nodiscard]] CalibrationStatus parse() {
        LineReader reader(path_, error_);
        if (const CalibrationStatus s = reader.open(); s != CalibrationStatus::kOk) return s;
        const char* line = nullptr;
        bool first = true;
        YamlEntry* matrix = nullptr;  // the matrix whose fields are being read
        bool in_data = false;
        while (reader.next(line)) {
            const int n = reader.line_number();
            const char* p = skip_space(line);
            if (first) {
                first = false;
                if (std::strncmp(p, "%YAML", 5) != 0) {
                    return fail(CalibrationStatus::kSyntaxError, n,
                                "not an OpenCV YAML file: the first line must be %%YAML:1.0");
                }
                continue;
            }
            if (in_data) {
                if (const CalibrationStatus s = numbers(*matrix, p, n, in_data); s != CalibrationStatus::kOk) return s;
                continue;
            }
            if (*p == '\0' || *p == '#' || std::strncmp(p, "---", 3) == 0) continue;
            const bool indented = p != line;
            const char* colon = std::strchr(p, ':');
            if (colon == nullptr) return fail(CalibrationStatus::kSyntaxError, n, "expected `key: value`");
            const int key_length = static_cast<int>(colon - p);
            const char* value = skip_space(colon + 1);
            if (indented && matrix != nullptr) {
                if (const CalibrationStatus s = matrix_field(*matrix, p, key_length, value, n, in_data);
                    s != CalibrationStatus::kOk) {
                    return s;
                }
                continue;
            }
            if (indented) return fail(CalibrationStatus::kSyntaxError, n, "indented line outside a matrix");
            if (matrix != nullptr) {
                if (const CalibrationStatus s = finish(*matrix); s != CalibrationStatus::kOk) return s;
            }
            matrix = nullptr;
            if (count_ == kMaxEntries) {
                return fail(CalibrationStatus::kSyntaxError, n, "more than %d top-level keys", kMaxEntries);
            }
            YamlEntry& e = entries_[count_++];
            e = YamlEntry{};
            e.line = n;
            std::snprintf(e.name, sizeof e.name, "%.*s", key_length, p);
            if (std::strncmp(value, "!!opencv-matrix", 15) == 0) {
                e.is_matrix = true;
                matrix = &e;
            } else if (!scalar(value, e.values[0])) {
                --count_;  // a string or other value: not ours, skip
            } else {
                e.rows = e.cols = e.count = 1;
            }
        }
        if (reader.status() != CalibrationStatus::kOk) return reader.status();
        if (first) return fail(CalibrationStatus::kSyntaxError, 0, "empty file: expected %%YAML:1.0");
        if (in_data)
            return fail(CalibrationStatus::kSyntaxError, matrix->line, "%s: data: [ is never closed", matrix->name);
        if (matrix != nullptr) return finish(*matrix);
        return CalibrationStatus::kOk;
    }

    [[nodiscard]] const YamlEntry* find(const char* name) const {
        for (int i = 0; i < count_; ++i) {
            if (std::strcmp(entries_[i].name, name) == 0) return &entries_[i];
        }
        return nullptr;
    }

    // A required (or optional) matrix of one of the accepted shapes; copies it row-major.
    [[nodiscard]] CalibrationStatus matrix(const char* name, bool required, int rows, int cols, double* out,
                                           bool& found, bool vector_any_length = false) {
        const YamlEntry* e = find(name);
        found = e != nullptr;
        if (e == nullptr) {
            if (!required) return CalibrationStatus::kOk;
            return fail(CalibrationStatus::kMissingKey, 0,
                        "missing key %s (a stereoCalibrate file has K1, D1, K2, D2, R and T)", name);
        }
        const bool vector_shape = e->rows == 1 || e->cols == 1;
        if (vector_any_length) {
            const int n = e->rows * e->cols;
            if (!vector_shape || (n != 4 && n != 5 && n != 8)) {
                return fail(CalibrationStatus::kBadValue, e->line,
                            "%s is %dx%d: must be a 1xN or Nx1 distortion vector with N = 4, 5 or 8", name, e->rows,
                            e->cols);
            }
            for (int i = 0; i < n; ++i) out[i] = e->values[i];
            return CalibrationStatus::kOk;
        }
        const bool ok =
            (e->rows == rows && e->cols == cols) || (cols == 1 && vector_shape && e->rows * e->cols == rows);
        if (!ok) {
            return fail(CalibrationStatus::kBadValue, e->line, "%s is %dx%d: must be %dx%d", name, e->rows, e->cols,
                        rows, cols);
        }
        for (int i = 0; i < rows * cols; ++i) out[i] = e->values[i];
        return CalibrationStatus::kOk;
    }

private:
    [[nodiscard]] static bool scalar(const char* text, double& out) {
        char* end = nullptr;
        errno = 0;
        out = std::strtod(text, &end);
        return end != text && errno == 0 && std::isfinite(out) && *skip_space(end) == '\0';
    }

    CalibrationStatus matrix_field(YamlEntry& m, const char* key, int key_length, const char* value, int line,
                                   bool& in_data) {
        auto is = [&](const char* name) {
            return static_cast<int>(std::strlen(name)) == key_length && std::strncmp(key, name, key_length) == 0;
        };
        if (is("rows") || is("cols")) {
            double v = 0.0;
            if (!scalar(value, v) || v != std::floor(v) || v < 1.0 || v > 16.0) {
                return fail(CalibrationStatus::kBadValue, line, "%s.%.*s must be an integer 1..16", m.name, key_length,
                            key);
            }
            (is("rows") ? m.rows : m.cols) = static_cast<int>(v);
            return CalibrationStatus::kOk;
        }
        if (is("dt")) {
            if ((value[0] != 'd' && value[0] != 'f') || *skip_space(value + 1) != '\0') {
                return fail(CalibrationStatus::kBadValue, line, "%s.dt must be d or f (floating point)", m.name);
            }
            m.single_precision = value[0] == 'f';
            return CalibrationStatus::kOk;
        }
        if (is("data")) {
            if (*value != '[') return fail(CalibrationStatus::kSyntaxError, line, "%s.data must start with [", m.name);
            in_data = true;
            return numbers(m, value + 1, line, in_data);
        }
        return fail(CalibrationStatus::kSyntaxError, line, "%s: unknown matrix field %.*s (rows, cols, dt, data)",
                    m.name, key_length, key);
    }

    // Comma-separated numbers up to the closing ']'.
    CalibrationStatus numbers(YamlEntry& m, const char* p, int line, bool& in_data) {
        for (;;) {
            p = skip_space(p);
            if (*p == '\0') return CalibrationStatus::kOk;  // continues on the next line
            if (*p == ']') {
                in_data = false;
                return CalibrationStatus::kOk;
            }
            if (*p == ',') {
                ++p;
                continue;
            }
            char* end = nullptr;
            errno = 0;
            const double v = std::strtod(p, &end);
            if (end == p || errno != 0 || !std::isfinite(v)) {
                int shown = 0;
                while (p[shown] != '\0' && p[shown] != ',' && p[shown] != ']' && p[shown] != '\n' && shown < 24)
                    ++shown;
                return fail(CalibrationStatus::kBadValue, line, "%s.data: \"%.*s\" is not a number", m.name, shown, p);
            }
            if (m.count == 16)
                return fail(CalibrationStatus::kBadValue, line, "%s.data has more than 16 numbers", m.name);
            m.values[m.count++] = v;
            p = end;
        }
    }

    CalibrationStatus finish(YamlEntry& m) {
        if (m.single_precision) {  // the text has 9 digits; the matrix holds the floats they name
            for (int i = 0; i < m.count; ++i) m.values[i] = static_cast<double>(static_cast<float>(m.values[i]));
        }
        if (m.rows == 0 || m.cols == 0)
            return fail(CalibrationStatus::kBadValue, m.line, "%s has no rows/cols", m.name);
        if (m.rows * m.cols > 16) {
            return fail(CalibrationStatus::kBadValue, m.line,
                        "%s is %dx%d: no calibration matrix has more than 16 entries", m.name, m.rows, m.cols);
        }
        if (m.count != m.rows * m.cols) {
            return fail(CalibrationStatus::kBadValue, m.line, "%s.data has %d numbers: rows x cols = %d", m.name,
                        m.count, m.rows * m.cols);
        }
        return CalibrationStatus::kOk;
    }

    YamlEntry entries_[kMaxEntries];
    int count_ = 0;
};

[[nodiscard]] inline Eigen::Matrix3d matrix3(const double* v) {
    Eigen::Matrix3d m;
    m << v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8];
    return m;
}

// Checks shared by both formats: positive focal lengths, a rotation, a plausible baseline.
[[nodiscard]] inline CalibrationStatus check_calibration(const char* path, const StereoCalibration& cal,
                                                         ErrorText& error) {
    for (const CameraIntrinsics* eye : {&cal.left, &cal.right}) {
        if (!(eye->K(0, 0) > 0.0 && eye->K(1, 1) > 0.0)) {
            error.set("%s: the %s camera matrix has a focal length <= 0 (fx %g, fy %g)", path,
                      eye == &cal.left ? "left" : "right", eye->K(0, 0), eye->K(1, 1));
            return CalibrationStatus::kBadValue;
        }
    }
    const double orthogonality = (cal.R * cal.R.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    if (orthogonality > 1e-6 || cal.R.determinant() < 0.0) {
        error.set("%s: R is not a rotation (|R R^T - I| = %g, det %g)", path, orthogonality, cal.R.determinant());
        return CalibrationStatus::kBadValue;
    }
    const double baseline = cal.T.norm();
    if (baseline > kMaxBaseline || baseline < kMinBaseline) {
        error.set("%s: T has length %g: the baseline must be %g..%g m (%s)", path, baseline, kMinBaseline, kMaxBaseline,
                  baseline > kMaxBaseline ? "probably millimetres; T must be in metres" : "too short");
        return CalibrationStatus::kBadValue;
    }
    return CalibrationStatus::kOk;
}

// ---- the ZED ini file ----

class ZedConf : public CalibrationFile {
public:
    static constexpr int kMaxValues = 64;

    using CalibrationFile::CalibrationFile;

    // Keeps only the keys of the sections named in `sections` (a NULL-ended list).
    [[nodiscard]] CalibrationStatus parse(const char* const* sections) {
        LineReader reader(path_, error_);
        if (const CalibrationStatus s = reader.open(); s != CalibrationStatus::kOk) return s;
        const char* line = nullptr;
        int current = -1;
        while (reader.next(line)) {
            const int n = reader.line_number();
            const char* p = skip_space(line);
            if (*p == '\0' || *p == '#' || *p == ';') continue;
            if (*p == '[') {
                const char* close = std::strchr(p, ']');
                if (close == nullptr) return fail(CalibrationStatus::kSyntaxError, n, "section header without ]");
                current = -1;
                for (int i = 0; sections[i] != nullptr; ++i) {
                    const std::size_t len = std::strlen(sections[i]);
                    if (static_cast<std::size_t>(close - p - 1) == len && std::strncmp(p + 1, sections[i], len) == 0) {
                        current = i;
                    }
                }
                continue;
            }
            const char* equals = std::strchr(p, '=');
            if (equals == nullptr) return fail(CalibrationStatus::kSyntaxError, n, "expected `key = value`");
            if (current < 0) continue;
            const char* key_end = equals;
            while (key_end > p && (key_end[-1] == ' ' || key_end[-1] == '\t')) --key_end;
            if (count_ == kMaxValues) return fail(CalibrationStatus::kSyntaxError, n, "too many keys");
            Value& v = values_[count_++];
            v.section = current;
            v.line = n;
            std::snprintf(v.key, sizeof v.key, "%.*s", static_cast<int>(key_end - p), p);
            std::snprintf(v.text, sizeof v.text, "%s", skip_space(equals + 1));
            for (std::size_t i = std::strlen(v.text);
                 i > 0 && (v.text[i - 1] == '\n' || v.text[i - 1] == '\r' || v.text[i - 1] == ' '); --i) {
                v.text[i - 1] = '\0';
            }
        }
        if (reader.status() != CalibrationStatus::kOk) return reader.status();
        seen_sections_ = sections;
        return CalibrationStatus::kOk;
    }

    [[nodiscard]] CalibrationStatus number(int section, const char* key, bool required, double& out) {
        for (int i = 0; i < count_; ++i) {
            const Value& v = values_[i];
            if (v.section != section || std::strcmp(v.key, key) != 0) continue;
            char* end = nullptr;
            errno = 0;
            out = std::strtod(v.text, &end);
            if (end == v.text || errno != 0 || !std::isfinite(out) || *skip_space(end) != '\0') {
                return fail(CalibrationStatus::kBadValue, v.line, "[%s] %s = \"%.32s\" is not a number",
                            seen_sections_[section], key, v.text);
            }
            return CalibrationStatus::kOk;
        }
        if (!required) return CalibrationStatus::kOk;
        return fail(CalibrationStatus::kMissingKey, 0, "missing key %s in [%s]", key, seen_sections_[section]);
    }

private:
    struct Value {
        int section = -1;
        int line = 0;
        char key[32] = {};
        char text[64] = {};
    };
    Value values_[kMaxValues];
    int count_ = 0;
    const char* const* seen_sections_ = nullptr;
};

}  // namespace calibration_detail

// OpenCV stereoCalibrate output (see the top of this file).
CalibrationStatus load_opencv_stereo_yaml(const char* path, StereoCalibration& out, ErrorText& error) {
    using calibration_detail::matrix3;
    error = ErrorText{};
    calibration_detail::OpenCvYaml yaml(path, error);
    if (const CalibrationStatus s = yaml.parse(); s != CalibrationStatus::kOk) return s;
    StereoCalibration cal;
    double k1[9] = {}, k2[9] = {}, r[9] = {}, t[3] = {};
    bool found = false;
    CalibrationStatus s = CalibrationStatus::kOk;
    if ((s = yaml.matrix("K1", true, 3, 3, k1, found)) != CalibrationStatus::kOk ||
        (s = yaml.matrix("D1", true, 0, 0, cal.left.distortion, found, true)) != CalibrationStatus::kOk ||
        (s = yaml.matrix("K2", true, 3, 3, k2, found)) != CalibrationStatus::kOk ||
        (s = yaml.matrix("D2", true, 0, 0, cal.right.distortion, found, true)) != CalibrationStatus::kOk ||
        (s = yaml.matrix("R", true, 3, 3, r, found)) != CalibrationStatus::kOk ||
        (s = yaml.matrix("T", true, 3, 1, t, found)) != CalibrationStatus::kOk) {
        return s;
    }
    cal.left.K = matrix3(k1);
    cal.right.K = matrix3(k2);
    cal.R = matrix3(r);
    cal.T = Eigen::Vector3d(t[0], t[1], t[2]);
    double r1[9] = {}, r2[9] = {}, p1[12] = {}, p2[12] = {};
    bool have[4] = {};
    if ((s = yaml.matrix("R1", false, 3, 3, r1, have[0])) != CalibrationStatus::kOk ||
        (s = yaml.matrix("R2", false, 3, 3, r2, have[1])) != CalibrationStatus::kOk ||
        (s = yaml.matrix("P1", false, 3, 4, p1, have[2])) != CalibrationStatus::kOk ||
        (s = yaml.matrix("P2", false, 3, 4, p2, have[3])) != CalibrationStatus::kOk) {
        return s;
    }
    const int given = have[0] + have[1] + have[2] + have[3];
    if (given != 0 && given != 4) {
        return yaml.fail(CalibrationStatus::kMissingKey, 0, "R1, R2, P1 and P2 come together: the file has %d of them",
                         given);
    }
    if (given == 4) {
        cal.has_rectification = true;
        cal.R1 = matrix3(r1);
        cal.R2 = matrix3(r2);
        for (int i = 0; i < 12; ++i) {
            cal.P1(i / 4, i % 4) = p1[i];
            cal.P2(i / 4, i % 4) = p2[i];
        }
        if (!(cal.P1(0, 0) > 0.0) || !(cal.P2(0, 0) > 0.0) || !(-cal.P2(0, 3) / cal.P2(0, 0) > 0.0)) {
            return yaml.fail(CalibrationStatus::kBadValue, yaml.find("P2")->line,
                             "P1/P2 must have f > 0 and P2(0,3) = -f * baseline < 0 (right eye on the right)");
        }
    }
    for (const char* name : {"image_width", "image_height"}) {
        const calibration_detail::YamlEntry* e = yaml.find(name);
        if (e == nullptr) continue;
        // Bounded before the cast: a double beyond int's range converts to undefined behaviour.
        if (e->is_matrix || !(e->values[0] >= 1.0 && e->values[0] <= calibration_detail::kMaxImageSide) ||
            e->values[0] != std::floor(e->values[0])) {
            return yaml.fail(CalibrationStatus::kBadValue, e->line, "%s must be an integer 1..%d", name,
                             calibration_detail::kMaxImageSide);
        }
        (name[6] == 'w' ? cal.width : cal.height) = static_cast<int>(e->values[0]);
    }
    if ((s = calibration_detail::check_calibration(path, cal, error)) != CalibrationStatus::kOk) return s;
    out = cal;
    return CalibrationStatus::kOk;
}

// The ZED factory file for an image `eye_width` x `eye_height` per eye (see the top of this file).
CalibrationStatus load_zed_conf(const char* path, int eye_width, int eye_height, StereoCalibration& out,
                                ErrorText& error) {
    error = ErrorText{};
    struct Resolution {
        int width;
        int height;
        const char* left;
        const char* right;
        const char* cv;
        const char* rx;
        const char* rz;
    };
    static constexpr Resolution kResolutions[] = {
        {2208, 1242, "LEFT_CAM_2K", "RIGHT_CAM_2K", "CV_2K", "RX_2K", "RZ_2K"},
        {1920, 1080, "LEFT_CAM_FHD", "RIGHT_CAM_FHD", "CV_FHD", "RX_FHD", "RZ_FHD"},
        {1280, 720, "LEFT_CAM_HD", "RIGHT_CAM_HD", "CV_HD", "RX_HD", "RZ_HD"},
        {672, 376, "LEFT_CAM_VGA", "RIGHT_CAM_VGA", "CV_VGA", "RX_VGA", "RZ_VGA"},
    };
    const Resolution* res = nullptr;
    for (const Resolution& r : kResolutions) {
        if (r.width == eye_width && r.height == eye_height) res = &r;
    }
    if (res == nullptr) {
        error.set(
            "%s: no ZED calibration for %dx%d per eye: the file covers 2208x1242, 1920x1080, 1280x720 and 672x376",
            path, eye_width, eye_height);
        return CalibrationStatus::kBadValue;
    }
    const char* const sections[] = {res->left, res->right, "STEREO", nullptr};
    calibration_detail::ZedConf conf(path, error);
    CalibrationStatus s = conf.parse(sections);
    if (s != CalibrationStatus::kOk) return s;
    StereoCalibration cal;
    cal.width = eye_width;
    cal.height = eye_height;
    static constexpr const char* kDistortionKeys[kMaxDistortion] = {"k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"};
    for (int eye = 0; eye < 2; ++eye) {
        CameraIntrinsics& c = eye == 0 ? cal.left : cal.right;
        double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
        if ((s = conf.number(eye, "fx", true, fx)) != CalibrationStatus::kOk ||
            (s = conf.number(eye, "fy", true, fy)) != CalibrationStatus::kOk ||
            (s = conf.number(eye, "cx", true, cx)) != CalibrationStatus::kOk ||
            (s = conf.number(eye, "cy", true, cy)) != CalibrationStatus::kOk) {
            return s;
        }
        c.K << fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0;
        for (int i = 0; i < kMaxDistortion; ++i) {
            if ((s = conf.number(eye, kDistortionKeys[i], i < 5, c.distortion[i])) != CalibrationStatus::kOk) return s;
        }
    }
    double baseline = 0.0, ty = 0.0, tz = 0.0, rx = 0.0, cv = 0.0, rz = 0.0;
    if ((s = conf.number(2, "Baseline", true, baseline)) != CalibrationStatus::kOk ||
        (s = conf.number(2, "TY", true, ty)) != CalibrationStatus::kOk ||
        (s = conf.number(2, "TZ", true, tz)) != CalibrationStatus::kOk ||
        (s = conf.number(2, res->rx, true, rx)) != CalibrationStatus::kOk ||
        (s = conf.number(2, res->cv, true, cv)) != CalibrationStatus::kOk ||
        (s = conf.number(2, res->rz, true, rz)) != CalibrationStatus::kOk) {
        return s;
    }
    cal.R = rotation_from_vector(Eigen::Vector3d(rx, cv, rz));
    const Eigen::Vector3d right_centre_in_left = Eigen::Vector3d(baseline, ty, tz) / 1000.0;
    cal.T = -cal.R * right_centre_in_left;
    if ((s = calibration_detail::check_calibration(path, cal, error)) != CalibrationStatus::kOk) return s;
    out = cal;
    return CalibrationStatus::kOk;
}

// The calibration [camera] names, checked against its image size.
CalibrationStatus load_stereo_calibration(const CameraConfig& camera, StereoCalibration& out, ErrorText& error) {
    error = ErrorText{};
    StereoCalibration cal;
    CalibrationStatus s = CalibrationStatus::kOk;
    switch (camera.calibration_format) {
        case CalibrationFormat::kNominal: cal = nominal_stereo_calibration(camera.width, camera.height); break;
        case CalibrationFormat::kOpenCvYaml: s = load_opencv_stereo_yaml(camera.calibration_path, cal, error); break;
        case CalibrationFormat::kZedConf:
            s = load_zed_conf(camera.calibration_path, camera.width, camera.height, cal, error);
            break;
    }
    if (s != CalibrationStatus::kOk) return s;
    if ((cal.width != 0 && cal.width != camera.width) || (cal.height != 0 && cal.height != camera.height)) {
        error.set("%s: calibrated for %dx%d per eye but [camera] says %dx%d", camera.calibration_path, cal.width,
                  cal.height, camera.width, camera.height);
        return CalibrationStatus::kBadValue;
    }
    cal.width = camera.width;
    cal.height = camera.height;
    out = cal;
    return CalibrationStatus::kOk;
}

}  // namespace parry
