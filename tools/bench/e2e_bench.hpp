#pragma once
// parry-bench e2e: parryd against the simulated cell, end to end, as real processes (loopback
// UDP for EGM, shared memory for the camera, a FIFO for the oracle), the run `make demo` makes
// (board/sim/demo.sh calls this): starts parryd (--dev, --record), then parry-sim run, waits for
// the throws, stops parryd, and writes the report (e2e_report.hpp) into --report DIR:
// throws.csv, summary.txt and sim.txt (parry-sim), parryd.log/.out/-stats.txt and records/
// (parryd), e2e.csv and e2e.txt (the joined report), the charts and scene.png (parry-sim render of
// a blocked throw). parry-sim runs under SCHED_FIFO (chrt -f 60) when the host allows it.
//
//   --perception camera  parry-sim renders the live stereo camera into parryd's shm (default)
//   --perception oracle  parry-sim writes the predicted path to parryd's observation FIFO,
//                        --oracle-age late (default 0.0829 s, the paper's perception time)
//   --lockstep           lock-step, parryd on the simulator's clock (oracle only): deterministic
//   --position-only      the simulated controller drops parryd's speedRef feed-forward
//   --kinematic          parry-sim's kinematic arm instead of the physical one (MuJoCo dynamics)
//   --keep-faults        leave a parryd FAULT standing (by default the run clears it with
//                        parryctl clear-fault, as an operator would, and counts it)
//   --any-launch         camera path: also throws the camera cannot see at launch (the sim
//                        protocol's sides); by default such draws are drawn again (--in-view)
//   --intercept-mode M   parryd's --intercept-mode (commit-once | continuous; default: the cell's)
//   --volley K --interval S [--interval-jitter J]  passed on to parry-sim run: volleys of K balls
//                        (--throws then counts volleys), S s apart, each gap S + uniform[-J, J]
namespace parry::bench {

inline constexpr const char* kE2eBenchUsage =
    "e2e [--throws N] [--protocol sim|hardware] [--seed S] [--perception camera|oracle] [--position-only]\n"
    "                  [--kinematic] [--lockstep] [--any-launch] [--keep-faults] [--oracle-age S] [--report DIR] "
    "[--cell CELL.toml] [--table FILE]\n"
    "                  [--build DIR] [--intercept-mode commit-once|continuous]\n"
    "                  [--volley K --interval S [--interval-jitter J]]  (--throws N: N volleys of K balls)";

int run_e2e_bench(int argc, char** argv);

}  // namespace parry::bench
