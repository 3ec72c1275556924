#pragma once
// Which ball the arm goes for (continuous interception), among the confirmed tracks whose newest
// fit crosses the domes with its D_i crossing still ahead: the one that reaches D_i first,
// unless the aim search said its newest fit cannot be blocked in time (AimDecision kTooLate)
// while another's can still be; when every candidate is too late, the first again (a later fit
// may find it an aim). The choice stays with the current ball unless another reaches D_i
// kSwitchMargin earlier: successive fits of balls arriving together jitter by milliseconds in
// their D_i times, and the arm cannot block both of those anyway, so it does not flip between them.
#include <cstdint>

namespace parry::track {

struct BallCandidate {
    std::uint32_t ball = 0;      // track id
    double reaches_inner = 0.0;  // s, its newest fit's D_i crossing
    bool too_late = false;       // the aim search's verdict on its newest fit offered
};

class BallChoice {
public:
    static constexpr double kSwitchMargin = 0.02;  // s, two frames at 100 fps

    // The chosen ball's id, or 0 when there is no candidate.
    std::uint32_t choose(const BallCandidate* candidates, int count);
    [[nodiscard]] std::uint32_t current() const { return current_; }

private:
    std::uint32_t current_ = 0;
};

}  // namespace parry::track
