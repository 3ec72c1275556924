#pragma once
// The allocation guard: parryd interposes malloc and friends (alloc_guard.inc, compiled into
// build/parryd's main only, and into the tests that count allocations through
// tests/support/count_allocations.cpp) and counts every allocation made by a thread that declared itself a loop
// thread after its init. The count must stay 0; parryctl status shows it, and parryd exits
// with status 3 at shutdown if it is not.
#include <cstdint>

namespace parry::daemon {

void alloc_guard_enter_loop();  // the calling thread's init is over: count from now on
[[nodiscard]] std::uint64_t alloc_guard_count();
[[nodiscard]] bool alloc_guard_active();  // the interposer is linked in

}  // namespace parry::daemon
