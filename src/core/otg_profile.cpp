// The one-joint profile of include/parry/otg_profile.hpp.
//
// A profile is a list of constant-jerk segments. From a state inside the limits it is built as
// "velocity change to a peak vp (acceleration back at 0), cruise at vp, velocity change to vf":
// each velocity change is the min-time bang-zero-bang jerk pattern, so the whole profile is one
// member of a one-parameter chain whose displacement D is continuous along it:
//   part L  vp from -V up to min(vs, vf)      (vs: the velocity reached by ramping a0 to zero)
//   part G  the bridge from L's end to U's start when a0 points towards vf: a partial ramp of a0
//           towards zero, then the direct change to vf (the +J,-J,+J family no vp covers)
//   part U  vp from max(vs, vf) up to V
// Values of vp strictly between vs and vf are left out: there the two changes meet with opposite
// jerks, which is never time-optimal. The time-optimal profile is the fastest chain member with
// D = d, or a cruise at +-V past the chain's ends. For a rest target D is monotone along the
// chain, so its ends bracket the single root; with vf != 0 it is not (a joint that must end
// moving can trade distance for time both ways), so the chain is sampled and every bracketed root
// is a candidate.
#include "parry/otg_profile.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace parry::otg {

const char* otg_result_name(OtgResult r) {
    switch (r) {
        case OtgResult::kOk: return "ok";
        case OtgResult::kInvalidLimits: return "invalid limits";
        case OtgResult::kInvalidInput: return "invalid input";
        case OtgResult::kTargetOutOfLimits: return "target velocity out of limits";
        case OtgResult::kDurationInfeasible: return "duration infeasible";
        case OtgResult::kNoConvergence: return "no convergence";
    }
    return "unknown";
}

void JointProfile::end_state(double& p, double& v, double& a) const {
    if (count == 0) {
        p = target_p;
        v = target_v;
        a = 0.0;
        return;
    }
    const Segment& s = segments[count - 1];
    const double x = duration - s.start_time;
    p = s.p + x * (s.v + x * (0.5 * s.a + x * s.jerk / 6.0));
    v = s.v + x * (s.a + 0.5 * x * s.jerk);
    a = s.a + x * s.jerk;
}

void JointProfile::sample(double t, double& p, double& v, double& a) const {
    t = std::max(t, 0.0);
    if (t >= duration || count == 0) {
        p = target_p + target_v * (t - duration);
        v = target_v;
        a = 0.0;
        return;
    }
    int i = 0;
    while (i + 1 < count && t >= segments[i + 1].start_time) ++i;
    const Segment& s = segments[i];
    const double x = t - s.start_time;
    p = s.p + x * (s.v + x * (0.5 * s.a + x * s.jerk / 6.0));
    v = s.v + x * (s.a + 0.5 * x * s.jerk);
    a = s.a + x * s.jerk;
}

namespace detail {

inline void Pieces::add(double jerk, double duration) {
    if (duration > 0.0 && count < 10) items[count++] = {jerk, duration};
}

inline void Pieces::append(const Pieces& o) {
    for (int i = 0; i < o.count; ++i) add(o.items[i].jerk, o.items[i].duration);
}

inline double Pieces::time() const {
    double t = 0.0;
    for (int i = 0; i < count; ++i) t += items[i].duration;
    return t;
}

inline AxisState Pieces::run(AxisState s) const {
    for (int i = 0; i < count; ++i) advance(s, items[i].jerk, items[i].duration);
    return s;
}

namespace {

inline double stop_velocity(double v, double a, double jerk) { return v + a * std::abs(a) / (2.0 * jerk); }

// The min-time change from (v0, a0) to (vt, 0) under |a| <= A (a0 may exceed A only on the side
// the first ramp reduces): ramp towards a peak ap, hold it, ramp back to zero.
inline void add_velocity_change(Pieces& out, double v0, double a0, double vt, double A, double J) {
    const double s = vt >= stop_velocity(v0, a0, J) ? 1.0 : -1.0;
    const double a = s * a0, dv = s * (vt - v0);
    double ap = std::max(std::sqrt(std::max(0.0, J * dv + 0.5 * a * a)), std::max(a, 0.0));
    double hold = 0.0;
    if (ap > A) {
        ap = std::max(A, a);
        hold = std::max(0.0, (dv - (2.0 * ap * ap - a * a) / (2.0 * J)) / ap);
    }
    out.add(s * J, (ap - a) / J);
    out.add(0.0, hold);
    out.add(-s * J, ap / J);
}

// The post-brake problem: a start (v0, a0) inside the limits (vs within +-V too), a displacement d.
struct Chain {
    double v0, a0, d, vf, V, A, J;
    double vs, lo, hi;  // lo = min(vs, vf), hi = max(vs, vf)
    bool bridged;       // part G is a real bridge (a0 points towards vf)
    bool bridge_forward;

