#pragma once
// Volleys: K balls thrown one after another, S s apart (each gap S + uniform[-J, J]), so that
// several may be in flight at once. Each ball is drawn as a single throw is (launcher.hpp); this
// file holds what is particular to a volley: its options, their checks, and the gaps between its
// launches. The gaps come from their own seeded generator, so the throws a seed draws are the same
// whether or not they are thrown in volleys.
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "sim/sim_model.hpp"

namespace parry::sim {

inline constexpr int kMaxVolley = kMaxBalls;  // balls in flight at once: the cell's ball bodies
inline constexpr double kMinLaunchGap = 0.1;  // s, no two launches of a volley closer than this

struct VolleyConfig {
    int size = 1;            // K, balls per volley
    double interval = 0.0;   // S, s between two launches
    double jitter = 0.0;     // J, s: each gap is S + uniform[-J, J]
    bool requested = false;  // --volley was given (a run without it throws single balls)
    bool interval_given = false;
    bool jitter_given = false;
};

// Whether `option` is one of --volley, --interval, --interval-jitter.
[[nodiscard]] bool is_volley_option(const std::string& option);
// Reads the value of one of them into `out`: "" on success, else an error naming the option.
[[nodiscard]] std::string read_volley_option(const std::string& option, const char* value, VolleyConfig& out);
// The options together, once all are read: "" or an error naming the option that contradicts
// another. `idle`: the run throws nothing (--idle).
[[nodiscard]] std::string volley_config_error(const VolleyConfig& v, bool idle);

// The launch offsets of one volley's balls, s after its first launch (the first is 0).
class VolleyGaps {
public:
    VolleyGaps(const VolleyConfig& config, std::uint64_t seed);
    [[nodiscard]] std::vector<double> next_offsets();

private:
    VolleyConfig config_;
    std::mt19937_64 gen_;
};

}  // namespace parry::sim
