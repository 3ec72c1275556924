#pragma once
// The parry-sim subcommands of this module (parry_sim_main.cpp dispatches to them). Each takes
// its arguments with argv[0] = its own name, and returns the process exit code.
namespace parry::sim {

int run_command(int argc, char** argv);
int render_command(int argc, char** argv);

}  // namespace parry::sim
