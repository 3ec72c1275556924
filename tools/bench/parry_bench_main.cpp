// parry-bench: measurements that compare parry with the paper's baselines.
//
//   parry-bench planners [--throws N] [--protocol sim|hardware] [--seed S] [--out DIR] [--table FILE] [--cell
//   CELL.toml] parry-bench e2e [--throws N] [--protocol sim|hardware] [--seed S] [--perception camera|oracle] ...
//   (e2e_bench.hpp)
//
// A trivial dispatcher: each subcommand lives in its own files.
#include <cstdio>
#include <cstring>

#include "bench/e2e_bench.hpp"
#include "bench/planner_bench.hpp"
#include "parry/command_line.hpp"

namespace {

struct Subcommand {
    const char* name;
    int (*run)(int argc, char** argv);  // argv[0] is the subcommand
    const char* usage;
};

constexpr Subcommand kSubcommands[] = {
    {"planners", parry::bench::run_planner_bench, parry::bench::kPlannerBenchUsage},
    {"e2e", parry::bench::run_e2e_bench, parry::bench::kE2eBenchUsage},
};

int usage() {
    std::fprintf(stderr, "usage:\n");
    for (const Subcommand& s : kSubcommands) std::fprintf(stderr, "  parry-bench %s\n", s.usage);
    return 2;
}

}  // namespace

int main(int argc, char** argv) {
    parry::LongOptions long_options(argc, argv);
    if (!long_options.apply(argc, argv, "parry-bench")) return 2;
    if (argc < 2) return usage();
    for (const Subcommand& s : kSubcommands) {
        if (std::strcmp(argv[1], s.name) == 0) return s.run(argc - 1, argv + 1);
    }
    std::fprintf(stderr, "parry-bench: unknown subcommand '%s'\n", argv[1]);
    return usage();
}
