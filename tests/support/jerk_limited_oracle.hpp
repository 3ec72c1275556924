#pragma once
// The time-optimal motion of one jerk-limited axis, found apart from the online trajectory
// generator: a discretised LP (GLPK) gives the optimum's shape on a grid, Newton's method then
// solves that shape's exact arc durations, and forward integration shows the result is feasible.
//
// The optimum of a triple integrator under |v| <= V, |a| <= A, |j| <= J is a chain of arcs: full
// jerk up or down, or zero jerk while riding a limit (a = +-A, or a = 0 at v = +-V). The grid
// cannot place switches between its knots, so its duration is only within a few steps of the
// optimum; the arcs' order is what it is trusted for. Given the order, the durations are the
// roots of a square system: the final position, velocity and acceleration, plus each riding
// arc's entry on its limit (one condition for an acceleration limit, two for a cruise). Arcs
// shorter than a step can be lost; the solve shows where (a negative duration, a limit passed,
// a final state out of reach) and the shape is repaired and solved again.
#include <glpk.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

namespace parry::test {

struct AxisBounds {
    double velocity = 0.0, acceleration = 0.0, jerk = 0.0;
};

// A start (p = 0, v0, a0), a displacement d and a final velocity vf, reached with a = 0.
struct AxisTask {
    double v0 = 0.0, a0 = 0.0, d = 0.0, vf = 0.0;
    AxisBounds bounds;
};

// ---- the grid LP ----
// Piecewise-constant jerk on n uniform steps, integrated exactly, limits at the knots. The
// velocity limit is tightened by J h^2 / 8, the most a step's velocity (a parabola of curvature
// at most J) can bulge above the higher of its knots, so every LP-feasible profile is feasible in
// continuous time: the LP's minimum duration is an upper bound on the true optimum and converges
// to it as h -> 0. Without the tightening the grid bounces along the limit between its knots,
// faster than any true profile, and its shape is no guide. `kFromSecondKnot` leaves the first
// knot at the plain limit, for the shape alone: from a start on the velocity limit the tightened
// first knot is out of reach at every duration.
enum class VelocityLimit : std::uint8_t { kEveryKnot, kFromSecondKnot };

// Returns the jerk of each step in units of J, or nothing when no profile of duration T exists.
inline std::optional<std::vector<double>> grid_profile(const AxisTask& task, double T, int n, VelocityLimit limit) {
    const AxisBounds& l = task.bounds;
    const double h = T / n;
    const double v_lim = l.velocity - 0.125 * l.jerk * h * h;
    if (v_lim <= 0.0) return std::nullopt;
    // Columns, each scaled to order one: the jerk x_k (units of J) of step k, then per knot
    // k = 1..n its acceleration (units of A), velocity (V) and position (P). Rows: each step's
    // exact integration, which keeps the matrix sparse (a dense elimination of the states makes
    // every knot's row hold all earlier steps).
    const double J = l.jerk, A = l.acceleration, V = l.velocity;
    const double P = std::max({std::abs(task.d), V * T, 1e-9});
    auto x_col = [](int k) { return k + 1; };
    auto a_col = [n](int k) { return n + 3 * (k - 1) + 1; };  // knot k >= 1
    auto v_col = [n](int k) { return n + 3 * (k - 1) + 2; };
    auto p_col = [n](int k) { return n + 3 * (k - 1) + 3; };
    glp_prob* lp = glp_create_prob();
    glp_add_cols(lp, 4 * n);
    for (int k = 0; k < n; ++k) glp_set_col_bnds(lp, x_col(k), GLP_DB, -1.0, 1.0);
    for (int k = 1; k <= n; ++k) {
        if (k < n) {
            glp_set_col_bnds(lp, a_col(k), GLP_DB, -1.0, 1.0);
            const double v_knot = k == 1 && limit == VelocityLimit::kFromSecondKnot ? V : v_lim;
            glp_set_col_bnds(lp, v_col(k), GLP_DB, -v_knot / V, v_knot / V);
            glp_set_col_bnds(lp, p_col(k), GLP_FR, 0.0, 0.0);
        } else {
            glp_set_col_bnds(lp, a_col(k), GLP_FX, 0.0, 0.0);
            glp_set_col_bnds(lp, v_col(k), GLP_FX, task.vf / V, task.vf / V);
            glp_set_col_bnds(lp, p_col(k), GLP_FX, task.d / P, task.d / P);
        }
    }
    std::vector<int> ia{0}, ja{0};
    std::vector<double> ar{0.0};
    auto add = [&](int row, int col, double value) {
        ia.push_back(row);
        ja.push_back(col);
        ar.push_back(value);
    };
    // Step k from knot k (the start when k = 0, whose terms move to the right-hand side):
    // a' = a + h j, v' = v + h a + h^2/2 j, p' = p + h v + h^2/2 a + h^3/6 j, with j = J x_k.
    for (int k = 0; k < n; ++k) {
        const int row = glp_add_rows(lp, 3);
        add(row, a_col(k + 1), 1.0);
        add(row, x_col(k), -J * h / A);
        add(row + 1, v_col(k + 1), 1.0);
        add(row + 1, x_col(k), -0.5 * J * h * h / V);
        add(row + 2, p_col(k + 1), 1.0);
        add(row + 2, x_col(k), -J * h * h * h / (6.0 * P));
        if (k == 0) {
            const double a0 = task.a0, v0 = task.v0;
            glp_set_row_bnds(lp, row, GLP_FX, a0 / A, a0 / A);
            glp_set_row_bnds(lp, row + 1, GLP_FX, (v0 + h * a0) / V, (v0 + h * a0) / V);
            const double p1 = h * v0 + 0.5 * h * h * a0;
            glp_set_row_bnds(lp, row + 2, GLP_FX, p1 / P, p1 / P);
        } else {
            add(row, a_col(k), -1.0);
            add(row + 1, v_col(k), -1.0);
            add(row + 1, a_col(k), -h * A / V);
            add(row + 2, p_col(k), -1.0);
            add(row + 2, v_col(k), -h * V / P);
            add(row + 2, a_col(k), -0.5 * h * h * A / P);
            for (int r = 0; r < 3; ++r) glp_set_row_bnds(lp, row + r, GLP_FX, 0.0, 0.0);
        }
    }
    glp_load_matrix(lp, static_cast<int>(ia.size()) - 1, ia.data(), ja.data(), ar.data());
    glp_smcp parm;
    glp_init_smcp(&parm);
    parm.msg_lev = GLP_MSG_OFF;
    // The presolver is quicker, but its post-solve has returned jerks past their bounds (by 1e-3)
    // as feasible: well enough for a shape, not for a proof that a duration can be met.
    parm.presolve = limit == VelocityLimit::kEveryKnot ? GLP_OFF : GLP_ON;
    const int rc = glp_simplex(lp, &parm);
    std::optional<std::vector<double>> out;
    if (rc == 0 && (glp_get_status(lp) == GLP_OPT || glp_get_status(lp) == GLP_FEAS)) {
        out.emplace(n);
        for (int k = 0; k < n; ++k) (*out)[k] = glp_get_col_prim(lp, k + 1);
    }
    glp_delete_prob(lp);
    return out;
}

struct GridOptimum {
    double duration = 0.0;
    std::vector<double> jerk;  // per step, in units of J
};

// Steps fine enough that a full-jerk ramp of the acceleration from 0 to A spans about four, and
// the velocity tightening is at most V / 80; bounded, for the LP's cost.
inline int grid_steps(const AxisTask& task, double T) {
    const AxisBounds& l = task.bounds;
    const double wanted = std::max(4.0 * T * l.jerk / l.acceleration, T / std::sqrt(0.1 * l.velocity / l.jerk));
    return std::clamp(static_cast<int>(std::ceil(wanted)), 40, 100);
}

// The grid's least duration, for its shape, searched from `guess` outwards a step at a time (with
// a moving target the durations that can be met need not form an interval), then bisected. The
// grid is doubled, up to 200 steps, while it cannot meet a few steps above the guess: a start
// whose velocity must rise close to the limit needs a fine grid, as the tightening grows with
// the step.
inline std::optional<GridOptimum> grid_minimum(const AxisTask& task, double guess, int bisections) {
    auto solve = [&](double T, int steps) { return grid_profile(task, T, steps, VelocityLimit::kFromSecondKnot); };
    for (int n = grid_steps(task, guess); n <= 200; n *= 2) {
        const double step = 1.0 + 1.0 / n;
        double below = guess;
        for (int k = 0; k < 8 && solve(below, n); ++k) below /= step;
        // A long cruise at the tightened limit takes longer by about V / v_lim.
        const double h = guess / n, v_lim = task.bounds.velocity - 0.125 * task.bounds.jerk * h * h;
        if (v_lim <= 0.0) continue;
        double hi = std::max(below, guess * task.bounds.velocity / v_lim);
        std::optional<std::vector<double>> best;
        for (int k = 0; k < 8 && !(best = solve(hi *= step, n)); ++k) below = hi;
        if (!best) continue;
        for (int k = 0; k < bisections; ++k) {
            const double mid = 0.5 * (below + hi);
            if (auto x = solve(mid, n)) {
                hi = mid;
                best = std::move(x);
            } else {
                below = mid;
            }
        }
        return GridOptimum{hi, std::move(*best)};
    }
    return std::nullopt;
}

// ---- the exact profile of a shape ----
enum class Arc : std::uint8_t { kJerkUp, kJerkDown, kAccelMax, kAccelMin, kCruiseMax, kCruiseMin };

inline const char* arc_name(Arc a) {
    switch (a) {
        case Arc::kJerkUp: return "+j";
        case Arc::kJerkDown: return "-j";
        case Arc::kAccelMax: return "+A";
        case Arc::kAccelMin: return "-A";
        case Arc::kCruiseMax: return "+V";
        case Arc::kCruiseMin: return "-V";
    }
    return "?";
}

struct Shape {
    std::vector<Arc> arcs;
    std::vector<double> durations;  // s, one per arc

