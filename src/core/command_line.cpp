// The GNU long-option split of include/parry/command_line.hpp.
#include "parry/command_line.hpp"

#include <cstdio>
#include <cstring>

namespace parry {

LongOptions::LongOptions(int argc, char** argv) {
    bool options = true;
    for (int i = 0; i < argc; ++i) {
        char* arg = argv[i];
        char* equals = nullptr;
        if (i > 0 && options) {
            if (std::strcmp(arg, "--") == 0)
                options = false;
            else if (arg[0] == '-' && arg[1] == '-')
                equals = std::strchr(arg, '=');
        }
        if (equals == nullptr || equals == arg + 2) {
            if (!push(arg)) return;
            continue;
        }
        *equals = '\0';
        if (!push(arg) || !push(equals + 1)) return;
    }
    args_[count_] = nullptr;
}

bool LongOptions::apply(int& argc, char**& argv, const char* program) {
    if (!ok_) {
        std::fprintf(stderr, "%s: more than %d arguments\n", program, kCapacity - 1);
        return false;
    }
    argc = count_;
    argv = args_;
    return true;
}

bool LongOptions::push(char* arg) {
    if (count_ >= kCapacity) {
        ok_ = false;
        return false;
    }
    args_[count_++] = arg;
    return true;
}

}  // namespace parry
