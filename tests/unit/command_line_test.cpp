// The GNU long-option form (include/parry/command_line.hpp): `--opt=value` splits into two
// arguments wherever it stands, a value may be negative or hold '=', and nothing else changes:
// single-dash options, positional arguments, a bare "--" and everything after it.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "parry/command_line.hpp"

namespace {

std::vector<std::string> split(std::vector<std::string> in, bool* ok = nullptr) {
    std::vector<char*> argv;
    for (std::string& s : in) argv.push_back(s.data());
    argv.push_back(nullptr);
    int argc = static_cast<int>(in.size());
    char** args = argv.data();
    parry::LongOptions options(argc, args);
    const bool applied = options.apply(argc, args, "test");
    if (ok != nullptr) *ok = applied;
    std::vector<std::string> out;
    for (int i = 0; i < argc; ++i) out.emplace_back(args[i]);
    if (applied) {
        EXPECT_EQ(args[argc], nullptr);
    }
    return out;
}

using V = std::vector<std::string>;

TEST(LongOptions, SplitsTheGnuFormAndLeavesTheRest) {
    EXPECT_EQ(split({"parry-table", "query", "t.parry", "--v0=-9,0,1", "--p0", "-1,2,3", "--frame=world"}),
              (V{"parry-table", "query", "t.parry", "--v0", "-9,0,1", "--p0", "-1,2,3", "--frame", "world"}));
    EXPECT_EQ(split({"p", "--key=a=b", "--empty="}), (V{"p", "--key", "a=b", "--empty", ""}));
    EXPECT_EQ(split({"p", "-o=x", "x=y", "--=z", "--flag"}), (V{"p", "-o=x", "x=y", "--=z", "--flag"}));
    EXPECT_EQ(split({"p", "--a=1", "--", "--b=2"}), (V{"p", "--a", "1", "--", "--b=2"}));
    EXPECT_EQ(split({"--program=name"}), (V{"--program=name"}));  // argv[0] is the program, not an option
}

TEST(LongOptions, RefusesMoreArgumentsThanItHolds) {
    V many(1, "p");
    for (int i = 0; i < parry::LongOptions::kCapacity - 1; ++i) many.push_back("x");
    bool ok = false;
    EXPECT_EQ(split(many, &ok).size(), many.size());
    EXPECT_TRUE(ok);
    many.back() = "--x=1";  // one more after the split
    (void)split(many, &ok);
    EXPECT_FALSE(ok);
}

}  // namespace
