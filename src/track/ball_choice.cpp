#include "track/ball_choice.hpp"

namespace parry::track {

std::uint32_t BallChoice::choose(const BallCandidate* candidates, int count) {
    const BallCandidate* first = nullptr;     // the earliest of all
    const BallCandidate* in_time = nullptr;   // the earliest not too late
    const BallCandidate* current = nullptr;
    for (int i = 0; i < count; ++i) {
        const BallCandidate& c = candidates[i];
        if (first == nullptr || c.reaches_inner < first->reaches_inner) first = &c;
        if (!c.too_late && (in_time == nullptr || c.reaches_inner < in_time->reaches_inner)) in_time = &c;
        if (c.ball == current_) current = &c;
    }
    const BallCandidate* pick = in_time != nullptr ? in_time : first;
    if (pick != nullptr && current != nullptr && pick != current && (!current->too_late || pick->too_late) &&
        !(pick->reaches_inner < current->reaches_inner - kSwitchMargin)) {
        pick = current;
    }
    current_ = pick != nullptr ? pick->ball : 0;
    return current_;
}

}  // namespace parry::track