    Chain(double v0_, double a0_, double d_, double vf_, double V_, double A_, double J_)
        : v0(v0_), a0(a0_), d(d_), vf(vf_), V(V_), A(A_), J(J_) {
        vs = std::clamp(stop_velocity(v0, a0, J), -V, V);
        lo = std::min(vs, vf);
        hi = std::max(vs, vf);
        bridge_forward = vs >= vf;
        bridged = bridge_forward ? a0 < 0.0 : a0 > 0.0;
    }

    // A profile through peak vp with a cruise slot after the first change.
    void through_peak(double vp, Pieces& first, Pieces& second) const {
        first.count = second.count = 0;
        add_velocity_change(first, v0, a0, vp, A, J);
        add_velocity_change(second, vp, 0.0, vf, A, J);
    }

    // u in [0, 3]: parts L, G, U in turn. Returns the chain member's pieces (no cruise).
    void member(double u, Pieces& out) const {
        out.count = 0;
        if (u <= 1.0 || (u < 2.0 && !bridged) || u >= 2.0) {
            const double vp = u <= 1.0 ? -V + u * (lo + V) : u >= 2.0 ? hi + (u - 2.0) * (V - hi) : lo;
            Pieces second;
            through_peak(vp, out, second);
            out.append(second);
            return;
        }
        const double x = bridge_forward ? u - 1.0 : 2.0 - u;  // share of a0 ramped away
        const double a1 = a0 * (1.0 - x);
        const double t = std::abs(a0) * x / J;
        AxisState s{0.0, v0, a0};
        const double jerk = a0 > 0.0 ? -J : J;
        advance(s, jerk, t);
        out.add(jerk, t);
        add_velocity_change(out, s.v, a1, vf, A, J);
    }

