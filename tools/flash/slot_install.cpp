#include "slot_install.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "parry/table_loader.hpp"
#include "parry/table_signature.hpp"

namespace parry {

namespace {

constexpr std::array<const char*, kFlashStepCount> kStepNames = {
    "mid-tmp-write", "after-tmp-write",  "after-tmp-fsync",    "after-slot-rename",   "after-dir-fsync",
    "after-verify",  "after-active-tmp", "after-active-fsync", "after-active-rename", "after-final-dir-fsync",
};

std::string errno_text() { return std::strerror(errno); }

std::string hex64(std::uint64_t value) {
    char buffer[20];
    std::snprintf(buffer, sizeof buffer, "%016llx", static_cast<unsigned long long>(value));
    return buffer;
}

// TEST-ONLY crash hook: die here, now, without any cleanup, if this is the configured step.
void maybe_crash(const InstallOptions& options, FlashStep step) {
    if (options.crash_after != step) return;
    std::fprintf(stderr, "parry-flash: PARRY_FLASH_CRASH_AFTER=%s: killing myself (test hook)\n",
                 flash_step_name(step));
    std::fflush(stderr);
    std::raise(SIGKILL);
    ::_exit(137);
}

bool write_all(int fd, const unsigned char* data, std::size_t size) {
    std::size_t done = 0;
    while (done < size) {
        const ssize_t n = ::write(fd, data + done, size - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) return false;
        done += static_cast<std::size_t>(n);
    }
    return true;
}

bool fsync_dir(const std::string& dir, std::string& error) {
    const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0) {
        error = dir + ": cannot open directory to fsync: " + errno_text();
        return false;
    }
    if (::fsync(fd) != 0) {
        error = dir + ": fsync directory: " + errno_text();
        ::close(fd);
        return false;
    }
    ::close(fd);
    return true;
}

std::string parent_of(const std::string& path) {
    std::string p = path;
    while (p.size() > 1 && p.back() == '/') p.pop_back();
    const std::size_t slash = p.find_last_of('/');
    if (slash == std::string::npos) return ".";
    if (slash == 0) return "/";
    return p.substr(0, slash);
}

// mkdir -p, fsyncing the parent of every directory it creates (so the new entry is durable).
bool make_directories(const std::string& dir, const InstallLog& log, std::string& error) {
    struct stat st {};
    if (::stat(dir.c_str(), &st) == 0) {
        if (S_ISDIR(st.st_mode)) return true;
        error = dir + ": exists and is not a directory";
        return false;
    }
    if (errno != ENOENT) {
        error = dir + ": stat: " + errno_text();
        return false;
    }
    const std::string parent = parent_of(dir);
    if (parent != dir && !make_directories(parent, log, error)) return false;
    if (::mkdir(dir.c_str(), 0755) != 0 && errno != EEXIST) {
        error = dir + ": mkdir: " + errno_text();
        return false;
    }
    log("created directory " + dir);
    return fsync_dir(parent, error);
}

// Which crash hooks a write passes: the slot table's, `active`'s, or none (the signature).
enum class WriteHooks : std::uint8_t { kSlot, kActive, kNone };

void maybe_crash_at(const InstallOptions& options, WriteHooks hooks, FlashStep slot_step, FlashStep active_step) {
    if (hooks == WriteHooks::kSlot) maybe_crash(options, slot_step);
    if (hooks == WriteHooks::kActive) maybe_crash(options, active_step);
}

// Writes `size` bytes to `path` (truncating), passing the crash hooks `hooks` names. Leaves the
// file fsynced and closed on success.
bool write_file_synced(const std::string& path, const unsigned char* data, std::size_t size,
                       const InstallOptions& options, WriteHooks hooks, std::string& error) {
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) {
        error = path + ": cannot create: " + errno_text();
        return false;
    }
    const std::size_t half = hooks == WriteHooks::kSlot ? size / 2 : size;
    bool ok = write_all(fd, data, half);
    if (ok && hooks == WriteHooks::kSlot) maybe_crash(options, FlashStep::kMidTmpWrite);
    ok = ok && write_all(fd, data + half, size - half);
    if (!ok) {
        error = path + ": write: " + errno_text();
        ::close(fd);
        return false;
    }
    maybe_crash_at(options, hooks, FlashStep::kAfterTmpWrite, FlashStep::kAfterActiveTmp);
    if (::fsync(fd) != 0) {
        error = path + ": fsync: " + errno_text();
        ::close(fd);
        return false;
    }
    if (::close(fd) != 0) {
        error = path + ": close: " + errno_text();
        return false;
    }
    maybe_crash_at(options, hooks, FlashStep::kAfterTmpFsync, FlashStep::kAfterActiveFsync);
    return true;
}

