// parry-flash: install a validated table into the controller's A/B slot directory.
//
//   parry-flash FILE --to DIR [--cell-hash HEX] [--public-key PUBLIC.pem]
//   parry-flash FILE --to HOST:DIR [--cell-hash HEX] [--public-key PUBLIC.pem]   (through ssh/scp)
//
// The table is validated first (every check of include/parry/table_loader.hpp; its cell hash
// too when --cell-hash is given; shard files are refused; with --public-key its signature FILE.sig
// must verify, include/parry/table_signature.hpp). It then goes into the slot that is
// not in use, is verified on disk, and only then does `active` switch to it; the previous
// table stays in the other slot as the controller's fallback. tables/FORMAT.md lists the steps.
//
// TEST ONLY: PARRY_FLASH_CRASH_AFTER=<step name or number> (tools/flash/slot_install.hpp)
// kills the process with SIGKILL at that step of a local install.
#include <cstdio>
#include <cstdlib>
#include <string>

#include "parry/command_line.hpp"
#include "slot_install.hpp"

namespace {

void usage(std::FILE* out) {
    std::fprintf(out,
                 "usage: parry-flash FILE --to DIR [--cell-hash HEX] [--public-key PUBLIC.pem]\n"
                 "       parry-flash FILE --to HOST:DIR [--cell-hash HEX] [--public-key PUBLIC.pem]\n"
                 "Validates FILE and installs it into the inactive slot of the slot directory\n"
                 "(slot-a.parry / slot-b.parry / active), keeping the previous table as fallback.\n"
                 "FILE.sig, if present, is installed with it; --public-key requires it to verify.\n"
                 "A local DIR containing ':' can be written as ./DIR.\n");
}

}  // namespace

int main(int argc, char** argv) {
    parry::LongOptions long_options(argc, argv);
    if (!long_options.apply(argc, argv, "parry-flash")) return 2;
    std::string file;
    std::string target;
    parry::InstallOptions options;
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        if (arg == "-h" || arg == "--help") {
            usage(stdout);
            return 0;
        }
        if (arg == "--to" && i + 1 < argc) {
            target = argv[++i];
        } else if (arg == "--cell-hash" && i + 1 < argc) {
            const std::string hex = argv[++i];
            char* end = nullptr;
            const unsigned long long value = std::strtoull(hex.c_str(), &end, 16);
            if (hex.empty() || end == nullptr || *end != '\0' || hex.size() > 18) {
                std::fprintf(stderr, "parry-flash: --cell-hash %s: not a hexadecimal 64-bit value\n", hex.c_str());
                return 2;
            }
            options.cell_hash = value;
        } else if (arg == "--public-key" && i + 1 < argc) {
            options.public_key_path = argv[++i];
        } else if (!arg.empty() && arg[0] == '-') {
            std::fprintf(stderr, "parry-flash: unknown option %s\n", arg.c_str());
            usage(stderr);
            return 2;
        } else if (file.empty()) {
            file = arg;
        } else {
            std::fprintf(stderr, "parry-flash: unexpected argument %s\n", arg.c_str());
            usage(stderr);
            return 2;
        }
    }
    if (file.empty() || target.empty()) {
        usage(stderr);
        return 2;
    }
    if (const char* crash = std::getenv("PARRY_FLASH_CRASH_AFTER"); crash != nullptr && crash[0] != '\0') {
        options.crash_after = parry::parse_flash_step(crash);
        if (!options.crash_after) {
            std::fprintf(stderr, "parry-flash: PARRY_FLASH_CRASH_AFTER=%s: unknown step\n", crash);
            return 2;
        }
    }

    const parry::InstallLog log = [](const std::string& line) {
        std::printf("parry-flash: %s\n", line.c_str());
        std::fflush(stdout);
    };
    std::string error;
    std::string host;
    std::string dir;
    bool ok = false;
    if (parry::split_remote_target(target, host, dir)) {
        ok = parry::install_remote(file, host, dir, options, log, error);
    } else {
        ok = parry::install_local(file, target, options, log, error);
    }
    if (!ok) {
        std::fprintf(stderr, "parry-flash: error: %s\n", error.c_str());
        return 1;
    }
    std::printf("parry-flash: done\n");
    return 0;
}