    [[nodiscard]] double distance(double u, Pieces& out) const {
        member(u, out);
        return out.run(AxisState{0.0, v0, a0}).p;
    }
};

// Illinois regula falsi on a bracket [x0, x1] of f (f0, f1 of opposite signs); bounded, and
// it stops at |f| <= tol or when the bracket reaches rounding.
template <class F>
double find_root(F&& f, double x0, double f0, double x1, double f1, double tol) {
    int side = 0;
    for (int i = 0; i < kMaxIterations; ++i) {
        double x = (i % 4 == 3) ? 0.5 * (x0 + x1) : x1 - f1 * (x1 - x0) / (f1 - f0);
        if (!(x > std::min(x0, x1) && x < std::max(x0, x1))) x = 0.5 * (x0 + x1);
        const double fx = f(x);
        if (std::abs(fx) <= tol || std::abs(x1 - x0) <= 1e-15 * (1.0 + std::abs(x))) return x;
        if ((fx > 0.0) == (f1 > 0.0)) {
            x1 = x;
            f1 = fx;
            if (side == 1) f0 *= 0.5;
            side = 1;
        } else {
            x0 = x;
            f0 = fx;
            if (side == -1) f1 *= 0.5;
            side = -1;
        }
    }
    return std::abs(f0) < std::abs(f1) ? x0 : x1;
}

inline bool solve_time_optimal(const Chain& c, Motion& best) {
    best.time = std::numeric_limits<double>::infinity();
    const double tol = 1e-13 * std::abs(c.d);
    Pieces pieces;
    auto consider = [&](const Pieces& p, double peak, bool has_peak) {
        const double t = p.time();
        if (t < best.time) best = {p, t, peak, has_peak};
    };
    auto consider_member = [&](double u) {
        Pieces p;
        c.member(u, p);
        const bool in_bridge = c.bridged && u > 1.0 && u < 2.0;
        const double vp = u <= 1.0 ? -c.V + u * (c.lo + c.V) : u >= 2.0 ? c.hi + (u - 2.0) * (c.V - c.hi) : c.lo;
        consider(p, vp, !in_bridge);
    };
    for (int side = -1; side <= 1; side += 2) {
        const double vp = side * c.V;
        Pieces first, second;
        c.through_peak(vp, first, second);
        Pieces both = first;
        both.append(second);
        const double cruise = (c.d - both.run(AxisState{0.0, c.v0, c.a0}).p) / vp;
        if (cruise >= 0.0) {
            first.add(0.0, cruise);
            first.append(second);
            consider(first, vp, true);
        }
    }
    const int samples = c.vf == 0.0 ? 1 : 8;
    auto f = [&](double u) { return c.distance(u, pieces) - c.d; };
    double u_prev = 0.0, f_prev = f(0.0);
    if (f_prev == 0.0) consider_member(0.0);
    for (int i = 1; i <= 3 * samples; ++i) {
        const double u = static_cast<double>(i) / samples;
        const double fu = f(u);
        if (fu == 0.0) {
            consider_member(u);
        } else if (f_prev != 0.0 && (fu > 0.0) != (f_prev > 0.0)) {
            consider_member(find_root(f, u_prev, f_prev, u, fu, tol));
        }
        u_prev = u;
        f_prev = fu;
    }
    return best.time < std::numeric_limits<double>::infinity();
}

// A profile of exactly `duration` (>= the optimum) through a cruise at vc: peak vc, shrunk from
// the optimum's peak towards zero until the cruise is long enough.
inline bool solve_stretched(const Chain& c, const Motion& optimum, double duration, Motion& out) {
    auto build = [&](double vc, Pieces& p, bool& valid) {
        Pieces first, second;
        c.through_peak(vc, first, second);
        Pieces both = first;
        both.append(second);
        const double cruise = (c.d - both.run(AxisState{0.0, c.v0, c.a0}).p) / vc;
        valid = cruise >= -1e-12 * (std::abs(c.d) / c.V + 1e-9);
        p = first;
        p.add(0.0, std::max(cruise, 0.0));
        p.append(second);
        return p.time();
    };
    const double tol = 1e-13 * std::max(duration, 1e-6);
    for (int side = 0; side < 2; ++side) {
        double top = optimum.has_peak ? optimum.peak : (side == 0 ? c.V : -c.V);
        if (side == 1 && optimum.has_peak) top = -top;
        if (top == 0.0) continue;
        Pieces p;
        bool valid = false;
        double x_hi = 0.0, t_hi = 0.0;
        bool have_hi = false;
        for (int k = 0; k <= 60; ++k) {
            const double vc = top * std::ldexp(1.0, -k);
            const double t = build(vc, p, valid);
            if (!valid) continue;
            if (t <= duration) {
                x_hi = vc;
                t_hi = t;
                have_hi = true;
                if (std::abs(t - duration) <= tol) {
                    out.pieces = p;
                    out.time = t;
                    return true;
                }
                continue;
            }
            if (!have_hi) break;
            auto g = [&](double x) {
                bool ok = false;
                Pieces q;
                return build(x, q, ok) - duration;
            };
            const double x = find_root(g, vc, t - duration, x_hi, t_hi - duration, tol);
            const double tx = build(x, p, valid);
            if (valid && std::abs(tx - duration) <= 1e-9 * std::max(duration, 1e-3)) {
                out.pieces = p;
                out.time = tx;
                return true;
            }
            break;
        }
    }
    return false;
}

// Brings a start outside the limits (|v| > V, |a| > A, or an inevitable overshoot of V) inside
// them with full jerk, appending the pieces and leaving the new state in `s`.
inline bool brake(AxisState& s, const AxisLimits& lim, Pieces& out) {
    const double V = lim.velocity, A = lim.acceleration, J = lim.jerk;
    const double tol_v = 1e-12 * V, tol_a = 1e-12 * A;
    for (int i = 0; i < 4; ++i) {
        const double vs = stop_velocity(s.v, s.a, J);
        Pieces step;
        if (vs > V + tol_v && s.a >= -A - tol_a) {
            add_velocity_change(step, s.v, s.a, V, A, J);
        } else if (vs < -V - tol_v && s.a <= A + tol_a) {
            add_velocity_change(step, s.v, s.a, -V, A, J);
        } else if (std::abs(s.a) > A + tol_a) {
            const double limit = s.a > 0.0 ? A : -A;
            step.add(s.a > 0.0 ? -J : J, (std::abs(s.a) - A) / J);
            s = step.run(s);
            s.a = limit;  // exactly, so the next step sees it inside
            out.append(step);
            continue;
        } else if (std::abs(s.v) > V + tol_v) {
            // Moving outside with the acceleration already pulling inside: ramp it out until the
            // velocity meets the limit (the smaller root, written without cancellation).
            const double m = s.v > 0.0 ? 1.0 : -1.0;
            const double a = -m * s.a, over = m * s.v - V;
            step.add(m * J, 2.0 * over / (a + std::sqrt(std::max(0.0, a * a - 2.0 * J * over))));
        } else {
            s.v = std::clamp(s.v, -V, V);
            s.a = std::clamp(s.a, -A, A);
            return true;
        }
        s = step.run(s);
        out.append(step);
    }
    return false;
}

inline bool valid_limits(const AxisLimits& l) {
    auto ok = [](double x) { return std::isfinite(x) && x > 0.0; };
    return ok(l.velocity) && ok(l.acceleration) && ok(l.jerk);
}

inline void write_profile(const AxisPlan& plan, const Pieces& motion, double wait, JointProfile& out) {
    out.count = 0;
    AxisState s = plan.start;
    double t = 0.0;
    auto push = [&](const Pieces& p) {
        for (int i = 0; i < p.count && out.count < kMaxSegments; ++i) {
            out.segments[out.count++] = {t, p.items[i].duration, s.p, s.v, s.a, p.items[i].jerk};
            advance(s, p.items[i].jerk, p.items[i].duration);
            t += p.items[i].duration;
        }
    };
    push(plan.brake);
    out.brake_duration = t;
    push(motion);
    if (wait > 0.0 && out.count < kMaxSegments) {
        out.segments[out.count++] = {t, wait, s.p, s.v, s.a, 0.0};
        t += wait;
    }
    out.duration = t;
    out.target_p = plan.target_p;
    out.target_v = plan.target_v;
}

}  // namespace
}  // namespace detail