bool rename_file(const std::string& from, const std::string& to, std::string& error) {
    if (::rename(from.c_str(), to.c_str()) != 0) {
        error = from + " -> " + to + ": rename: " + errno_text();
        return false;
    }
    return true;
}

HashCheck hash_check_of(const InstallOptions& options) {
    return options.cell_hash.has_value() ? HashCheck::kVerify : HashCheck::kSkip;
}

// The table to install, validated (and authenticated with --public-key), with its signature
// file's bytes when FILE.sig exists.
struct Source {
    TableView view;
    TablePublicKey key;
    std::optional<std::string> signature;
    [[nodiscard]] const TableAuthenticator* authenticator() const { return key.loaded() ? &key : nullptr; }
};

bool read_signature_file(const std::string& path, std::optional<std::string>& signature, std::string& error) {
    char text[kSignatureFileBytes + 1];
    const long got = detail::read_small_file(path.c_str(), text, sizeof text);
    if (got < 0 && errno == ENOENT) return true;
    unsigned char parsed[kEd25519SignatureBytes];
    if (got < 0 || !parse_signature_file(text, static_cast<std::size_t>(got), parsed)) {
        error =
            "refusing to flash: " + path + (got < 0 ? ": cannot read: " + errno_text() : ": malformed signature file");
        return false;
    }
    signature = std::string(text, static_cast<std::size_t>(got));
    return true;
}

bool validate_source(const std::string& file, const InstallOptions& options, Source& source, const InstallLog& log,
                     std::string& error) {
    ErrorText text;
    if (!options.public_key_path.empty() && !source.key.load(options.public_key_path.c_str(), text)) {
        error = std::string("--public-key: ") + text.c_str();
        return false;
    }
    const LoadStatus status =
        source.view.open(file.c_str(), options.cell_hash.value_or(0), text, hash_check_of(options),
                         ShardPolicy::kRequireComplete, source.authenticator());
    if (status != LoadStatus::kOk) {
        error = std::string("refusing to flash: ") + text.c_str() + " [" + load_status_name(status) + "]";
        return false;
    }
    if (!read_signature_file(file + kSignatureSuffix, source.signature, error)) return false;
    const TableView& view = source.view;
    const table::TableHeader& h = view.header();
    const char* signature_note = source.authenticator() != nullptr ? ", signature verified"
                                 : source.signature                ? ", signed (signature not checked)"
                                                                   : ", unsigned";
    log("validated " + file + ": " + std::to_string(view.size()) + " bytes, cell hash " + hex64(h.cell_hash) +
        (options.cell_hash ? " (matches --cell-hash)" : " (not checked)") + ", " +
        std::to_string(view.trajectory_count()) + " trajectories, " + std::to_string(view.tunnel_count()) +
        " tunnels, built by \"" + std::string(h.tool_version, strnlen(h.tool_version, sizeof h.tool_version)) + "\"" +
        signature_note);
    return true;
}

// Run argv (argv[0] looked up in PATH) with stdin from `stdin_path` (or inherited if empty);
// returns the exit status, or -1 if it could not run.
int run_command(const std::vector<std::string>& args, const std::string& stdin_path) {
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    std::fflush(stdout);
    std::fflush(stderr);
    const pid_t pid = ::fork();
    if (pid < 0) return -1;
    if (pid == 0) {
        if (!stdin_path.empty()) {
            const int fd = ::open(stdin_path.c_str(), O_RDONLY);
            if (fd < 0 || ::dup2(fd, 0) < 0) ::_exit(126);
            ::close(fd);
        }
        ::execvp(argv[0], argv.data());
        ::_exit(127);
    }
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0) {
        if (errno != EINTR) return -1;
    }
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

