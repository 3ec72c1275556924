#include "sim/ball_contact.hpp"

#include <cmath>
#include <numbers>

namespace parry::sim {

double spring_dashpot_restitution(double zeta) {
    const double s = std::sqrt(1.0 - zeta * zeta);
    return std::exp(-zeta / s * (std::numbers::pi - std::atan2(2.0 * zeta * s, 1.0 - 2.0 * zeta * zeta)));
}

double damping_ratio_for(double restitution) {
    // e(zeta) falls monotonically: bisection, to far below any physical meaning.
    double lo = 0.0;
    double hi = 1.0 - 1e-12;
    for (int i = 0; i < 100; ++i) {
        const double mid = 0.5 * (lo + hi);
        (spring_dashpot_restitution(mid) > restitution ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
}

BallContactLaw ball_contact_law(double restitution) {
    const double zeta = damping_ratio_for(restitution);
    // kBallContactTime is the undamped pi / w; the damping (3 % longer at e = 0.5) and the
    // release before the penetration is gone (shorter) move the real contact time a little.
    const double w = std::numbers::pi / kBallContactTime;
    return BallContactLaw{w * w, 2.0 * zeta * w};
}

}  // namespace parry::sim
