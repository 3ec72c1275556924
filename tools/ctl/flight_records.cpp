#include "ctl/flight_records.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "parry/crc32c.hpp"

namespace parry::ctl {

const char* record_state_name(RecordState state) {
    switch (state) {
        case RecordState::kComplete: return "complete";
        case RecordState::kPartial: return "partial";
        case RecordState::kCorrupt: return "corrupt";
    }
    return "?";
}

RecordCheck check_flight_record(const std::string& path) {
    RecordCheck c;
    c.name = std::filesystem::path(path).filename().string();
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        c.why = "cannot be read";
        return c;
    }
    std::ostringstream text;
    text << in.rdbuf();
    const std::string bytes = text.str();
    if (bytes.rfind("parryd flight record, intercept ", 0) != 0) {
        c.why = "does not start with the flight record header";
        return c;
    }
    // Where the trailer would start: the last full line.
    const std::size_t body_end = bytes.empty() || bytes.back() != '\n' ? bytes.rfind('\n') + 1 : bytes.size();
    std::size_t last_start = body_end >= 2 ? bytes.rfind('\n', body_end - 2) : std::string::npos;
    last_start = last_start == std::string::npos ? 0 : last_start + 1;
    const std::string last = bytes.substr(last_start, body_end - last_start);
    const auto count_lines = [&](std::size_t end) {
        c.lines = static_cast<std::uint64_t>(std::count(bytes.begin(), bytes.begin() + static_cast<long>(end), '\n'));
        std::istringstream s(bytes.substr(0, end));
        for (std::string line; std::getline(s, line);) {
            if (line.rfind("setpoint ", 0) == 0) ++c.setpoints;
            if (line.rfind("outcome ", 0) == 0) c.outcome = line.substr(8);
        }
    };
    unsigned long long lines = 0;
    unsigned crc = 0;
    char newline = 0;
    if (std::sscanf(last.c_str(), "end lines %llu crc32c %8x%c", &lines, &crc, &newline) != 3 || newline != '\n') {
        count_lines(body_end);
        c.state = RecordState::kPartial;
        c.why = body_end < bytes.size() ? "no trailer; the last line is cut" : "no trailer";
        return c;
    }
    count_lines(last_start);
    const std::uint32_t actual =
        crc32c_final(crc32c_update(kCrc32cInit, reinterpret_cast<const unsigned char*>(bytes.data()), last_start));
    if (body_end != bytes.size()) {
        c.why = "bytes after the trailer";
    } else if (lines != c.lines) {
        c.why = "the trailer counts " + std::to_string(lines) + " lines, the record has " + std::to_string(c.lines);
    } else if (actual != crc) {
        char why[80];
        std::snprintf(why, sizeof why, "CRC-32C %08x, the trailer says %08x", static_cast<unsigned>(actual), crc);
        c.why = why;
    } else {
        c.state = RecordState::kComplete;
    }
    return c;
}

bool check_flight_records(const std::string& dir, std::vector<RecordCheck>& out, std::string& error) {
    std::error_code ec;
    std::vector<std::string> names;
    for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
        const std::string name = e.path().filename().string();
        if (name.rfind("intercept-", 0) == 0 && name.size() > 4 && name.substr(name.size() - 4) == ".txt") {
            names.push_back(name);
        }
    }
    if (ec) {
        error = dir + ": " + ec.message();
        return false;
    }
    std::sort(names.begin(), names.end());
    out.clear();
    for (const std::string& name : names) out.push_back(check_flight_record(dir + "/" + name));
    return true;
}

}  // namespace parry::ctl
