#pragma once
// Continuous interception, the perception thread's half: at every fit of a ball that will cross
// the domes, decide whether the arm moves — the first motion, from home at rest, as soon as a
// certified aim is in time; then a re-aim from the commanded state whenever the current aim no
// longer stops the newest prediction in time and a better one does. What it decides travels to
// the control thread as an AimUpdate (a whole certified motion, so the control thread only
// switches to it at its switch time and never waits).
//
// Rules, so that an outlier fit cannot yank the arm:
//   * eq. (1) on every motion: the aim's slack (the ball's time at the plate less the motion's
//     arrival from its switch time) must be >= 0, else nothing is sent (kTooLate);
//   * the current aim is kept while it stops the newest prediction in time (kKeep): a plate that
//     waits at rest from before the ball's time, or one passing moving within kTimingTolerance of it;
//   * a re-aim needs the previous fit's agreement: its predicted D_i crossing within
//     kAgreementSigmas of this one's lateral uncertainty (plus kAgreementSlack); a fit that moves
//     the prediction further is held back (kOutlier) and counted, and the next fit decides;
//   * a re-aim closer than reaim_threshold to the current aim is not sent (kKeep).
// A re-aim starts from the motion the control thread took last (its serial is published), so a
// motion the control thread refused is never built on.
// Several balls in a row: each fit names its ball; the first motion of a new ball starts from the
// motion the control thread took last as well — the previous ball's aim, or the way home the
// control thread started itself and published (add_motion) — or from home at rest when it took
// none (kFirst, where the table's trajectory competes). Eq. (1) holds from that state: the new
// ball's aim needs slack >= 0 like any. Neither the keep rule nor the agreement rule applies to a
// ball's first motion: the current aim was another ball's.
// Fixed capacity, no allocation.
#include <cstdint>

#include "predict/aim_search.hpp"

namespace parry::predict {

struct AimUpdate {
    std::uint32_t serial = 0;         // 1, 2, ... across the run
    std::uint32_t base = 0;           // the motion it starts from; 0: the first, from home at rest
    double switch_time = 0.0;         // s, command clock (monotonic + lookahead): when it takes over
    execute::AimMotion motion;        // from that state to `target` (and, arriving moving, the brake)
    bool moving = false;              // the plate passes `target` moving, at switch_time + motion.approach.duration
    double target[kJointCount] = {};  // rad (plain: ring slots must be nothrow to copy)
    double ball_time = 0.0;           // s, monotonic: the predicted ball at the plate
    double slack = 0.0;               // s, ball_time - the plate's arrival at `target`
    double observed_at = 0.0;         // s, monotonic: the observation behind it
    double received_at = 0.0;         // s, monotonic: when perception had it
    std::uint32_t ball = 0;           // the ball's track id
    bool new_ball = false;            // the first motion of `ball`, from another ball's motion (base != 0)
};

// A motion the control thread started on its own (the way home after an intercept), so that the
// next ball's first motion can start from it; its serial is one the planner never sends.
struct ControlMotion {
    std::uint32_t serial = 0;
    double start_time = 0.0;  // s, command clock
    execute::AimMotion motion;
};

// A table trajectory that stops the predicted ball (the tracker's aim), offered for the first
// motion: from home at rest and certified offline, it is taken when it arrives with more slack.
struct TableCandidate {
    const table::TrajectoryRecord* record = nullptr;
    const table::ControlPoint* points = nullptr;
    double ball_time = 0.0;  // s, when the predicted ball crosses its plate
};

enum class AimDecision : std::uint8_t {
    kNoAim = 0,    // no pose in the window (or none certified)
    kFirst,        // the first motion: send it
    kReaim,        // a re-aim: send it
    kKeep,         // the current aim still stops the ball in time (or the new one is the same)
    kOutlier,      // the new choice disagrees with the previous fit's: held back
    kTooLate,      // the best aim fails eq. (1)
    kUnknownBase,  // the control thread's newest motion is not one this planner knows
    kNextBall,     // a new ball's first motion, from the motion under way: send it
};
[[nodiscard]] const char* aim_decision_name(AimDecision decision);

class ReaimPlanner {
public:
    static constexpr int kHistory = 8;                 // motions remembered, to start a re-aim from any of them
    static constexpr double kTimingTolerance = 0.010;  // s, a moving plate's arrival against the ball's
    static constexpr double kAgreementSigmas = 3.0;
    static constexpr double kAgreementSlack = 0.02;  // m

    ReaimPlanner(const AimSearch& search, const JointVector& home, double reaim_threshold);

    // Forgets the ball and the motions (keeps the serials counting): the next fit is a new ball,
    // whatever its id, and builds on no motion but home.
    void reset();

    // A motion the control thread started itself (ControlMotion), to start a new ball's from.
    void add_motion(const ControlMotion& motion);

    // One fit of ball `ball`: `estimate` (base frame) crosses D_o at `from` and D_i at `until` (at
    // `crossing`, world), `lateral_sigma` (m) its uncertainty across the path (AimSearch::search);
    // `taken` is the control thread's newest motion (0: none, the arm at home at rest);
    // `switch_time` is when a motion sent now would take over. On kFirst / kReaim / kNextBall `out`
    // is the update to send (its observed/received times are the caller's to fill in). `table`
    // (record null: none) competes for the first motion from home.
    AimDecision on_fit(const fit::TrajectoryEstimate& estimate, double from, double until,
                       const Eigen::Vector3d& crossing, double lateral_sigma, std::uint32_t ball, std::uint32_t taken,
                       double switch_time, const TableCandidate& table, AimUpdate& out);

    [[nodiscard]] const Aim& last_aim() const { return aim_; }

private:
    struct Sent {
        std::uint32_t serial = 0;
        double start_time = 0.0;
        execute::AimMotion motion;
        JointVector target = JointVector::Zero();
        bool moving = false;
        bool aims_ball = false;  // an aim at `ball` (else a motion the control thread started)
        std::uint32_t ball = 0;
    };
    [[nodiscard]] const Sent* find(std::uint32_t serial) const;
    // `out` is sent as `decision` for `ball`: its last fields, and remembered.
    AimDecision sent(AimUpdate& out, std::uint32_t ball, AimDecision decision);
    // A new history slot for a motion (at rest at its end, aiming at no ball until told).
    Sent& remember(std::uint32_t serial, double start_time, const execute::AimMotion& motion);

    const AimSearch& search_;
    JointVector home_;
    double threshold_;
    Sent history_[kHistory];
    int next_slot_ = 0;
    std::uint32_t serial_ = 0;
    bool have_ball_ = false;  // ball_ is the ball of the previous fit (its crossing: previous_crossing_)
    std::uint32_t ball_ = 0;
    bool have_previous_ = false;  // the previous fit's D_i crossing, for the agreement rule
    Eigen::Vector3d previous_crossing_ = Eigen::Vector3d::Zero();
    Aim aim_;  // scratch: the newest search's result
};

}  // namespace parry::predict
