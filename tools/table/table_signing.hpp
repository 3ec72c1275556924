#pragma once
// The build host's half of table authenticity (include/parry/table_signature.hpp has the box's):
// an Ed25519 key pair, and the detached signature `<table>.sig` over a table file's exact bytes.
// The private key never goes to a box; parryd and parry-flash get only the public one.
#include <string>

namespace parry {

inline constexpr const char* kSigningPrivateKeyName = "table-signing.key.pem";
inline constexpr const char* kSigningPublicKeyName = "table-signing.pub.pem";

// Writes DIR/table-signing.key.pem (PKCS#8 PEM, mode 0600) and DIR/table-signing.pub.pem (the
// public key in PEM, mode 0644); creates DIR (0700) if missing, never overwrites a key.
[[nodiscard]] bool generate_signing_keys(const std::string& dir, std::string& private_path, std::string& public_path,
                                         std::string& error);

// Validates `table_path` (every check of the loader but the cell hash; shards refused: a box
// never loads one), signs its bytes with the Ed25519 private key in `private_key_path` and writes
// `<table_path>.sig` (temporary file, fsync, rename). `signature_path` gets its name.
[[nodiscard]] bool sign_table_file(const std::string& table_path, const std::string& private_key_path,
                                   std::string& signature_path, std::string& error);

}  // namespace parry