OtgResult prepare_axis(const AxisState& start, double pf, double vf, const AxisLimits& lim, AxisPlan& plan) {
    if (!detail::valid_limits(lim)) return OtgResult::kInvalidLimits;
    if (!std::isfinite(start.p) || !std::isfinite(start.v) || !std::isfinite(start.a) || !std::isfinite(pf) ||
        !std::isfinite(vf))
        return OtgResult::kInvalidInput;
    if (std::abs(vf) > lim.velocity * (1.0 + 1e-12)) return OtgResult::kTargetOutOfLimits;
    plan.start = start;
    plan.target_p = pf;
    plan.target_v = std::clamp(vf, -lim.velocity, lim.velocity);
    plan.limits = lim;
    plan.brake.count = 0;
    plan.braked = start;
    if (!detail::brake(plan.braked, lim, plan.brake)) return OtgResult::kNoConvergence;
    plan.brake_time = plan.brake.time();
    const detail::Chain c(plan.braked.v, plan.braked.a, pf - plan.braked.p, plan.target_v, lim.velocity,
                          lim.acceleration, lim.jerk);
    return detail::solve_time_optimal(c, plan.optimum) ? OtgResult::kOk : OtgResult::kNoConvergence;
}

OtgResult retime_axis(const AxisPlan& plan, double duration, JointProfile& out) {
    if (!std::isfinite(duration)) return OtgResult::kInvalidInput;
    const double t_min = plan.min_duration();
    const double slack = duration - t_min;
    if (slack < -1e-12 * std::max(t_min, 1.0)) return OtgResult::kDurationInfeasible;
    if (slack <= 1e-13 * std::max(t_min, 1.0)) {
        detail::write_profile(plan, plan.optimum.pieces, 0.0, out);
        return OtgResult::kOk;
    }
    const AxisLimits& l = plan.limits;
    const detail::Chain c(plan.braked.v, plan.braked.a, plan.target_p - plan.braked.p, plan.target_v, l.velocity,
                          l.acceleration, l.jerk);
    detail::Motion stretched;
    if (detail::solve_stretched(c, plan.optimum, duration - plan.brake_time, stretched)) {
        detail::write_profile(plan, stretched.pieces, 0.0, out);
        return OtgResult::kOk;
    }
    if (plan.target_v != 0.0) return OtgResult::kDurationInfeasible;
    detail::write_profile(plan, plan.optimum.pieces, slack, out);
    return OtgResult::kOk;
}