    [[nodiscard]] double duration() const {
        double t = 0.0;
        for (double x : durations) t += x;
        return t;
    }
    [[nodiscard]] std::string describe() const {
        std::string s;
        for (std::size_t i = 0; i < arcs.size(); ++i) {
            char part[48];
            std::snprintf(part, sizeof part, "%s%s %.6g", i ? ", " : "", arc_name(arcs[i]), durations[i]);
            s += part;
        }
        return s;
    }
};

inline double arc_jerk(Arc a, double J) { return a == Arc::kJerkUp ? J : a == Arc::kJerkDown ? -J : 0.0; }

struct KnotState {
    double p = 0.0, v = 0.0, a = 0.0;
};

inline KnotState flow(KnotState s, double jerk, double t) {
    s.p += t * (s.v + t * (0.5 * s.a + t * jerk / 6.0));
    s.v += t * (s.a + 0.5 * t * jerk);
    s.a += jerk * t;
    return s;
}

// The arcs a grid solution rides, in order, with its step counts as first durations. A step
// whose knots both sit on a limit is a riding arc (on the velocity limit the grid may bounce
// between its knots, so the jerk inside says nothing); a step at full jerk is a jerk arc; any
// other step holds a switch inside it and is shared between its neighbours.
inline Shape shape_of(const AxisTask& task, const std::vector<double>& x, double T) {
    const AxisBounds& l = task.bounds;
    const int n = static_cast<int>(x.size());
    const double h = T / n, J = l.jerk, A = l.acceleration, V = l.velocity;
    const double v_lim = V - 0.125 * J * h * h;
    constexpr double kTol = 1e-6;
    Shape shape;
    double carried = 0.0;  // the share of a switching step owed to the next arc
    KnotState s{0.0, task.v0, task.a0};
    for (int k = 0; k < n; ++k) {
        const KnotState e = flow(s, J * x[k], h);
        std::optional<Arc> arc;
        if (std::min(std::abs(s.v), std::abs(e.v)) >= v_lim - V * kTol && s.v * e.v > 0.0 &&
            std::abs(s.v - e.v) <= V * kTol)
            arc = s.v > 0.0 ? Arc::kCruiseMax : Arc::kCruiseMin;
        else if (std::min(std::abs(s.a), std::abs(e.a)) >= A * (1.0 - kTol) && s.a * e.a > 0.0)
            arc = s.a > 0.0 ? Arc::kAccelMax : Arc::kAccelMin;
        else if (x[k] >= 1.0 - kTol)
            arc = Arc::kJerkUp;
        else if (x[k] <= -1.0 + kTol)
            arc = Arc::kJerkDown;
        if (!arc) {
            if (!shape.durations.empty()) shape.durations.back() += 0.5 * h;
            carried += shape.durations.empty() ? h : 0.5 * h;
        } else if (!shape.arcs.empty() && shape.arcs.back() == *arc) {
            shape.durations.back() += h + carried;
            carried = 0.0;
        } else {
            shape.arcs.push_back(*arc);
            shape.durations.push_back(h + carried);
            carried = 0.0;
        }
        s = e;
    }
    if (!shape.durations.empty()) shape.durations.back() += carried;
    return shape;
}

// The conditions the durations must meet, scaled to comparable sizes: each riding arc's entry on
// its limit, then the final position, velocity and acceleration. With the Jacobian (columns: one
// arc's duration) from the flow's sensitivity: lengthening arc i adds its end's state derivative
// (v, a, jerk), which the later arcs carry forward as a free perturbation.
inline void conditions(const AxisTask& task, const Shape& shape, Eigen::VectorXd& r, Eigen::MatrixXd& jac) {
    const AxisBounds& l = task.bounds;
    const int m = static_cast<int>(shape.arcs.size());
    const double p_scale = l.velocity * l.velocity / l.acceleration;
    std::vector<KnotState> knots{{0.0, task.v0, task.a0}};
    for (int i = 0; i < m; ++i)
        knots.push_back(flow(knots.back(), arc_jerk(shape.arcs[i], l.jerk), shape.durations[i]));
    struct Row {
        int knot;
        int component;  // 0 p, 1 v, 2 a
        double target, scale;
    };
    std::vector<Row> rows;
    for (int i = 0; i < m; ++i) {
        switch (shape.arcs[i]) {
            case Arc::kAccelMax: rows.push_back({i, 2, l.acceleration, l.acceleration}); break;
            case Arc::kAccelMin: rows.push_back({i, 2, -l.acceleration, l.acceleration}); break;
            case Arc::kCruiseMax:
            case Arc::kCruiseMin:
                rows.push_back({i, 2, 0.0, l.acceleration});
                rows.push_back({i, 1, shape.arcs[i] == Arc::kCruiseMax ? l.velocity : -l.velocity, l.velocity});
                break;
            default: break;
        }
    }
    rows.push_back({m, 0, task.d, p_scale});
    rows.push_back({m, 1, task.vf, l.velocity});
    rows.push_back({m, 2, 0.0, l.acceleration});
    auto component = [](const KnotState& s, int c) { return c == 0 ? s.p : c == 1 ? s.v : s.a; };
    // sensitivity[i][b]: d(state at knot b) / d(duration of arc i), b > i.
    std::vector<std::vector<KnotState>> sens(m, std::vector<KnotState>(m + 1));
    for (int i = 0; i < m; ++i) {
        KnotState delta{knots[i + 1].v, knots[i + 1].a, arc_jerk(shape.arcs[i], l.jerk)};
        for (int b = i + 1; b <= m; ++b) {
            sens[i][b] = delta;
            if (b < m) delta = flow(delta, 0.0, shape.durations[b]);
        }
    }
    const int nr = static_cast<int>(rows.size());
    r.resize(nr);
    jac.setZero(nr, m);
    for (int k = 0; k < nr; ++k) {
        const Row& row = rows[k];
        r[k] = (component(knots[row.knot], row.component) - row.target) / row.scale;
        for (int i = 0; i < row.knot; ++i) jac(k, i) = component(sens[i][row.knot], row.component) / row.scale;
    }
}

// Newton's method (least squares, minimum norm, when the shape's conditions are not square) with
// a halving line search. Returns whether the conditions were met to rounding.
inline bool solve_durations(const AxisTask& task, Shape& shape) {
    Eigen::VectorXd r;
    Eigen::MatrixXd jac;
    conditions(task, shape, r, jac);
    if (shape.arcs.empty()) return r.norm() < 1e-14;
    for (int iteration = 0; iteration < 60; ++iteration) {
        const double norm = r.norm();
        if (norm < 1e-14) return true;
        const Eigen::VectorXd step = jac.completeOrthogonalDecomposition().solve(-r);
        Shape trial = shape;
        double scale = 1.0;
        bool improved = false;
        for (int k = 0; k < 40 && !improved; ++k, scale *= 0.5) {
            for (std::size_t i = 0; i < shape.durations.size(); ++i)
                trial.durations[i] = shape.durations[i] + scale * step[static_cast<Eigen::Index>(i)];
            Eigen::VectorXd rt;
            Eigen::MatrixXd jt;
            conditions(task, trial, rt, jt);
            if (rt.norm() < norm) {
                shape = trial;
                r = rt;
                jac = jt;
                improved = true;
            }
        }
        if (!improved) return norm < 1e-11;
    }
    return r.norm() < 1e-11;
}

// Forward integration of a shape, arc by arc, exactly: empty when it is feasible (no negative
// duration, the limits held everywhere, the final state met), else what is wrong.
inline std::string infeasibility(const AxisTask& task, const Shape& shape) {
    const AxisBounds& l = task.bounds;
    const double T = shape.duration();
    KnotState s{0.0, task.v0, task.a0};
    char text[160];
    for (std::size_t i = 0; i < shape.arcs.size(); ++i) {
        const double t = shape.durations[i], jerk = arc_jerk(shape.arcs[i], l.jerk);
        if (t < -1e-12 * (1.0 + T)) {
            std::snprintf(text, sizeof text, "arc %zu (%s) duration %.3g < 0", i, arc_name(shape.arcs[i]), t);
            return text;
        }
        const KnotState e = flow(s, jerk, std::max(t, 0.0));
        double v_ext = std::max(std::abs(s.v), std::abs(e.v));
        if (jerk != 0.0 && -s.a / jerk > 0.0 && -s.a / jerk < t)
            v_ext = std::max(v_ext, std::abs(flow(s, jerk, -s.a / jerk).v));
        if (v_ext > l.velocity * (1.0 + 1e-9)) {
            std::snprintf(text, sizeof text, "arc %zu |v| %.9g > %.9g", i, v_ext, l.velocity);
            return text;
        }
        if (std::max(std::abs(s.a), std::abs(e.a)) > l.acceleration * (1.0 + 1e-9)) {
            std::snprintf(text, sizeof text, "arc %zu |a| %.9g > %.9g", i, std::max(std::abs(s.a), std::abs(e.a)),
                          l.acceleration);
            return text;
        }
        s = e;
    }
    if (std::abs(s.p - task.d) > 1e-9 * (1.0 + std::abs(task.d)) || std::abs(s.v - task.vf) > 1e-9 * l.velocity ||
        std::abs(s.a) > 1e-9 * l.acceleration) {
        std::snprintf(text, sizeof text, "ends at (%.12g, %.12g, %.12g)", s.p, s.v, s.a);
        return text;
    }
    return {};
}

// ---- the shape's repairs ----
// The grid loses arcs shorter than about a step, and the first solve shows which: a negative
// duration (an arc that is not there), an acceleration past its limit at a jerk arc's end (a
// hold the grid missed), a velocity past its limit where the acceleration crosses zero (a cruise
// it missed). Each repair is the optimum's own structure (a riding arc is entered and left at
// full jerk), not a case analysis of which shape to expect.

inline bool is_riding(Arc a) { return a != Arc::kJerkUp && a != Arc::kJerkDown; }

inline void merge_repeats(Shape& shape) {
    for (std::size_t i = 1; i < shape.arcs.size();) {
        if (shape.arcs[i] == shape.arcs[i - 1]) {
            shape.durations[i - 1] += shape.durations[i];
            shape.arcs.erase(shape.arcs.begin() + static_cast<std::ptrdiff_t>(i));
            shape.durations.erase(shape.durations.begin() + static_cast<std::ptrdiff_t>(i));
        } else {
            ++i;
        }
    }
}

inline void insert_arc(Shape& shape, std::size_t at, Arc arc, double duration) {
    shape.arcs.insert(shape.arcs.begin() + static_cast<std::ptrdiff_t>(at), arc);
    shape.durations.insert(shape.durations.begin() + static_cast<std::ptrdiff_t>(at), duration);
}

// Every riding arc entered and left by a jerk arc, where the grid shows two riding arcs touching,
// a riding arc at a start that is not on its limit, or a profile ending on an acceleration limit.
inline void complete_arcs(const AxisTask& task, Shape& shape) {
    const AxisBounds& l = task.bounds;
    KnotState s{0.0, task.v0, task.a0};
    for (std::size_t i = 0; i < shape.arcs.size(); ++i) {
        const Arc arc = shape.arcs[i];
        const bool entered = i > 0 && !is_riding(shape.arcs[i - 1]);
        if (is_riding(arc) && !entered) {
            const double want_a = arc == Arc::kAccelMax   ? l.acceleration
                                  : arc == Arc::kAccelMin ? -l.acceleration
                                                          : 0.0;
            const bool on_limit = std::abs(s.a - want_a) <= 1e-9 * l.acceleration &&
                                  (arc == Arc::kAccelMax || arc == Arc::kAccelMin ||
                                   std::abs(std::abs(s.v) - l.velocity) <= 1e-9 * l.velocity);
            if (i > 0 || !on_limit) {
                insert_arc(shape, i, want_a > s.a ? Arc::kJerkUp : Arc::kJerkDown, 0.0);
                continue;  // revisit the riding arc, now entered
            }
        }
        s = flow(s, arc_jerk(arc, l.jerk), shape.durations[i]);
    }
    if (!shape.arcs.empty() && (shape.arcs.back() == Arc::kAccelMax || shape.arcs.back() == Arc::kAccelMin))
        insert_arc(shape, shape.arcs.size(), shape.arcs.back() == Arc::kAccelMax ? Arc::kJerkDown : Arc::kJerkUp, 0.0);
    merge_repeats(shape);
}

// One repair after a solve that left the shape infeasible; false when none applies.
inline bool repair(const AxisTask& task, Shape& shape) {
    const AxisBounds& l = task.bounds;
    const double J = l.jerk;
    // An arc that is not there.
    std::size_t worst = shape.arcs.size();
    for (std::size_t i = 0; i < shape.arcs.size(); ++i)
        if (shape.durations[i] < 0.0 && (worst == shape.arcs.size() || shape.durations[i] < shape.durations[worst]))
            worst = i;
    if (worst < shape.arcs.size() && shape.durations[worst] < -1e-12 * (1.0 + shape.duration())) {
        shape.arcs.erase(shape.arcs.begin() + static_cast<std::ptrdiff_t>(worst));
        shape.durations.erase(shape.durations.begin() + static_cast<std::ptrdiff_t>(worst));
        merge_repeats(shape);
        return true;
    }
    KnotState s{0.0, task.v0, task.a0};
    for (std::size_t i = 0; i < shape.arcs.size(); ++i) {
        const Arc arc = shape.arcs[i];
        const double t = std::max(shape.durations[i], 0.0), jerk = arc_jerk(arc, J);
        const KnotState e = flow(s, jerk, t);
        // A missed hold: the jerk arc runs past the acceleration limit; it stops there instead.
        if (std::abs(e.a) > l.acceleration * (1.0 + 1e-9)) {
            const double over = (std::abs(e.a) - l.acceleration) / J;
            shape.durations[i] = t - over;
            insert_arc(shape, i + 1, e.a > 0.0 ? Arc::kAccelMax : Arc::kAccelMin, over);
            return true;
        }
        // A missed cruise: the velocity peaks past its limit where the acceleration crosses zero.
        if (jerk != 0.0) {
            const double tz = -s.a / jerk;
            if (tz >= 0.0 && tz <= t && std::abs(flow(s, jerk, tz).v) > l.velocity * (1.0 + 1e-9)) {
                const KnotState peak = flow(s, jerk, tz);
                shape.durations[i] = tz;
                insert_arc(shape, i + 1, peak.v > 0.0 ? Arc::kCruiseMax : Arc::kCruiseMin, 0.0);
                insert_arc(shape, i + 2, arc, t - tz);
                return true;
            }
        }
        s = e;
    }
    return false;
}

// Solve, repair, solve again, a bounded number of times; empty, with the reason, when no feasible
// profile came of it.
inline std::optional<Shape> repaired_profile(const AxisTask& task, Shape shape, std::string& why) {
    for (int round = 0; round < 10; ++round) {
        complete_arcs(task, shape);
        const bool solved = solve_durations(task, shape);
        why = infeasibility(task, shape);
        if (solved && why.empty()) {
            for (double& t : shape.durations) t = std::max(t, 0.0);
            return shape;
        }
        if (!solved && why.empty()) why = "Newton's method stalled";
        if (!repair(task, shape)) return std::nullopt;
    }
    why = "no feasible shape after 10 repairs: " + why;
    return std::nullopt;
}

// The shape with one more jerk arc, every way: between two arcs (either sign), or splitting a
// jerk arc in two around one of the other sign.
inline std::vector<Shape> with_one_more_arc(const Shape& shape) {
    std::vector<Shape> out;
    for (std::size_t at = 0; at <= shape.arcs.size(); ++at) {
        for (Arc arc : {Arc::kJerkUp, Arc::kJerkDown}) {
            Shape s = shape;
            insert_arc(s, at, arc, 0.0);
            merge_repeats(s);
            out.push_back(std::move(s));
        }
        if (at < shape.arcs.size() && !is_riding(shape.arcs[at])) {
            const Arc arc = shape.arcs[at];
            Shape s = shape;
            s.durations[at] *= 0.5;
            insert_arc(s, at + 1, arc == Arc::kJerkUp ? Arc::kJerkDown : Arc::kJerkUp, 0.0);
            insert_arc(s, at + 2, arc, s.durations[at]);
            out.push_back(std::move(s));
        }
    }
    return out;
}

// The exact profile of the grid's shape. When the grid lost jerk arcs outright (too few arcs for
// the final state, which no limit violation points to), every shape with one more jerk arc is
// tried, then every shape with two, and the fastest feasible result kept. Empty, with the reason,
// when nothing feasible came of it: the oracle's failure, not the generator's.
inline std::optional<Shape> exact_profile(const AxisTask& task, const Shape& grid_shape, std::string& why) {
    if (auto direct = repaired_profile(task, grid_shape, why)) return direct;
    std::optional<Shape> best;
    std::string attempt_why;
    auto attempt = [&](const Shape& s) {
        if (auto found = repaired_profile(task, s, attempt_why))
            if (!best || found->duration() < best->duration()) best = std::move(found);
    };
    const std::vector<Shape> one_more = with_one_more_arc(grid_shape);
    for (const Shape& s : one_more) attempt(s);
    for (std::size_t i = 0; i < one_more.size() && !best; ++i)
        for (const Shape& s : with_one_more_arc(one_more[i])) attempt(s);
    if (best) why.clear();
    return best;
}

// ---- the oracle ----
struct OracleOutcome {
    std::optional<Shape> profile;  // the exact profile, when a feasible one was found
    std::string why;               // else what went wrong
    double grid_duration = 0.0;    // the grid's least duration, s
    int steps = 0;                 // the grid's
};

// The time-optimal profile of `task`, its grid search started at `guess` (the expected minimum
// duration; the result does not depend on it beyond where the search starts).
inline OracleOutcome time_optimal_profile(const AxisTask& task, double guess) {
    OracleOutcome out;
    const std::optional<GridOptimum> grid = grid_minimum(task, guess, 12);
    if (!grid) {
        out.why = "no grid of up to 200 steps meets the target within a few steps of the guess";
        return out;
    }
    out.grid_duration = grid->duration;
    out.steps = static_cast<int>(grid->jerk.size());
    out.profile = exact_profile(task, shape_of(task, grid->jerk, grid->duration), out.why);
    return out;
}

}  // namespace parry::test
