#!/bin/sh
# The block-rate guard: a seeded lock-step e2e run (parry-bench e2e: parry-sim and parryd as real
# processes, the tiny test cell, the sim protocol, the oracle path, 40 throws, seed 1) must
# reproduce the per-throw outcomes and fates in tests/integration/e2e_block_guard.expected exactly.
# Lock-step makes the run deterministic (sim_lockstep_determinism.sh), so any difference is a
# change in what parryd or the simulated cell does. A change meant to alter the outcomes rewrites
# the file (E2E_GUARD_UPDATE=1 sh tests/integration/e2e_block_guard.sh build) and says why in its
# commit; one that loses blocks by accident is caught here.
# Usage: tests/integration/e2e_block_guard.sh BUILD_DIR
build=${1:-build}
. tests/integration/lib/parryd_env.sh

expected=tests/integration/e2e_block_guard.expected
tiny_cell
rc=0
"$build/parry-bench" e2e --build "$build" --cell "$work/cell.toml" --table "$work/tiny.parry" --throws 40 \
    --protocol sim --seed 1 --perception oracle --lockstep --report "$work/run" >"$work/run.out" 2>&1 || rc=$?
cp "$work/run/parryd.log" "$work/parryd.err" 2>/dev/null  # what check prints on a failure
check "the lock-step run exits 0" test "$rc" -eq 0
grep -A1 'e2e summary' "$work/run.out" | tail -n 1
# index, outcome (the referee's), fate (where the throw was won or lost).
cut -d, -f1,4,5 "$work/run/e2e.csv" >"$work/outcomes.csv"
if [ -n "${E2E_GUARD_UPDATE:-}" ]; then
    cp "$work/outcomes.csv" "$expected"
    echo "wrote $expected"
fi
blocked=$(grep -c ',blocked,' "$work/outcomes.csv")
want=$(grep -c ',blocked,' "$expected")
check "every throw's outcome and fate as expected ($blocked blocked, expected $want of 40)" \
    sh -c "diff '$expected' '$work/outcomes.csv' || { cat '$work/run.out'; exit 1; }"
echo "$pass checks passed"
