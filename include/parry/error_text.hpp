#pragma once
// A fixed-capacity error message: errors are values, and a value must not allocate.
#include <cstdarg>
#include <cstdio>

namespace parry {

struct ErrorText {
    static constexpr int kCapacity = 384;
    char text[kCapacity] = {};

    [[gnu::format(printf, 2, 3)]] void set(const char* format, ...) {
        va_list args;
        va_start(args, format);
        std::vsnprintf(text, sizeof text, format, args);
        va_end(args);
    }
    [[nodiscard]] bool empty() const { return text[0] == '\0'; }
    [[nodiscard]] const char* c_str() const { return text; }
};

}  // namespace parry