OtgResult plan_time_optimal(const AxisState& start, double pf, double vf, const AxisLimits& lim, JointProfile& out) {
    AxisPlan plan;
    const OtgResult r = prepare_axis(start, pf, vf, lim, plan);
    if (r == OtgResult::kOk) detail::write_profile(plan, plan.optimum.pieces, 0.0, out);
    return r;
}

OtgResult plan_with_duration(const AxisState& start, double pf, double vf, const AxisLimits& lim, double duration,
                             JointProfile& out) {
    AxisPlan plan;
    const OtgResult r = prepare_axis(start, pf, vf, lim, plan);
    return r == OtgResult::kOk ? retime_axis(plan, duration, out) : r;
}

double fastest_reach_time(double distance, double v0, double a0, const AxisLimits& lim) {
    const double V = lim.velocity, A = lim.acceleration, J = lim.jerk;
    if (!detail::valid_limits(lim) || !std::isfinite(distance) || !std::isfinite(v0) || !std::isfinite(a0))
        return std::numeric_limits<double>::quiet_NaN();
    if (distance == 0.0) return 0.0;
    const double m = distance > 0.0 ? 1.0 : -1.0;
    const double d = m * distance, v = m * v0, a = m * a0;
    if (std::abs(v) > V * (1.0 + 1e-12) || std::abs(a) > A * (1.0 + 1e-12) ||
        std::abs(detail::stop_velocity(v, a, J)) > V * (1.0 + 1e-12))
        return std::numeric_limits<double>::quiet_NaN();
    detail::Pieces p;
    detail::add_velocity_change(p, v, a, V, A, J);
    AxisState s{0.0, v, a};
    double t = 0.0;
    for (int i = 0; i < p.count; ++i) {
        AxisState e = s;
        detail::advance(e, p.items[i].jerk, p.items[i].duration);
        if (e.p >= d) {
            // Velocity has one minimum on the way up, so the first crossing is the only one.
            double lo = 0.0, hi = p.items[i].duration;
            for (int k = 0; k < kMaxIterations && hi - lo > 1e-15 * (t + hi); ++k) {
                const double mid = 0.5 * (lo + hi);
                AxisState q = s;
                detail::advance(q, p.items[i].jerk, mid);
                (q.p >= d ? hi : lo) = mid;
            }
            return t + hi;
        }
        s = e;
        t += p.items[i].duration;
    }
    return t + (d - s.p) / V;
}

}  // namespace parry::otg
