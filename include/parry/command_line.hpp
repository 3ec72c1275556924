#pragma once
// The GNU long-option form on every command line: `--opt=value` becomes `--opt` `value` before a
// program reads its arguments, so each parser handles one form only. The value is split off in
// place (the '=' becomes the end of the option's name; main's argv strings are writable) and the
// argument vector rebuilt in a fixed array: no allocation, usable in parryd's init. A value may
// start with '-' (`--v0=-9,0,1`); only arguments that begin with "--" and hold an '=' are split,
// and "--" ends the options (what follows is passed on untouched).

namespace parry {

class LongOptions {
public:
    static constexpr int kCapacity = 256;  // arguments after splitting, argv[0] included

    LongOptions(int argc, char** argv);

    // Points argc/argv at the split arguments; false (with a message naming `program` on stderr)
    // when they do not fit kCapacity: the program refuses its command line.
    [[nodiscard]] bool apply(int& argc, char**& argv, const char* program);

private:
    bool push(char* arg);
    char* args_[kCapacity + 1] = {};
    int count_ = 0;
    bool ok_ = true;
};

}  // namespace parry
