#pragma once
// A fixed-capacity error message: errors are values, and a value must not allocate.
#include <cstdarg>

namespace parry {

struct ErrorText {
    static constexpr int kCapacity = 384;
    char text[kCapacity] = {};

    [[gnu::format(printf, 2, 3)]] void set(const char* format, ...);
    // "<file>: <message> (line N)", the one form in which every parser of the project names a
    // place in its input; line 0: the input as a whole.
    [[gnu::format(printf, 4, 0)]] void set_at(const char* file, unsigned line, const char* format, va_list args);
    [[nodiscard]] bool empty() const { return text[0] == '\0'; }
    [[nodiscard]] const char* c_str() const { return text; }
};

}  // namespace parry
