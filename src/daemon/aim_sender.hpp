#pragma once
// Continuous interception on the perception side, for either input (the camera's fit or the
// observation FIFO's predicted paths): each prediction goes to the ReaimPlanner
// (predict/reaim_planner.hpp), and the first motion or re-aim it decides goes to the control
// thread through the AimRing, counted in its own ctl::AimCounters and logged. Owned by the perception thread;
// no allocation after construction.
#include "daemon/counter_board.hpp"
#include "daemon/shared.hpp"
#include "parry/cell_config.hpp"
#include "parry/table_loader.hpp"
#include "predict/reaim_planner.hpp"

namespace parry::daemon {

// One prediction of a ball that crosses the domes.
struct AimPrediction {
    const fit::TrajectoryEstimate* estimate = nullptr;   // base frame, the monotonic clock
    double from = 0.0, until = 0.0;                      // s, its D_o and D_i crossings
    Eigen::Vector3d crossing = Eigen::Vector3d::Zero();  // world, where it enters D_i
    double lateral_sigma = 0.0;                          // m, its uncertainty across the path
    double observed_at = 0.0, received_at = 0.0;         // s, the observation behind it
    int frames = 0;                                      // observations behind it (for the log)
    std::uint32_t ball = 0;                              // the ball's track id: a new id is a new ball
    predict::TableCandidate table;                       // the table's trajectory for it, if any
};

class AimSender {
public:
    // Time between deciding a motion and its switch on the command clock: the hand-over to the
    // control thread (one EGM cycle at most) and a cycle of margin.
    static constexpr double kSwitchLead = 0.010;  // s

    // `certifier` must outlive this.
    AimSender(const CellConfig& cell, const TableView& table, const execute::MotionCertifier& certifier, AimRing& aims,
              Handoffs& handoffs, LogRing& log);

    // Forgets the ball (ReaimPlanner::reset); a new `ball` id is a new ball without it.
    void reset() { planner_.reset(); }
    // The planner's decision on it (kNoAim as well while the control thread wants no aim).
    predict::AimDecision on_prediction(const AimPrediction& prediction);

    // Published at the end of every on_prediction(); its timings.
    [[nodiscard]] const CounterBoard<ctl::AimCounters>& counters() const { return board_; }
    [[nodiscard]] const TimingStat& search_timing() const { return search_timing_; }
    [[nodiscard]] const TimingStat& certify_timing() const { return certify_timing_; }

private:
    const CellConfig& cell_;
    AimRing& aims_;
    Handoffs& handoffs_;
    LogRing& log_;
    ctl::AimCounters counters_;
    CounterBoard<ctl::AimCounters> board_;
    TimingStat search_timing_{"aim-search-and-certify"};
    TimingStat certify_timing_{"aim-certify"};  // the part of the search that plans and certifies motions
    predict::AimSearch search_;
    predict::ReaimPlanner planner_;
    predict::AimUpdate update_;           // the one being built (too large for the stack of every frame)
    predict::ControlMotion home_motion_;  // scratch for a popped way home
};

}  // namespace parry::daemon