std::string quote(const std::string& s) { return "'" + s + "'"; }  // callers allow no quote chars

// The remote half of install_remote. Arguments: DIR CKSUM SIZE UPLOAD SIGNATURE_UPLOAD (or -).
constexpr const char* kRemoteScript = R"SH(set -eu
dir=$1; want_sum=$2; want_size=$3; upload=$4; signature=$5
cd "$dir"
matches() { set -- $(cksum < "$1"); [ "$1" = "$want_sum" ] && [ "$2" = "$want_size" ]; }
sync_path() { sync "$1" 2>/dev/null || sync; }
if ! matches "$upload"; then rm -f "$upload"; echo "remote: $dir/$upload: upload corrupted (cksum differs)" >&2; exit 3; fi
slot=
if [ -f active ] && [ "$(($(wc -c < active)))" -eq 2 ]; then
  case "$(cat active)" in a) slot=b ;; b) slot=a ;; esac
fi
if [ -z "$slot" ]; then
  if [ -f slot-a.parry ]; then slot=b; else slot=a; fi
  echo "remote: $dir/active missing or garbage; installing into slot $slot"
fi
if [ "$signature" = - ]; then rm -f "slot-$slot.parry.sig"; else mv -f "$signature" "slot-$slot.parry.sig"; fi
mv -f "$upload" "slot-$slot.parry.tmp"
sync_path "slot-$slot.parry.tmp"
mv -f "slot-$slot.parry.tmp" "slot-$slot.parry"
sync_path .
if ! matches "slot-$slot.parry"; then echo "remote: $dir/slot-$slot.parry: installed copy differs (cksum); active unchanged" >&2; exit 4; fi
printf '%s\n' "$slot" > active.tmp
sync_path active.tmp
mv -f active.tmp active
sync_path .
echo "remote: installed $dir/slot-$slot.parry and set active to $slot"
)SH";

}  // namespace

const char* flash_step_name(FlashStep step) {
    const int i = static_cast<int>(step);
    return (i >= 1 && i <= kFlashStepCount) ? kStepNames[static_cast<std::size_t>(i - 1)] : "?";
}

std::optional<FlashStep> parse_flash_step(const std::string& text) {
    for (int i = 1; i <= kFlashStepCount; ++i) {
        if (text == kStepNames[static_cast<std::size_t>(i - 1)] || text == std::to_string(i)) {
            return static_cast<FlashStep>(i);
        }
    }
    return std::nullopt;
}

std::uint32_t posix_cksum(const unsigned char* data, std::size_t size) {
    static const std::array<std::uint32_t, 256> table = [] {
        std::array<std::uint32_t, 256> t{};
        for (std::uint32_t i = 0; i < 256; ++i) {
            std::uint32_t c = i << 24;
            for (int bit = 0; bit < 8; ++bit) c = (c & 0x80000000u) != 0 ? (c << 1) ^ 0x04C11DB7u : c << 1;
            t[i] = c;
        }
        return t;
    }();
    std::uint32_t crc = 0;
    auto feed = [&](unsigned char byte) { crc = (crc << 8) ^ table[((crc >> 24) ^ byte) & 0xFFu]; };
    for (std::size_t i = 0; i < size; ++i) feed(data[i]);
    for (std::uint64_t n = size; n != 0; n >>= 8) feed(static_cast<unsigned char>(n & 0xFFu));
    return ~crc;
}

bool split_remote_target(const std::string& target, std::string& host, std::string& dir) {
    const std::size_t colon = target.find(':');
    if (colon == std::string::npos || colon == 0) return false;
    if (target.find('/') < colon) return false;  // "./a:b", "/x:y" are local paths
    host = target.substr(0, colon);
    dir = target.substr(colon + 1);
    if (dir.empty()) dir = ".";
    return true;
}

