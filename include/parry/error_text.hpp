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
    // "<file>: <message> (line N)", the one form in which every parser of the project names a
    // place in its input; line 0: the input as a whole.
    [[gnu::format(printf, 4, 0)]] void set_at(const char* file, unsigned line, const char* format, va_list args) {
        char message[kCapacity];
        std::vsnprintf(message, sizeof message, format, args);
        if (line > 0) {
            set("%s: %s (line %u)", file, message, line);
        } else {
            set("%s: %s", file, message);
        }
    }
    [[nodiscard]] bool empty() const { return text[0] == '\0'; }
    [[nodiscard]] const char* c_str() const { return text; }
};

}  // namespace parry
