#include "sim/volley.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace parry::sim {

namespace {
// The gaps' generator is the run's seed moved by a fixed odd constant: a stream apart from the
// launcher's, which keeps drawing the same throws.
constexpr std::uint64_t kGapStream = 0x9E3779B97F4A7C15ULL;

bool finite_number(const char* text, double& out) {
    char* end = nullptr;
    out = std::strtod(text, &end);
    return end != text && *end == '\0' && std::isfinite(out);
}

std::string quoted(const std::string& option, const char* value, const char* why) {
    return option + " '" + value + "': " + why;
}
}  // namespace

bool is_volley_option(const std::string& option) {
    return option == "--volley" || option == "--interval" || option == "--interval-jitter";
}

std::string read_volley_option(const std::string& option, const char* value, VolleyConfig& out) {
    double x = 0.0;
    if (!finite_number(value, x)) return quoted(option, value, "want a number");
    if (option == "--volley") {
        if (x != std::floor(x) || x < 1 || x > kMaxVolley) {
            char why[120];
            std::snprintf(why, sizeof why, "want a whole number of balls from 1 to %d (the cell's ball bodies)",
                          kMaxVolley);
            return quoted(option, value, why);
        }
        out.size = static_cast<int>(x);
        out.requested = true;
    } else if (option == "--interval") {
        if (x < kMinLaunchGap) {
            char why[120];
            std::snprintf(why, sizeof why, "want seconds >= %g (the shortest gap between two launches)", kMinLaunchGap);
            return quoted(option, value, why);
        }
        out.interval = x;
        out.interval_given = true;
    } else {
        if (x < 0.0) return quoted(option, value, "want seconds >= 0");
        out.jitter = x;
        out.jitter_given = true;
    }
    return "";
}

std::string volley_config_error(const VolleyConfig& v, bool idle) {
    const bool any = v.requested || v.interval_given || v.jitter_given;
    if (idle && any) return "--volley, --interval and --interval-jitter throw balls: they cannot go with --idle";
    if (!v.requested && (v.interval_given || v.jitter_given))
        return std::string(v.interval_given ? "--interval" : "--interval-jitter") +
               " spaces the balls of a volley: add --volley K";
    if (v.requested && v.size > 1 && !v.interval_given)
        return "--volley " + std::to_string(v.size) + " needs --interval S (seconds between two launches)";
    if (v.jitter_given && !v.interval_given) return "--interval-jitter needs --interval S";
    if (v.interval_given && v.jitter > v.interval - kMinLaunchGap + 1e-12) {
        char text[200];
        std::snprintf(text, sizeof text,
                      "--interval-jitter %g: at most --interval less %g s (%g), so that no gap falls below %g s",
                      v.jitter, kMinLaunchGap, v.interval - kMinLaunchGap, kMinLaunchGap);
        return text;
    }
    return "";
}

VolleyGaps::VolleyGaps(const VolleyConfig& config, std::uint64_t seed) : config_(config), gen_(seed + kGapStream) {}

std::vector<double> VolleyGaps::next_offsets() {
    std::vector<double> offsets(static_cast<std::size_t>(config_.size), 0.0);
    std::uniform_real_distribution<double> jitter(-config_.jitter, config_.jitter);
    for (std::size_t i = 1; i < offsets.size(); ++i) {
        const double gap = config_.interval + (config_.jitter > 0.0 ? jitter(gen_) : 0.0);
        offsets[i] = offsets[i - 1] + std::max(gap, kMinLaunchGap);
    }
    return offsets;
}

}  // namespace parry::sim