bool install_local(const std::string& file, const std::string& dir, const InstallOptions& options,
                   const InstallLog& log, std::string& error) {
    Source source;
    if (!validate_source(file, options, source, log, error)) return false;
    if (!make_directories(dir, log, error)) return false;

    // The slot the controller would boot right now is kept; the other one is written.
    char in_use = '\0';
    {
        TableView current;
        ErrorText note;
        const LoadStatus status = open_active_slot(dir.c_str(), options.cell_hash.value_or(0), current, note, &in_use,
                                                   hash_check_of(options), source.authenticator());
        if (status == LoadStatus::kOk) {
            log(std::string("slot ") + in_use + " holds the table in use" +
                (note.empty() ? "" : std::string(" (") + note.c_str() + ")"));
        } else {
            log(std::string("no bootable table installed yet (") + note.c_str() + ")");
        }
    }
    const char slot = in_use == '\0' ? 'a' : other_slot(in_use);
    const std::string slot_path = dir + "/slot-" + slot + ".parry";
    const std::string slot_tmp = slot_path + ".tmp";
    const std::string active_path = dir + "/active";
    const std::string active_tmp = active_path + ".tmp";
    const std::string signature_path = slot_path + kSignatureSuffix;
    const std::string signature_tmp = signature_path + ".tmp";

    // 1b: the slot's signature first (the slot is not in use, so a crash between this and the
    // table's rename leaves a mismatched pair only in a slot that is refused when signatures are
    // required and ignored when not): the new one, or none, so a stale one never stays behind.
    if (source.signature) {
        const auto* bytes = reinterpret_cast<const unsigned char*>(source.signature->data());
        if (!write_file_synced(signature_tmp, bytes, source.signature->size(), options, WriteHooks::kNone, error) ||
            !rename_file(signature_tmp, signature_path, error)) {
            return false;
        }
        log("wrote " + signature_path + " (via " + signature_tmp + ", fsynced, renamed)");
    } else if (::unlink(signature_path.c_str()) == 0) {
        log("removed " + signature_path + " (the new table is unsigned)");
    } else if (errno != ENOENT) {
        error = signature_path + ": cannot remove the old signature: " + errno_text();
        return false;
    }

    // 1-3: the new table under a temporary name, durable before it gets its real name.
    const TableView& table = source.view;
    if (!write_file_synced(slot_tmp, table.data(), table.size(), options, WriteHooks::kSlot, error)) return false;
    // 4: atomic replace: slot-X.parry is the old file or the complete new one, never a mix.
    if (!rename_file(slot_tmp, slot_path, error)) return false;
    maybe_crash(options, FlashStep::kAfterSlotRename);
    // 5: make the rename itself durable before `active` may point at it.
    if (!fsync_dir(dir, error)) return false;
    maybe_crash(options, FlashStep::kAfterDirFsync);
    log("wrote " + slot_path + " (via " + slot_tmp + ", fsynced, renamed, directory fsynced)");

    // 6: read back what the disk holds, validate (and authenticate) it like the controller will,
    // compare bytes, the signature's too.
    {
        TableView installed;
        ErrorText text;
        const LoadStatus status =
            installed.open(slot_path.c_str(), options.cell_hash.value_or(0), text, hash_check_of(options),
                           ShardPolicy::kRequireComplete, source.authenticator());
        if (status != LoadStatus::kOk) {
            error = std::string("installed copy fails validation, active left unchanged: ") + text.c_str();
            return false;
        }
        if (installed.size() != table.size() || std::memcmp(installed.data(), table.data(), table.size()) != 0) {
            error = slot_path + ": installed copy differs from " + file + ", active left unchanged";
            return false;
        }
        std::optional<std::string> installed_signature;
        if (!read_signature_file(signature_path, installed_signature, error)) return false;
        if (installed_signature != source.signature) {
            error = signature_path + ": installed signature differs from " + file + kSignatureSuffix +
                    ", active left unchanged";
            return false;
        }
    }
    maybe_crash(options, FlashStep::kAfterVerify);
    log("verified " + slot_path + " (re-opened, validated" +
        (source.authenticator() != nullptr ? ", signature verified" : "") + ", byte-identical to " + file + ")");

    // 7-10: flip `active` the same way: temp file, fsync, atomic rename, directory fsync.
    const unsigned char text[2] = {static_cast<unsigned char>(slot), '\n'};
    if (!write_file_synced(active_tmp, text, sizeof text, options, WriteHooks::kActive, error)) return false;
    if (!rename_file(active_tmp, active_path, error)) return false;
    maybe_crash(options, FlashStep::kAfterActiveRename);
    if (!fsync_dir(dir, error)) return false;
    maybe_crash(options, FlashStep::kAfterFinalDirFsync);
    log(std::string("set ") + active_path + " to " + slot +
        (in_use != '\0' ? std::string("; previous table kept in slot ") + in_use + " as fallback"
                        : std::string("; no previous table")));
    return true;
}

