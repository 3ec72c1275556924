// [egm], [can], [realtime], [table] and [perception]
#include "core/cell_toml_reader.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>

namespace parry::cell_toml_detail {

// [egm]: optional, and so is each key (defaults in EgmConfig). Not part of cell_hash().
bool Reader::read_egm(const toml::table& root, EgmConfig& egm) {
    egm = EgmConfig{};
    const toml::table* t = nullptr;
    if (!table(root, "", "egm", Need::kOptional, t)) return false;
    if (t == nullptr) return true;
    static constexpr const char* kKeys[] = {"listen_address",      "port",      "robot_address",
                                            "robot_port",          "lookahead", "watchdog_cycles",
                                            "receive_buffer_bytes"};
    return check_keys(*t, "egm", kKeys, count_of(kKeys), "[egm]") &&
           ipv4_address(*t, "egm", "listen_address", true, egm.listen_address, Need::kOptional) &&
           integer(*t, "egm", "port", 1, 65535, egm.port, Need::kOptional) &&
           ipv4_address(*t, "egm", "robot_address", false, egm.robot_address, Need::kOptional) &&
           integer(*t, "egm", "robot_port", 0, 65535, egm.robot_port, Need::kOptional) &&
           number(*t, "egm", "lookahead", kEgmLookahead, egm.lookahead, Need::kOptional) &&
           integer(*t, "egm", "watchdog_cycles", 1, kMaxEgmWatchdogCycles, egm.watchdog_cycles, Need::kOptional) &&
           integer(*t, "egm", "receive_buffer_bytes", kEgmMinReceiveBufferBytes, kEgmMaxReceiveBufferBytes,
                   egm.receive_buffer_bytes, Need::kOptional);
}

// [can]: optional, every key too (defaults in CanConfig). Not part of cell_hash().
bool Reader::read_can(const toml::table& root, CanConfig& can) {
    can = CanConfig{};
    const toml::table* t = nullptr;
    if (!table(root, "", "can", Need::kOptional, t)) return false;
    if (t == nullptr) return true;
    static constexpr const char* kKeys[] = {"interface", "required", "enable_timeout"};
    if (!check_keys(*t, "can", kKeys, count_of(kKeys), "[can]")) return false;
    if (t->get("interface") != nullptr) {
        std::string_view name;
        std::uint32_t line = 0;
        if (!string(*t, "can", "interface", name, line)) return false;
        const bool test_bus = name.substr(0, 5) == "unix:";
        // A kernel interface name is at most IFNAMSIZ - 1 = 15 characters.
        const std::size_t limit = test_bus ? sizeof can.interface - 1 : 15;
        if (name.size() <= (test_bus ? 5u : 0u) || name.size() > limit) {
            return fail(ConfigStatus::kOutOfRange, line,
                        "can.interface = \"%.*s\" is not an interface name (1 to 15 characters, e.g. \"can0\") "
                        "or \"unix:PATH\" (a test bus, PATH up to %zu characters)",
                        static_cast<int>(name.size() > 64 ? 64 : name.size()), name.data(), sizeof can.interface - 6);
        }
        std::memcpy(can.interface, name.data(), name.size());
        can.interface[name.size()] = '\0';
    }
    return boolean(*t, "can", "required", can.required, Need::kOptional) &&
           number(*t, "can", "enable_timeout", kCanEnableTimeout, can.enable_timeout, Need::kOptional);
}

// [realtime]: optional, every key too (defaults in RealtimeConfig). Not part of cell_hash().
bool Reader::read_realtime(const toml::table& root, RealtimeConfig& rt) {
    rt = RealtimeConfig{};
    const toml::table* t = nullptr;
    if (!table(root, "", "realtime", Need::kOptional, t)) return false;
    if (t == nullptr) return true;
    static constexpr const char* kKeys[] = {"mode",         "control_priority",   "perception_priority",
                                            "control_cpu",  "perception_cpu",     "logger_cpu",
                                            "cycle_budget", "perception_timeout", "table_check_period"};
    if (!check_keys(*t, "realtime", kKeys, count_of(kKeys), "[realtime]")) return false;
    if (t->get("mode") != nullptr) {
        int mode = 0;
        if (!choice(*t, "realtime", "mode", kRunModeNames, count_of(kRunModeNames), mode)) return false;
        rt.mode = static_cast<RunMode>(mode);
    }
    return integer(*t, "realtime", "control_priority", 1, 99, rt.control_priority, Need::kOptional) &&
           integer(*t, "realtime", "perception_priority", 1, 99, rt.perception_priority, Need::kOptional) &&
           integer(*t, "realtime", "control_cpu", -1, kMaxCpuIndex, rt.control_cpu, Need::kOptional) &&
           integer(*t, "realtime", "perception_cpu", -1, kMaxCpuIndex, rt.perception_cpu, Need::kOptional) &&
           integer(*t, "realtime", "logger_cpu", -1, kMaxCpuIndex, rt.logger_cpu, Need::kOptional) &&
           number(*t, "realtime", "cycle_budget", kCycleBudget, rt.cycle_budget, Need::kOptional) &&
           number(*t, "realtime", "perception_timeout", kPerceptionTimeout, rt.perception_timeout, Need::kOptional) &&
           number(*t, "realtime", "table_check_period", kTableCheckPeriod, rt.table_check_period, Need::kOptional);
}

// [table]: optional, and so is its key. Not part of cell_hash().
bool Reader::read_table_signing(const toml::table& root, TableSigningConfig& signing) {
    signing = TableSigningConfig{};
    const toml::table* t = nullptr;
    if (!table(root, "", "table", Need::kOptional, t)) return false;
    if (t == nullptr) return true;
    static constexpr const char* kKeys[] = {"public_key"};
    return check_keys(*t, "table", kKeys, count_of(kKeys), "[table]") &&
           optional_path(*t, "table", "public_key", signing.public_key_path);
}

// [perception]: optional, and so is each key (defaults in PerceptionConfig). Not part of cell_hash().
bool Reader::read_perception(const toml::table& root, PerceptionConfig& perception) {
    perception = PerceptionConfig{};
    const toml::table* t = nullptr;
    if (!table(root, "", "perception", Need::kOptional, t)) return false;
    if (t == nullptr) return true;
    static constexpr const char* kKeys[] = {"gauss_newton_iterations",
                                            "integrator_steps",
                                            "prediction_step",
                                            "prediction_horizon",
                                            "robust_loss",
                                            "robust_scale",
                                            "commit_probability",
                                            "deadline_margin",
                                            "min_observations",
                                            "drag",
                                            "drag_prior",
                                            "drag_prior_sigma",
                                            "commit_covers",
                                            "mode",
                                            "reaim_threshold"};
    PerceptionConfig& p = perception;
    if (!check_keys(*t, "perception", kKeys, count_of(kKeys), "[perception]") ||
        !integer(*t, "perception", "gauss_newton_iterations", 1, kMaxGaussNewtonIterations, p.gauss_newton_iterations,
                 Need::kOptional) ||
        !integer(*t, "perception", "integrator_steps", 1, kMaxIntegratorSteps, p.integrator_steps, Need::kOptional) ||
        !number(*t, "perception", "prediction_step", kPredictionStep, p.prediction_step, Need::kOptional) ||
        !number(*t, "perception", "prediction_horizon", kPredictionHorizon, p.prediction_horizon, Need::kOptional) ||
        !number(*t, "perception", "robust_scale", kRobustScale, p.robust_scale, Need::kOptional) ||
        !number(*t, "perception", "commit_probability", kCommitProbability, p.commit_probability, Need::kOptional) ||
        !number(*t, "perception", "deadline_margin", kDeadlineMargin, p.deadline_margin, Need::kOptional) ||
        !integer(*t, "perception", "min_observations", 3, kPerceptionWindowCapacity, p.min_observations,
                 Need::kOptional) ||
        !boolean(*t, "perception", "drag", p.drag, Need::kOptional) ||
        !boolean(*t, "perception", "commit_covers", p.commit_covers, Need::kOptional) ||
        !number(*t, "perception", "drag_prior", kDragCoefficient, p.drag_prior, Need::kOptional) ||
        !number(*t, "perception", "drag_prior_sigma", kDragCoefficient, p.drag_prior_sigma, Need::kOptional) ||
        !number(*t, "perception", "reaim_threshold", kReaimThreshold, p.reaim_threshold, Need::kOptional)) {
        return false;
    }
    if (t->get("mode") != nullptr) {
        int mode = 0;
        if (!choice(*t, "perception", "mode", kInterceptModeNames, count_of(kInterceptModeNames), mode)) return false;
        p.mode = static_cast<InterceptMode>(mode);
    }
    if (t->get("robust_loss") != nullptr) {
        int loss = 0;
        if (!choice(*t, "perception", "robust_loss", kRobustLossNames, count_of(kRobustLossNames), loss)) {
            return false;
        }
        p.robust_loss = static_cast<RobustLoss>(loss);
    }
    if (p.prediction_step >= p.prediction_horizon) {
        return fail(ConfigStatus::kInconsistent, line_of(t->get("prediction_step")),
                    "perception.prediction_step = %g must be smaller than perception.prediction_horizon = %g",
                    p.prediction_step, p.prediction_horizon);
    }
    return true;
}

}  // namespace parry::cell_toml_detail
