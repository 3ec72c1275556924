#pragma once
// The end-to-end report of `make demo` and `parry-bench e2e`: parry-sim's throws (throws.csv)
// joined with what parryd logged about each (parryd.log), one line per throw and a summary —
// blocks %, the time budget (T_obs first sight to commit, T_d the committing observation's age,
// T_p the planning query, T_e the execution, overhead commit to first setpoint + the simulated
// controller's lag), mean and p95 — and why the others were not blocked.
//
// parryd's log times are "t=" seconds since its start on its clock; `parryd_start` is that start
// on the clock of throws.csv's launched_wall_s (CLOCK_MONOTONIC, real time) or launched_at_s
// (simulated time: lock-step with parryd on the sim clock).
#include <cmath>
#include <string>
#include <vector>

#include "bench/ideal_intercept.hpp"

namespace parry::bench {

// Why a throw was not blocked (or that it was).
enum class E2eFate {
    kBlocked,        // parryd executed an intercept and the shield stopped the ball
    kBlockedAtHome,  // the shield stopped the ball without parryd moving it (no intercept executed)
    kNotSeen,        // parryd never tracked it (the camera did not see it, or did not detect it)
    kNoCommit,       // tracked, but the track ended without a commit
    kNoTunnel,       // the predicted path flies through no tunnel
    kUnreachable,    // a tunnel without a trajectory
    kBudgetSkip,     // eq. (1) fails: T_t < T_d + T_p + T_e, no alternative in time (or the tracker saw none in time)
    kOtherSkip,      // another skip (no deadline, robot not ready)
    kLate,           // executed, the ball reached D_i while the arm was still moving
    kMissedAtPose,   // executed, the arm reached its pose, the ball still got past the shield
    kFault,     // parryd was out of service (FAULT, or BOOT after one) at the launch or went there before the decision
    kHitOther,  // a hit without any of the above (e.g. nothing executed, no skip logged)
};
[[nodiscard]] const char* e2e_fate_name(E2eFate fate);

struct E2eThrow {
    int index = 0;
    int volley = 0;                  // 0-based (single throws: one volley each)
    int ball_index = 0;              // 0-based place in its volley, in launch order
    double interval = std::nan("");  // s from the previous ball's launch of its volley (NaN: the first)
    double distance = 0.0, flight_time = 0.0;
    std::string outcome;          // blocked, deflected-but-hit, hit, pending (parry-sim's referee)
    double decided_after = 0.0;   // s after launch
    double first_sight = -1.0;    // s after launch (simulated camera; -1 never)
    double rms[3] = {};           // Nm, J1-J3 while moving
    double moving = 0.0;          // s
    double decided_q[6] = {};     // rad, the arm at the decision
    double decided_ball[3] = {};  // m, world, the ball at the decision
    double launch_position[3] = {}, launch_velocity[3] = {};  // m, m/s, world: the true flight's start
    IdealIntercept ideal;  // what an ideal controller could have done (ideal_intercept.hpp)
    bool tracked = false, committed = false, executed = false, faulted = false;
    double moved_max = 0.0;       // rad, the arm's largest excursion from home
    double started_after = -1.0;  // s after launch parryd started the intercept
    double T_obs = -1.0, T_d = -1.0, T_p = -1.0, T_t = -1.0, T_e = -1.0, slack = 0.0, overhead = -1.0;  // s
    double first_motion = -1.0;  // s, first sight to the intercept's first moving setpoint
    int reaims = 0;              // continuous mode: re-aims sent for this ball
    // Where the ball met the shield's contact plane (parry-sim's plate_crossing.hpp): offset from
    // the plate's centre and margin inside its edge (< 0 outside), m; NaN when it never did.
    double plate_offset = std::nan(""), plate_edge_margin = std::nan("");
    // The physical ball on the shield (parry-sim's BallImpact): touched it, the impulse (N s), the
    // rebound's angle off the incoming direction (rad, NaN none), the peak torque on J1-J3 (Nm).
    bool touched_shield = false;
    bool touched_static = false;  // the floor, the pedestal or an obstacle (the pole stops it too)
    double shield_impulse = 0.0;
    double rebound_angle = std::nan("");
    double ball_peak_torque[3] = {};
    std::string skip;  // parryd's skip cause, if any
    E2eFate fate = E2eFate::kHitOther;
};

struct E2eReport {
    std::vector<E2eThrow> throws;
    std::string title;         // the run, in words
    double control_lag = 0.0;  // s, the simulated controller's lag (part of the overhead)
    int faults_cleared = 0;    // parryd FAULTs the run cleared (parryctl clear-fault)
    bool has_ideal = false;    // the throws' `ideal` is filled in (add_ideal_intercepts)
    int volley_size = 1;       // balls per volley (1: single throws)
};

// Balls, blocked (the referee's verdict) and within the ceiling, of one group of balls.
struct BlockRateRow {
    std::string label;
    int balls = 0, blocked = 0, ceiling = 0;
};
inline constexpr double kIntervalBinMin = 0.3, kIntervalBinMax = 2.0, kIntervalBin = 0.1;  // s
// Per ball index (0-based) of the volleys.
[[nodiscard]] std::vector<BlockRateRow> block_rate_by_ball_index(const E2eReport& report);
// Per bin of the interval to the previous ball (kIntervalBin wide over kIntervalBinMin..Max; the
// balls outside that range are left out): every ball but the first of its volley.
[[nodiscard]] std::vector<BlockRateRow> block_rate_by_interval(const E2eReport& report);

// Reads DIR/throws.csv and DIR/parryd.log. False with `error` set when a file is missing or bad.
[[nodiscard]] bool read_e2e_report(const std::string& dir, double parryd_start, bool sim_time, double control_lag,
                                   E2eReport& out, std::string& error);
// Fills every throw's `ideal` from its launch state (the simulator's drag flight) and first sight,
// or `oracle_due` s after the launch when that is earlier (the oracle path tells parryd the whole
// flight then, before the camera could see the ball; NaN on the camera path). The balls of a
// volley together, launched at their measured intervals (IdealInterceptor::evaluate_volley).
void add_ideal_intercepts(E2eReport& report, const CellSetup& cell, const TableView* table, double oracle_due);
[[nodiscard]] std::string e2e_throw_line(const E2eThrow& t);
[[nodiscard]] std::string e2e_summary(const E2eReport& report);
// DIR/e2e.csv (one row per throw), DIR/e2e.txt (lines + summary).
[[nodiscard]] bool write_e2e_report(const std::string& dir, const E2eReport& report, std::string& error);
// DIR/outcome-vs-distance.png, DIR/time-budget.png, DIR/rms-torque.png, and for volleys
// DIR/block-rate-vs-ball-index.png and DIR/block-rate-vs-interval.png (e2e_charts.cpp; .svg with
// PARRY_CHART_FORMAT=svg), drawn by gnuplot; says on stdout which it drew and on stderr which it
// skipped and why.
void write_e2e_charts(const std::string& dir, const E2eReport& report);

}  // namespace parry::bench
