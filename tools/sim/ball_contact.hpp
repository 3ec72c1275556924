#pragma once
// How the physical simulated ball bounces ([ball] restitution and friction of the cell): every
// contact pair of the ball is a MuJoCo soft contact with a linear spring-dashpot normal law,
//   r'' = -k r - b r',   k = w^2,  b = 2 zeta w,
// r the penetration, given to MuJoCo in its direct solref form (-k, -b) with a constant
// impedance (solimp d0 = d_width), which makes the contact's dynamics exactly this law. The
// normal force never pulls (MuJoCo's contacts are unilateral), so the ball leaves when the spring
// and dashpot force falls to zero, before r returns to zero. The coefficient of restitution of
// that clamped law (Schwager and Poeschel, Phys. Rev. E 75, 051304, 2007), for zeta < 1:
//   e(zeta) = exp(-zeta / s * (pi - atan2(2 zeta s, 1 - 2 zeta^2))),  s = sqrt(1 - zeta^2),
// falls from 1 (zeta = 0) to e^-2 (zeta -> 1); damping_ratio_for() inverts it.
//
// The stiffness w sets the contact time, about pi / w whatever the speed (a linear spring). It is
// a modelling choice: kBallContactTime, a soft ball's few milliseconds on a hard surface (a
// tennis ball's is about 4-5 ms), so the ball's centre penetrates v / w, about 2.5 cm at 20 m/s.
// MuJoCo integrates the contact explicitly in the penetration, so one 1 ms step would resolve it
// in 4 steps and gain energy; the cell steps the whole world kBallContactSubsteps times finer
// while any ball contact is within kBallContactMargin (included as inactive until it touches).
namespace parry::sim {

inline constexpr double kBallContactTime = 0.004;  // s, pi / w
inline constexpr int kBallContactSubsteps = 20;    // physics steps per kPhysicsStep near a ball contact
inline constexpr double kBallContactMargin = 0.1;  // m, more than the ball flies in one kPhysicsStep

struct BallContactLaw {
    double stiffness = 0.0;  // k, 1/s^2 (acceleration per metre of penetration)
    double damping = 0.0;    // b, 1/s
};

// The coefficient of restitution of the clamped spring-dashpot at damping ratio zeta in [0, 1).
[[nodiscard]] double spring_dashpot_restitution(double zeta);
// Its inverse, for restitution in [0.2, 1] (the cell loader's range).
[[nodiscard]] double damping_ratio_for(double restitution);
[[nodiscard]] BallContactLaw ball_contact_law(double restitution);

}  // namespace parry::sim
