#pragma once
// The `--schedule KIND:VALUE,KIND:VALUE,...` argument of the test peer processes
// (parryd_robot --robot, parryd_can --peer): the steps in order. A step without ':' has value 0.
#include <cstdlib>
#include <string>
#include <vector>

namespace parry::test {

struct ScheduleStep {
    std::string kind;
    long value = 0;
};

inline std::vector<ScheduleStep> parse_schedule(const std::string& text) {
    std::vector<ScheduleStep> steps;
    std::size_t pos = 0;
    while (pos < text.size()) {
        std::size_t comma = text.find(',', pos);
        if (comma == std::string::npos) comma = text.size();
        const std::string step = text.substr(pos, comma - pos);
        pos = comma + 1;
        const std::size_t colon = step.find(':');
        steps.push_back({step.substr(0, colon), colon == std::string::npos ? 0 : std::atol(step.c_str() + colon + 1)});
    }
    return steps;
}

}  // namespace parry::test
