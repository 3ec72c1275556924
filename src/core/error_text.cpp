// The fixed-capacity error message of include/parry/error_text.hpp.
#include "parry/error_text.hpp"

#include <cstdio>

namespace parry {

void ErrorText::set(const char* format, ...) {
    va_list args;
    va_start(args, format);
    std::vsnprintf(text, sizeof text, format, args);
    va_end(args);
}

void ErrorText::set_at(const char* file, unsigned line, const char* format, va_list args) {
    char message[kCapacity];
    std::vsnprintf(message, sizeof message, format, args);
    if (line > 0) {
        set("%s: %s (line %u)", file, message, line);
    } else {
        set("%s: %s", file, message);
    }
}

}  // namespace parry
