// The table-authenticity inputs a box reads from outside: the public key file ([table]
// public_key, PEM, through OpenSSL) and a table's `.sig` line, on arbitrary bytes. A signature
// line it accepts formats back to the same bytes; a key it accepts is loaded, and verifying with
// it does not crash; a refused key says why.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "parry/table_signature.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const char* text = reinterpret_cast<const char*>(data);
    unsigned char signature[parry::kEd25519SignatureBytes] = {};
    if (parry::parse_signature_file(text, size, signature)) {
        char again[parry::kSignatureFileBytes];
        parry::format_signature_file(signature, again);
        if (size != sizeof again || std::memcmp(again, text, size) != 0) std::abort();
    }
    parry::TablePublicKey key;
    parry::ErrorText error;
    if (key.load_pem(text, size, "fuzz-key.pem", error)) {
        if (!key.loaded()) std::abort();
        (void)key.verify(data, size, signature);
    } else if (error.c_str()[0] == '\0' || key.loaded()) {
        std::abort();
    }
    return 0;
}
