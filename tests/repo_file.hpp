#pragma once
// Tests and benchmarks open the project's own files (cells, URDFs) by their path in the
// repository, whether they run from the repository root (make test) or from the build tree.
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

namespace parry::testing {

inline std::string repo_file(const std::string& relative) {
    std::vector<std::filesystem::path> starts = {std::filesystem::current_path()};
    std::error_code ignored;
    const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ignored);
    if (!exe.empty()) starts.push_back(exe.parent_path());
    for (std::filesystem::path dir : starts) {
        for (; !dir.empty(); dir = dir.parent_path()) {
            if (std::filesystem::exists(dir / relative)) return (dir / relative).string();
            if (dir == dir.parent_path()) break;
        }
    }
    return relative;
}

}  // namespace parry::testing
