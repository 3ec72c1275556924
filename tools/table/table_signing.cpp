#include "table/table_signing.hpp"

#include <fcntl.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>

#include "parry/table_signature.hpp"
#include "table/table_file.hpp"

namespace parry {

namespace {

struct KeyFree {
    void operator()(EVP_PKEY* key) const { EVP_PKEY_free(key); }
};
using KeyPtr = std::unique_ptr<EVP_PKEY, KeyFree>;

std::string openssl_error(const char* fallback) {
    char reason[128];
    return detail::openssl_reason(reason, sizeof reason, fallback);
}

// PEM of `key` (private or public) into a new file `path` with `mode`; refuses an existing file.
bool write_pem(const std::string& path, EVP_PKEY* key, bool private_key, mode_t mode, std::string& error) {
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, mode);
    if (fd < 0) {
        error = path + ": cannot create" + (errno == EEXIST ? " (exists; keygen never overwrites a key)" : "") + ": " +
                std::strerror(errno);
        return false;
    }
    // The umask may only have narrowed `mode`; make it exact (a private key must be 0600).
    std::FILE* file = ::fchmod(fd, mode) == 0 ? ::fdopen(fd, "w") : nullptr;
    if (file == nullptr) {
        error = path + ": " + std::strerror(errno);
        ::close(fd);
        return false;
    }
    const bool written = private_key ? PEM_write_PrivateKey(file, key, nullptr, nullptr, 0, nullptr, nullptr) == 1
                                     : PEM_write_PUBKEY(file, key) == 1;
    const bool flushed = std::fflush(file) == 0 && ::fsync(::fileno(file)) == 0;
    const bool closed = std::fclose(file) == 0;
    if (!written || !flushed || !closed) {
        error = path + ": write failed: " + (written ? std::strerror(errno) : openssl_error("PEM write"));
        return false;
    }
    return true;
}

}  // namespace

bool generate_signing_keys(const std::string& dir, std::string& private_path, std::string& public_path,
                           std::string& error) {
    if (::mkdir(dir.c_str(), 0700) != 0 && errno != EEXIST) {
        error = dir + ": mkdir: " + std::strerror(errno);
        return false;
    }
    private_path = dir + "/" + kSigningPrivateKeyName;
    public_path = dir + "/" + kSigningPublicKeyName;
    const KeyPtr key(EVP_PKEY_Q_keygen(nullptr, nullptr, "ED25519"));
    if (!key) {
        error = "Ed25519 key generation failed: " + openssl_error("EVP_PKEY_Q_keygen");
        return false;
    }
    if (::access(public_path.c_str(), F_OK) == 0) {
        error = public_path + ": exists; keygen never overwrites a key";
        return false;
    }
    if (!write_pem(private_path, key.get(), true, 0600, error)) return false;
    if (!write_pem(public_path, key.get(), false, 0644, error)) {
        ::unlink(private_path.c_str());  // half a pair is no use
        return false;
    }
    return true;
}

bool sign_table_file(const std::string& table_path, const std::string& private_key_path, std::string& signature_path,
                     std::string& error) {
    TableView view;
    ErrorText text;
    const LoadStatus status = view.open(table_path.c_str(), 0, text, HashCheck::kSkip, ShardPolicy::kRequireComplete);
    if (status != LoadStatus::kOk) {
        error = std::string("refusing to sign: ") + text.c_str() + " [" + load_status_name(status) + "]";
        return false;
    }
    std::FILE* file = std::fopen(private_key_path.c_str(), "r");
    if (file == nullptr) {
        error = private_key_path + ": cannot read the private key: " + std::strerror(errno);
        return false;
    }
    const KeyPtr key(PEM_read_PrivateKey(file, nullptr, nullptr, nullptr));
    std::fclose(file);
    if (!key) {
        error = private_key_path + ": not a PEM private key (" + openssl_error("no BEGIN PRIVATE KEY block") + ")";
        return false;
    }
    if (EVP_PKEY_get_base_id(key.get()) != EVP_PKEY_ED25519) {
        error = private_key_path + ": not an Ed25519 key";
        return false;
    }
    unsigned char signature[kEd25519SignatureBytes];
    std::size_t length = sizeof signature;
    EVP_MD_CTX* context = EVP_MD_CTX_new();
    const bool signed_ok =
        context != nullptr && EVP_DigestSignInit(context, nullptr, nullptr, nullptr, key.get()) == 1 &&
        EVP_DigestSign(context, signature, &length, view.data(), view.size()) == 1 && length == sizeof signature;
    EVP_MD_CTX_free(context);
    if (!signed_ok) {
        error = table_path + ": signing failed: " + openssl_error("EVP_DigestSign");
        return false;
    }
    char line[kSignatureFileBytes];
    format_signature_file(signature, line);
    signature_path = table_path + kSignatureSuffix;
    return write_file_atomically(signature_path, reinterpret_cast<const unsigned char*>(line), sizeof line, error);
}

}  // namespace parry
