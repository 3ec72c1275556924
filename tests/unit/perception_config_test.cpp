// The [perception] section of cell.toml: defaults, every key read, every rule enforced with a
// message naming the key, and no effect on the cell hash.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "parry/cell_config_toml.hpp"
#include "parry/cell_hash.hpp"

namespace {

using parry::CellConfig;
using parry::ConfigStatus;

// board/sim/cell.toml without its own [perception] section (the tests write theirs), with an
// absolute URDF path, `top_level` keys before it and `extra` after it, loaded from /tmp.
struct Loaded {
    ConfigStatus status;
    CellConfig cell;
    std::string message;
};

Loaded load_with(const std::string& extra, const std::string& top_level = "") {
    std::ifstream in("board/sim/cell.toml");
    std::stringstream text;
    text << in.rdbuf();
    std::string doc = text.str();
    char cwd[4096];
    EXPECT_NE(getcwd(cwd, sizeof cwd), nullptr);
    const std::string relative = "\"../robots/irb1600_6_12.urdf\"";
    const std::size_t at = doc.find(relative);
    EXPECT_NE(at, std::string::npos);
    doc.replace(at, relative.size(), "\"" + std::string(cwd) + "/board/robots/irb1600_6_12.urdf\"");
    if (const std::size_t section = doc.find("\n[perception]\n"); section != std::string::npos) {
        doc.erase(section + 1, doc.find("\n[", section + 1) - section);
    }
    doc = top_level + "\n" + doc + "\n" + extra + "\n";
    const std::string path = "/tmp/parry-perception-config-" + std::to_string(getpid()) + ".toml";
    {
        std::ofstream out(path);
        out << doc;
    }
    Loaded r{ConfigStatus::kOk, CellConfig{}, {}};
    parry::ErrorText error;
    r.status = parry::load_cell_config(path.c_str(), r.cell, error);
    r.message = error.c_str();
    std::remove(path.c_str());
    return r;
}

TEST(PerceptionConfig, AbsentSectionGivesTheDefaults) {
    const Loaded r = load_with("");
    ASSERT_EQ(r.status, ConfigStatus::kOk) << r.message;
    const parry::PerceptionConfig defaults;
    EXPECT_EQ(r.cell.perception.gauss_newton_iterations, defaults.gauss_newton_iterations);
    EXPECT_EQ(r.cell.perception.robust_loss, defaults.robust_loss);
    EXPECT_EQ(r.cell.perception.commit_probability, defaults.commit_probability);
    EXPECT_TRUE(r.cell.perception.drag);
    EXPECT_TRUE(r.cell.perception.commit_covers);
    EXPECT_EQ(r.cell.perception.mode, parry::InterceptMode::kCommitOnce);
    EXPECT_EQ(r.cell.perception.reaim_threshold, defaults.reaim_threshold);
}

TEST(PerceptionConfig, EveryKeyIsRead) {
    const Loaded r = load_with(
        "[perception]\ngauss_newton_iterations = 5\nintegrator_steps = 2\nprediction_step = 0.002\n"
        "prediction_horizon = 2.5\nrobust_loss = \"huber\"\nrobust_scale = 2.5\ncommit_probability = 0.8\n"
        "deadline_margin = 0.07\nmin_observations = 9\ndrag = false\ndrag_prior = 0.03\ndrag_prior_sigma = 0\n"
        "commit_covers = false\nmode = \"continuous\"\nreaim_threshold = 0.05\n");
    ASSERT_EQ(r.status, ConfigStatus::kOk) << r.message;
    const parry::PerceptionConfig& p = r.cell.perception;
    EXPECT_EQ(p.gauss_newton_iterations, 5);
    EXPECT_EQ(p.integrator_steps, 2);
    EXPECT_EQ(p.prediction_step, 0.002);
    EXPECT_EQ(p.prediction_horizon, 2.5);
    EXPECT_EQ(p.robust_loss, parry::RobustLoss::kHuber);
    EXPECT_EQ(p.robust_scale, 2.5);
    EXPECT_EQ(p.commit_probability, 0.8);
    EXPECT_EQ(p.deadline_margin, 0.07);
    EXPECT_EQ(p.min_observations, 9);
    EXPECT_FALSE(p.drag);
    EXPECT_EQ(p.drag_prior, 0.03);
    EXPECT_EQ(p.drag_prior_sigma, 0.0);
    EXPECT_FALSE(p.commit_covers);
    EXPECT_EQ(p.mode, parry::InterceptMode::kContinuous);
    EXPECT_EQ(p.reaim_threshold, 0.05);
    // Online settings: the table built for the cell stays valid.
    const Loaded plain = load_with("");
    EXPECT_EQ(parry::cell_hash(plain.cell, nullptr, 0), parry::cell_hash(r.cell, nullptr, 0));
}

TEST(PerceptionConfig, BadValuesAreRejectedNamingTheKey) {
    struct Case {
        const char* line;
        ConfigStatus status;
        const char* key;
    };
    const Case cases[] = {
        {"gauss_newton_iterations = 0", ConfigStatus::kOutOfRange, "perception.gauss_newton_iterations"},
        {"gauss_newton_iterations = 21", ConfigStatus::kOutOfRange, "perception.gauss_newton_iterations"},
        {"gauss_newton_iterations = 2.5", ConfigStatus::kWrongType, "perception.gauss_newton_iterations"},
        {"integrator_steps = 0", ConfigStatus::kOutOfRange, "perception.integrator_steps"},
        {"prediction_step = 0", ConfigStatus::kOutOfRange, "perception.prediction_step"},
        {"prediction_horizon = 6", ConfigStatus::kOutOfRange, "perception.prediction_horizon"},
        {"robust_loss = \"l2\"", ConfigStatus::kOutOfRange, "perception.robust_loss"},
        {"robust_loss = 1", ConfigStatus::kWrongType, "perception.robust_loss"},
        {"robust_scale = 0.1", ConfigStatus::kOutOfRange, "perception.robust_scale"},
        {"commit_probability = 0", ConfigStatus::kOutOfRange, "perception.commit_probability"},
        {"commit_probability = 1.5", ConfigStatus::kOutOfRange, "perception.commit_probability"},
        {"deadline_margin = -0.01", ConfigStatus::kOutOfRange, "perception.deadline_margin"},
        {"min_observations = 2", ConfigStatus::kOutOfRange, "perception.min_observations"},
        {"min_observations = 129", ConfigStatus::kOutOfRange, "perception.min_observations"},
        {"drag = 1", ConfigStatus::kWrongType, "perception.drag"},
        {"drag_prior = -0.1", ConfigStatus::kOutOfRange, "perception.drag_prior"},
        {"drag_prior_sigma = nan", ConfigStatus::kOutOfRange, "perception.drag_prior_sigma"},
        {"prediction_step = 0.05\nprediction_horizon = 0.04", ConfigStatus::kInconsistent,
         "perception.prediction_step"},
        {"mode = \"eager\"", ConfigStatus::kOutOfRange, "perception.mode"},
        {"mode = 1", ConfigStatus::kWrongType, "perception.mode"},
        {"reaim_threshold = 0", ConfigStatus::kOutOfRange, "perception.reaim_threshold"},
        {"gauss_newton_iteration = 3", ConfigStatus::kUnknownKey, "perception.gauss_newton_iteration"},
    };
    for (const Case& c : cases) {
        const Loaded r = load_with(std::string("[perception]\n") + c.line);
        EXPECT_EQ(r.status, c.status) << c.line << ": " << r.message;
        EXPECT_NE(r.message.find(c.key), std::string::npos) << c.line << ": " << r.message;
        EXPECT_NE(r.message.find("(line "), std::string::npos) << c.line << ": " << r.message;
    }
    const Loaded not_a_table = load_with("", "perception = 3");
    EXPECT_EQ(not_a_table.status, ConfigStatus::kWrongType) << not_a_table.message;
}

}  // namespace
