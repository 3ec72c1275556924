#pragma once
// parryd's numbered output files (flight records DIR/intercept-NNNN.txt, track recordings
// DIR/track-NNNN.rec) continue after the highest number already in their directory, so a
// restart never overwrites what an earlier run wrote. Init time only (opendir allocates).
#include <cstdint>

namespace parry::daemon {

// The highest N of the files DIR/<prefix>N<suffix>, N decimal; 0 when there is none or DIR
// cannot be read.
[[nodiscard]] std::uint64_t highest_numbered_file(const char* dir, const char* prefix, const char* suffix);

}  // namespace parry::daemon
