#pragma once
// Reads parryd's flight records (DIR/intercept-NNNN.txt, src/daemon/logger_module.hpp) and tells
// each one's state from its trailer line `end lines N crc32c X`:
//   complete  the trailer is the last line and matches (N lines before it, X their CRC-32C);
//   partial   no trailer: parryd stopped (was killed) while writing it; every full line is kept;
//   corrupt   a trailer that does not match, bytes after it, or not a flight record at all.
// Host code.
#include <cstdint>
#include <string>
#include <vector>

namespace parry::ctl {

enum class RecordState { kComplete, kPartial, kCorrupt };
[[nodiscard]] const char* record_state_name(RecordState state);

struct RecordCheck {
    std::string name;  // file name inside the directory
    RecordState state = RecordState::kCorrupt;
    std::uint64_t lines = 0;  // full lines before the trailer (or in the partial file)
    std::uint64_t setpoints = 0;
    std::string outcome;  // the outcome line's words, "" if none
    std::string why;      // what is wrong, for partial and corrupt
};

[[nodiscard]] RecordCheck check_flight_record(const std::string& path);
// Every intercept-*.txt in `dir`, by name. False with `error` if the directory cannot be read.
[[nodiscard]] bool check_flight_records(const std::string& dir, std::vector<RecordCheck>& out, std::string& error);

}  // namespace parry::ctl