bool install_remote(const std::string& file, const std::string& host, const std::string& dir,
                    const InstallOptions& options, const InstallLog& log, std::string& error) {
    constexpr const char* kSafe = "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789._/~+-";
    if (dir.empty() || dir.find_first_not_of(kSafe) != std::string::npos || dir.front() == '-') {
        error = host + ":" + dir + ": remote directory may only use [A-Za-z0-9._/~+-] and not start with '-'";
        return false;
    }
    if (host.empty() || host.front() == '-' || host.find_first_of(" '\"\\;|&$`") != std::string::npos) {
        error = "bad remote host \"" + host + "\"";
        return false;
    }
    if (options.crash_after.has_value()) {
        error = "PARRY_FLASH_CRASH_AFTER is only supported for local installs";
        return false;
    }
    Source source;
    if (!validate_source(file, options, source, log, error)) return false;
    const TableView& table = source.view;
    const std::uint32_t sum = posix_cksum(table.data(), table.size());
    const std::string upload = ".parry-flash-upload." + std::to_string(::getpid()) + ".tmp";

    // The script goes to ssh's stdin from a local temporary file.
    char script_path[] = "/tmp/parry-flash-remote.XXXXXX";
    const int fd = ::mkstemp(script_path);
    if (fd < 0) {
        error = std::string(script_path) + ": cannot create: " + errno_text();
        return false;
    }
    const bool wrote = write_all(fd, reinterpret_cast<const unsigned char*>(kRemoteScript), std::strlen(kRemoteScript));
    ::close(fd);
    struct Cleanup {
        const char* path;
        ~Cleanup() { ::unlink(path); }
    } cleanup{script_path};
    if (!wrote) {
        error = std::string(script_path) + ": write: " + errno_text();
        return false;
    }

    const std::vector<std::string> ssh = {"ssh", "-o", "BatchMode=yes", host};
    auto with = [&](std::vector<std::string> base, const std::string& command) {
        base.push_back(command);
        return base;
    };
    if (int rc = run_command(with(ssh, "mkdir -p -- " + quote(dir)), ""); rc != 0) {
        error = host + ":" + dir + ": ssh mkdir failed (exit " + std::to_string(rc) + ")";
        return false;
    }
    log("ensured " + host + ":" + dir + " exists");
    const std::string remote_upload = dir + "/" + upload;
    if (int rc = run_command({"scp", "-q", "-B", file, host + ":" + remote_upload}, ""); rc != 0) {
        error = file + " -> " + host + ":" + remote_upload + ": scp failed (exit " + std::to_string(rc) + ")";
        return false;
    }
    log("copied " + file + " to " + host + ":" + remote_upload + " (cksum " + std::to_string(sum) + ")");
    std::string signature_upload = "-";
    if (source.signature) {
        signature_upload = upload + kSignatureSuffix;
        const std::string signature_file = file + kSignatureSuffix;
        if (int rc = run_command({"scp", "-q", "-B", signature_file, host + ":" + dir + "/" + signature_upload}, "");
            rc != 0) {
            error = signature_file + " -> " + host + ":" + dir + "/" + signature_upload + ": scp failed (exit " +
                    std::to_string(rc) + ")";
            return false;
        }
        log("copied " + signature_file + " to " + host + ":" + dir + "/" + signature_upload);
    }
    const std::string command = "sh -s -- " + quote(dir) + " " + std::to_string(sum) + " " +
                                std::to_string(table.size()) + " " + quote(upload) + " " + quote(signature_upload);
    if (int rc = run_command(with(ssh, command), script_path); rc != 0) {
        error = host + ":" + dir + ": remote install script failed (exit " + std::to_string(rc) +
                "); the slot in use was not touched";
        return false;
    }
    log("remote install on " + host + ":" + dir + " done");
    return true;
}

}  // namespace parry
