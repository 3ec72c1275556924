#include "sim/camera_faults.hpp"

#include <cstdlib>
#include <sstream>

namespace parry::sim {
namespace {

std::vector<std::string> split(const std::string& s, char sep) {
    std::vector<std::string> out;
    std::stringstream in(s);
    for (std::string item; std::getline(in, item, sep);) out.push_back(item);
    return out;
}
bool number(const std::string& s, double& out) {
    char* end = nullptr;
    out = std::strtod(s.c_str(), &end);
    return !s.empty() && end == s.c_str() + s.size() && out == out;
}
bool frame_number(const std::string& s, std::uint64_t& out) {
    double v = 0.0;
    if (!number(s, v) || v < 0.0 || v > 1e9 || v != static_cast<double>(static_cast<std::uint64_t>(v))) return false;
    out = static_cast<std::uint64_t>(v);
    return true;
}

}  // namespace

bool CameraFaultSchedule::parse(const std::string& spec, std::uint64_t seed, std::string& error) {
    rng_.seed(seed ^ 0xcafa17u);
    for (const std::string& item : split(spec, ',')) {
        const std::vector<std::string> f = split(item, ':');
        CameraFault c;
        bool ok = false;
        if (f.size() == 2 && f[0] == "drop") {
            c.kind = CameraFault::Kind::kDrop;
            ok = number(f[1], c.probability) && c.probability >= 0.0 && c.probability <= 1.0;
        } else if (f.size() == 3 && (f[0] == "burst" || f[0] == "freeze" || f[0] == "freeze-time")) {
            c.kind = f[0] == "burst"    ? CameraFault::Kind::kBurst
                     : f[0] == "freeze" ? CameraFault::Kind::kFreeze
                                        : CameraFault::Kind::kFreezeTime;
            ok = frame_number(f[1], c.first) && c.first >= 1 && frame_number(f[2], c.count) && c.count >= 1;
        } else if ((f.size() == 3 || f.size() == 4) && (f[0] == "back" || f[0] == "fwd")) {
            c.kind = f[0] == "back" ? CameraFault::Kind::kBack : CameraFault::Kind::kForward;
            ok = frame_number(f[1], c.first) && c.first >= 1 && number(f[2], c.shift) && c.shift > 0.0 &&
                 (f.size() == 3 || frame_number(f[3], c.count));
        }
        if (!ok) {
            error = "--faults: bad item '" + item +
                    "' (drop:P, burst:K:N, freeze:K:N, freeze-time:K:N, back:K:S[:N], fwd:K:S[:N]; frames from 1)";
            return false;
        }
        faults_.push_back(c);
    }
    return true;
}

FrameFate CameraFaultSchedule::fate(std::uint64_t frame) {
    FrameFate fate;
    for (const CameraFault& c : faults_) {
        const bool inside = frame >= c.first && (c.count == 0 || frame < c.first + c.count);
        switch (c.kind) {
            case CameraFault::Kind::kDrop:
                if (std::uniform_real_distribution<double>(0.0, 1.0)(rng_) < c.probability) fate.dropped = true;
                break;
            case CameraFault::Kind::kBurst: fate.dropped |= inside; break;
            case CameraFault::Kind::kFreeze:
            case CameraFault::Kind::kFreezeTime:
                if (frame == c.first) fate.hold_image = true;
                if (frame > c.first && frame <= c.first + c.count) {
                    fate.frozen = true;
                    fate.held_time = c.kind == CameraFault::Kind::kFreezeTime;
                }
                break;
            case CameraFault::Kind::kBack:
            case CameraFault::Kind::kForward:
                if (inside) fate.time_shift += c.kind == CameraFault::Kind::kBack ? -c.shift : c.shift;
                break;
        }
    }
    if (fate.dropped) {
        fate = FrameFate{true};
        ++dropped_;
        dropped_list_ += (dropped_list_.empty() ? "" : " ") + std::to_string(frame);
    } else {
        frozen_ += fate.frozen ? 1 : 0;
        shifted_ += fate.time_shift != 0.0 ? 1 : 0;
    }
    return fate;
}

std::string CameraFaultSchedule::summary() const {
    return "faults: dropped " + std::to_string(dropped_) + " frozen " + std::to_string(frozen_) + " time-shifted " +
           std::to_string(shifted_) + (dropped_list_.empty() ? "" : " (dropped frames " + dropped_list_ + ")");
}

}  // namespace parry::sim
