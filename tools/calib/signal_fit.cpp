#include "calib/signal_fit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace parry::calib {

std::vector<double> savitzky_golay(const std::vector<double>& x, double dt, int half, int order) {
    const int n = static_cast<int>(x.size());
    const int width = 2 * half + 1;
    std::vector<double> out(x.size(), 0.0);
    if (n < width || order < 0 || order > 2) return out;
    constexpr int kDegree = 3;
    // Least squares over the window: rows (k dt)^p for p = 0..3, k = -half..half; the fit's
    // coefficients from the pseudo-inverse, the derivative at offset s from the polynomial.
    Eigen::MatrixXd A(width, kDegree + 1);
    for (int k = -half; k <= half; ++k) {
        for (int p = 0; p <= kDegree; ++p) A(k + half, p) = std::pow(k * dt, p);
    }
    const Eigen::MatrixXd pinv = (A.transpose() * A).ldlt().solve(A.transpose());
    for (int i = 0; i < n; ++i) {
        const int centre = std::clamp(i, half, n - 1 - half);
        Eigen::VectorXd window(width);
        for (int k = 0; k < width; ++k) window[k] = x[static_cast<std::size_t>(centre - half + k)];
        const Eigen::VectorXd c = pinv * window;
        const double s = (i - centre) * dt;
        double value = 0.0;
        if (order == 0) value = c[0] + s * (c[1] + s * (c[2] + s * c[3]));
        if (order == 1) value = c[1] + s * (2.0 * c[2] + 3.0 * s * c[3]);
        if (order == 2) value = 2.0 * c[2] + 6.0 * s * c[3];
        out[static_cast<std::size_t>(i)] = value;
    }
    return out;
}

double cross_correlation_lag(const std::vector<double>& x, const std::vector<double>& y, double dt, double max_lag) {
    const int n = static_cast<int>(std::min(x.size(), y.size()));
    const int shifts = std::min(n - 1, static_cast<int>(std::lround(max_lag / dt)));
    std::vector<double> score(static_cast<std::size_t>(shifts + 1), 0.0);
    int best = 0;
    for (int d = 0; d <= shifts; ++d) {
        double s = 0.0;
        for (int i = 0; i + d < n; ++i) s += x[static_cast<std::size_t>(i)] * y[static_cast<std::size_t>(i + d)];
        score[static_cast<std::size_t>(d)] = s;
        if (s > score[static_cast<std::size_t>(best)]) best = d;
    }
    double refined = best;
    if (best > 0 && best < shifts) {
        const double a = score[static_cast<std::size_t>(best - 1)], b = score[static_cast<std::size_t>(best)],
                     c = score[static_cast<std::size_t>(best + 1)];
        const double curvature = a - 2.0 * b + c;
        if (curvature < 0.0) refined += 0.5 * (a - c) / curvature;
    }
    return refined * dt;
}

}  // namespace parry::calib
