#include "daemon/numbered_files.hpp"

#include <dirent.h>

#include <cstdlib>
#include <cstring>

namespace parry::daemon {

std::uint64_t highest_numbered_file(const char* dir, const char* prefix, const char* suffix) {
    DIR* d = ::opendir(dir);
    if (d == nullptr) return 0;
    const std::size_t prefix_length = std::strlen(prefix);
    std::uint64_t highest = 0;
    while (const dirent* e = ::readdir(d)) {
        if (std::strncmp(e->d_name, prefix, prefix_length) != 0) continue;
        const char* digits = e->d_name + prefix_length;
        if (*digits < '0' || *digits > '9') continue;
        char* rest = nullptr;
        const unsigned long long number = std::strtoull(digits, &rest, 10);
        if (std::strcmp(rest, suffix) == 0 && number > highest) highest = number;
    }
    ::closedir(d);
    return highest;
}

}  // namespace parry::daemon
