#pragma once
// Installing a table into an A/B slot directory (include/parry/table_loader.hpp,
// tables/FORMAT.md), locally or on a remote host through ssh/scp. The slot the controller
// would boot now is never written; `active` is flipped only after the new slot is on disk and
// verified, so a crash at any point leaves the old or the new table bootable.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

namespace parry {

// The points at which the TEST-ONLY hook PARRY_FLASH_CRASH_AFTER=<name or number> kills the
// process with SIGKILL (as if the power went or the tool was killed -9). Never set it in
// production: it exists so tests can prove every intermediate state is recoverable.
enum class FlashStep : int {
    kMidTmpWrite = 1,          // half of slot-X.parry.tmp written
    kAfterTmpWrite = 2,        // slot-X.parry.tmp fully written, not yet fsynced
    kAfterTmpFsync = 3,        // ... fsynced
    kAfterSlotRename = 4,      // renamed to slot-X.parry, directory not yet fsynced
    kAfterDirFsync = 5,        // directory fsynced
    kAfterVerify = 6,          // installed copy re-opened, validated and compared
    kAfterActiveTmp = 7,       // active.tmp written, not yet fsynced
    kAfterActiveFsync = 8,     // ... fsynced
    kAfterActiveRename = 9,    // renamed to active, directory not yet fsynced
    kAfterFinalDirFsync = 10,  // directory fsynced: the install is complete
};
inline constexpr int kFlashStepCount = 10;

[[nodiscard]] const char* flash_step_name(FlashStep step);
// Parses a step name ("after-verify") or number ("6"); nullopt if it is neither.
[[nodiscard]] std::optional<FlashStep> parse_flash_step(const std::string& text);

// Receives one line per step done, as it happens.
using InstallLog = std::function<void(const std::string&)>;

struct InstallOptions {
    std::optional<std::uint64_t> cell_hash;  // check the table's cell hash when given
    // The box's Ed25519 public key (PEM, include/parry/table_signature.hpp): when given, FILE
    // must carry a signature FILE.sig that verifies, or nothing is written. Either way a
    // FILE.sig next to FILE is installed with it as slot-X.parry.sig.
    std::string public_key_path;
    std::optional<FlashStep> crash_after;  // TEST ONLY, see FlashStep
};

// Every line says what was done; `error` names the file and the failed check.
[[nodiscard]] bool install_local(const std::string& file, const std::string& dir, const InstallOptions& options,
                                 const InstallLog& log, std::string& error);

// Copies `file` (and `file`.sig if there is one) to HOST:DIR/.parry-flash-upload.<pid>.tmp with
// scp, then runs the same atomic steps remotely with a small sh script fed to `ssh HOST sh -s`:
// check the upload's cksum, move the signature to slot-X.parry.sig (or remove a stale one),
// pick the slot `active` does not name (slot b if `active` is unusable and slot-a.parry
// exists, else a), rename into slot-X.parry.tmp, sync, rename to slot-X.parry, sync the
// directory, re-check the cksum, write active.tmp, sync, rename to active, sync. The remote
// host has no parry code, so it cannot re-validate the table; it checks the bytes instead.
// DIR must consist of [A-Za-z0-9._/~+-] only (it passes through the remote shell).
[[nodiscard]] bool install_remote(const std::string& file, const std::string& host, const std::string& dir,
                                  const InstallOptions& options, const InstallLog& log, std::string& error);

// "HOST:DIR" -> host and dir (HOST non-empty and without '/'); a plain DIR returns false.
[[nodiscard]] bool split_remote_target(const std::string& target, std::string& host, std::string& dir);

// POSIX cksum (CRC-32/CKSUM over the bytes, then the length), as printed by cksum(1).
[[nodiscard]] std::uint32_t posix_cksum(const unsigned char* data, std::size_t size);

}  // namespace parry
