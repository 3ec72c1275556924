// parry-sim: the simulated cell. One table of subcommands; each lives in its own file.
#include <cstdio>
#include <cstring>

#include "sim/sim_commands.hpp"

namespace {

struct Subcommand {
    const char* name;
    int (*run)(int argc, char** argv);
    const char* summary;
};

const Subcommand kSubcommands[] = {
    {"run", parry::sim::run_command, "throws balls at the simulated cell, acting as the robot controller over EGM"},
    {"render", parry::sim::render_command, "renders one picture of the scene headless (PNG)"},
};

void usage(FILE* out) {
    std::fprintf(out, "usage: parry-sim SUBCOMMAND [options]   (parry-sim SUBCOMMAND --help)\n");
    for (const Subcommand& s : kSubcommands) std::fprintf(out, "  %-8s %s\n", s.name, s.summary);
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
        usage(argc < 2 ? stderr : stdout);
        return argc < 2 ? 2 : 0;
    }
    for (const Subcommand& s : kSubcommands) {
        if (std::strcmp(argv[1], s.name) == 0) return s.run(argc - 2, argv + 2);
    }
    std::fprintf(stderr, "parry-sim: unknown subcommand '%s'\n", argv[1]);
    usage(stderr);
    return 2;
}
