// parryd's allocation counter (src/daemon/alloc_guard.inc: malloc and friends interposed) for a
// test binary that proves code allocates nothing in its loop: the Makefile links this object into
// the tests that need it (ALLOC_COUNTING_TESTS), which then use daemon/alloc_guard.hpp.
#include "daemon/alloc_guard.inc"
