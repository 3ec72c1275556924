#pragma once
// Signal tools for identification from sampled joint positions (uniform sample time):
// Savitzky-Golay derivatives (a least-squares polynomial over a centred window) and the lag
// between two signals by cross-correlation.
#include <vector>

namespace parry::calib {

// The `order`-th derivative (0: smoothed value) of `x` sampled every `dt` s, from a quadratic
// (order <= 2) or cubic fit over 2 * half + 1 samples centred on each one; the ends use the
// nearest full window. `x` needs at least 2 * half + 1 samples (else: all zeros).
[[nodiscard]] std::vector<double> savitzky_golay(const std::vector<double>& x, double dt, int half, int order);

// The delay d (s, a multiple of dt refined by a parabola through the peak) that maximises
// sum x(t) y(t + d): y lags x by d. Searched over 0 .. max_lag.
[[nodiscard]] double cross_correlation_lag(const std::vector<double>& x, const std::vector<double>& y, double dt,
                                           double max_lag);

}  // namespace parry::calib
