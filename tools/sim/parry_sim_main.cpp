// parry-sim: the simulated cell's tools, one subcommand each. To add one, write its function
// (int name_command(int argc, char** argv), argv[0] = the subcommand's name) in its own file and
// add a row to kCommands.
#include <cstdio>
#include <cstring>

#include "parry/command_line.hpp"
#include "sim/camera_command.hpp"
#include "sim/sim_commands.hpp"

namespace {

struct Command {
    const char* name;
    int (*run)(int argc, char** argv);
    const char* summary;
};

constexpr Command kCommands[] = {
    {"run", parry::sim::run_command, "throws balls at the simulated cell, acting as the robot controller over EGM"},
    {"camera", parry::sim::camera_command, "render a simulated throw with the stereo camera (recording / shm)"},
    {"render", parry::sim::render_command, "renders one picture of the scene headless (PNG)"},
};

void usage(std::FILE* out) {
    std::fprintf(out, "usage: parry-sim COMMAND [options]   (parry-sim COMMAND --help for its options)\n");
    for (const Command& c : kCommands) std::fprintf(out, "  %-10s %s\n", c.name, c.summary);
}

}  // namespace

int main(int argc, char** argv) {
    parry::LongOptions long_options(argc, argv);
    if (!long_options.apply(argc, argv, "parry-sim")) return 2;
    if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
        usage(argc < 2 ? stderr : stdout);
        return argc < 2 ? 2 : 0;
    }
    for (const Command& c : kCommands) {
        if (std::strcmp(argv[1], c.name) == 0) return c.run(argc - 1, argv + 1);
    }
    std::fprintf(stderr, "parry-sim: unknown command %s\n", argv[1]);
    usage(stderr);
    return 2;
}
