#pragma once
// parryd's other perception input (--observations), beside the camera's (perception_module.hpp):
// a non-real-time thread reads predicted ballistic paths as text lines from a FIFO or a file
// and, for each, queries the table (constant time) and hands a small InterceptCommit to the
// control thread through the SPSC CommitRing.
//
// Line protocol (one per line, '#' starts a comment, blank lines ignored):
//   path AGE PX PY PZ VX VY VZ [ball N]
//     a ball observed AGE s ago (the detection delay T_d, >= 0) at P with velocity V, both in
//     the robot's base frame (m, m/s); gravity is -9.81 m/s² along world z. `ball N` names the
//     ball (N a whole number), for several balls in flight at once; without it, one ball at a time.
//   track AGE
//     a ball is tracked (newest frame AGE s ago) but not predicted yet: the control thread goes
//     to TRACKING and the perception watchdog watches the frames;
//   lost
//     the track is lost before any prediction.
// A FIFO is opened read-write so it never reports end of file; a regular file is followed like
// `tail -f`. Run() is one poll of the input (up to 10 ms) and the lines it brought.
// With an AimSender (continuous mode) a path is a prediction for it instead of a commit: the
// drag-free path from its observation, the first motion (or a re-aim) if it says so. Paths that
// name their ball interleave: each ball's newest is kept (up to kMaxBalls in flight) until its D_i
// crossing, and the arm goes to the ball whose D_i crossing is first, unless its aim is too late
// (or finds no pose) from where the arm will be while another's is not; a ball that has the arm
// keeps it until its own D_i crossing (its newer paths re-aim it), then the next is offered from
// the motion under way. ball_tracked is true while a ball is in flight that has the arm or waits for
// it (the arm holds for it), and the input's polls then count as its frames.
// Commit-once mode ignores `ball N`: each path is a commit, as without it.
#include <cstddef>

#include "daemon/aim_sender.hpp"
#include "daemon/shared.hpp"
#include "parry/table_query.hpp"

namespace parry::daemon {

class ObservationInput {
public:
    // egm_lag: s, the controller's lag, part of the time an alternative trajectory must beat.
    ObservationInput(const TableQuery& query, CommitRing& commits, Handoffs& handoffs, double egm_lag);
    // Continuous mode: predictions go to `aims` (which must outlive this), not to the commit ring.
    void set_aim_sender(AimSender* aims) { aims_ = aims; }
    ~ObservationInput();
    ObservationInput(const ObservationInput&) = delete;
    ObservationInput& operator=(const ObservationInput&) = delete;

    // Opens the input (init time). False with `why` set when it cannot be opened.
    [[nodiscard]] bool open(const char* path, char* why, std::size_t why_capacity);
    void Run();

    [[nodiscard]] LogRing& log() { return log_; }
    [[nodiscard]] const TimingStat& query_timing() const { return query_timing_; }

private:
    static constexpr int kMaxBalls = 4;

    void handle_line(const char* line, double received_at);
    // After a path's 7 numbers: nothing (has_ball false) or `ball N`; false on anything else.
    [[nodiscard]] static bool parse_ball(const char* rest, bool& has_ball, std::uint32_t& ball);
    struct BallPath {
        bool used = false;
        fit::TrajectoryEstimate estimate;  // its newest path, drag-free
        AimPrediction prediction;          // of `estimate`, naming the ball
        bool fresh = false;                // a path came since it was last offered to the planner
        bool offered = false;
        std::uint32_t offered_taken = 0;  // Handoffs::aim_taken when it was
    };
    // The slot of `ball`, or a free one (used: none, or its ball past D_i at `now`); null when full.
    [[nodiscard]] BallPath* ball_slot(std::uint32_t ball, double now);
    // Drops the balls past D_i and offers the planner the ball that should have the arm.
    void follow_balls(double now);
    void note(LogLevel level, double now, const char* text);

    const TableQuery& query_;
    CommitRing& commits_;
    AimSender* aims_ = nullptr;
    fit::TrajectoryEstimate estimate_;  // continuous mode, one ball at a time: the path as a prediction
    AimPrediction single_;
    BallPath balls_[kMaxBalls];
    int current_ = -1;            // the slot of the ball that has the arm
    bool balls_tracked_ = false;  // what follow_balls last said in ball_tracked
    Handoffs& handoffs_;
    TimingStat query_timing_{"table-query"};
    double egm_lag_ = 0.0;
    LogRing log_;
    int fd_ = -1;
    bool fifo_ = false;
    char line_[512] = {};
    std::size_t line_length_ = 0;
    std::uint32_t serial_ = 0;
    std::uint64_t dropped_ = 0;
};

}  // namespace parry::daemon
