#pragma once
// parryd's other perception input (--observations), beside the camera's (perception_module.hpp):
// a non-real-time thread reads predicted ballistic paths as text lines from a FIFO or a file
// and, for each, queries the table (constant time) and hands a small InterceptCommit to the
// control thread through the SPSC CommitRing.
//
// Line protocol (one per line, '#' starts a comment, blank lines ignored):
//   path AGE PX PY PZ VX VY VZ
//     a ball observed AGE s ago (the detection delay T_d, >= 0) at P with velocity V, both in
//     the robot's base frame (m, m/s); gravity is -9.81 m/s² along world z.
//   track AGE
//     a ball is tracked (newest frame AGE s ago) but not predicted yet: the control thread goes
//     to TRACKING and the perception watchdog watches the frames;
//   lost
//     the track is lost before any prediction.
// A FIFO is opened read-write so it never reports end of file; a regular file is followed like
// `tail -f`. Run() is one poll of the input (up to 10 ms) and the lines it brought.
// With an AimSender (continuous mode) a path is a prediction for it instead of a commit: the
// drag-free path from its observation, the first motion (or a re-aim) if it says so.
#include <cstddef>

#include "daemon/aim_sender.hpp"
#include "daemon/shared.hpp"
#include "parry/table_query.hpp"

namespace parry::daemon {

class ObservationInput {
public:
    // egm_lag: s, the controller's lag, part of the time an alternative trajectory must beat.
    ObservationInput(const TableQuery& query, CommitRing& commits, SharedStatus& shared, double egm_lag);
    // Continuous mode: predictions go to `aims` (which must outlive this), not to the commit ring.
    void set_aim_sender(AimSender* aims) { aims_ = aims; }
    ~ObservationInput();
    ObservationInput(const ObservationInput&) = delete;
    ObservationInput& operator=(const ObservationInput&) = delete;

    // Opens the input (init time). False with `why` set when it cannot be opened.
    [[nodiscard]] bool open(const char* path, char* why, std::size_t why_capacity);
    void Run();

    [[nodiscard]] LogRing& log() { return log_; }

private:
    void handle_line(const char* line, double received_at);
    void note(LogLevel level, double now, const char* text);

    const TableQuery& query_;
    CommitRing& commits_;
    AimSender* aims_ = nullptr;
    fit::TrajectoryEstimate estimate_;  // continuous mode: the path as a prediction
    SharedStatus& shared_;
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
