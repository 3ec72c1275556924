#!/bin/sh
# The main job on the simulated cell (`make demo`): parryd and parry-sim as real processes on
# loopback, run and reported by `parry-bench e2e` (tools/bench/e2e_bench.hpp), the same tool and
# report as the larger evaluations. parry-sim is the robot controller over EGM/UDP, the launcher
# and the stereo camera: it renders each frame into the camera shared memory, where parryd's
# perception thread detects the ball, fits its flight and commits a tunnel (throws the camera
# cannot see at launch are drawn again: --any-launch keeps them). PERCEPTION=oracle instead
# feeds parryd parry-sim's predicted path of each throw through the observation FIFO, 82.9 ms
# late (the paper's perception time), to separate planning from perception.
# Usage: board/sim/demo.sh BUILD_DIR CELL TABLE THROWS PROTOCOL SEED [camera|oracle] [e2e options...]
set -eu
build=$1 cell=$2 table=$3 throws=$4 protocol=$5 seed=$6 perception=${7:-camera}
[ $# -ge 7 ] && shift 7 || shift $#
exec "$build/parry-bench" e2e --build "$build" --cell "$cell" --table "$table" --throws "$throws" \
    --protocol "$protocol" --seed "$seed" --perception "$perception" --report "$build/demo" "$@"
