// Table authenticity (include/parry/table_signature.hpp, tools/table/table_signing.hpp): the
// Ed25519 signature over a table file's bytes, its detached file, the box's public key file.
// OpenSSL's command line tool is the peer: it verifies our signatures and signs tables we verify.
#include <sys/stat.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "parry/crc32c.hpp"
#include "parry/table_loader.hpp"
#include "parry/table_signature.hpp"
#include "table/table_file.hpp"
#include "table/table_signing.hpp"

namespace {

namespace fs = std::filesystem;
using namespace parry;
using Bytes = std::vector<unsigned char>;

constexpr std::uint64_t kCellA = 0x1111'2222'3333'4444ull;
constexpr std::uint64_t kCellB = 0x5555'6666'7777'8888ull;

// A complete table for `cell_hash`: two cut faces per dome, every other tunnel a trajectory.
Bytes make_table(std::uint64_t cell_hash) {
    TableContent c;
    const DomeGrid inner = DomeGrid::make(Eigen::Vector3d(1.0, 0.0, 1.0), Eigen::Vector3d(0.3, 0.3, 0.3),
                                          static_cast<std::uint8_t>((1u << 0) | (1u << 4)), 0.3);
    const DomeGrid outer = DomeGrid::make(Eigen::Vector3d(1.0, 0.0, 1.0), Eigen::Vector3d(0.6, 0.6, 0.45),
                                          static_cast<std::uint8_t>((1u << 0) | (1u << 4)), 0.3);
    JointVector home;
    home << 0.0, -0.3, 0.4, 0.0, 0.5, 0.0;
    c.dome = make_dome_section(inner, outer, Eigen::Isometry3d::Identity(), 0.3, 0.35, 0.05, home);
    c.cell_hash = cell_hash;
    c.tool_version = "parry-table test";
    c.reset_tunnels();
    for (std::size_t t = 0; t < c.tunnel_count(); ++t) {
        if (t % 2 == 0) {
            c.set_unreachable(t, table::Unreachable::kNotCovered);
            continue;
        }
        TrajectoryData trajectory;
        trajectory.degree = 3;
        for (int i = 0; i < 5; ++i)
            trajectory.control_points.push_back(home * (1.0 + 0.1 * i + 0.01 * static_cast<double>(t)));
        trajectory.duration = 0.5;
        trajectory.block_time = 0.4;
        trajectory.shield_normal = Eigen::Vector3d::UnitX();
        trajectory.goal = trajectory.control_points.back();
        c.set_trajectory(t, trajectory);
    }
    Bytes bytes;
    std::string error;
    EXPECT_TRUE(encode_table(c, bytes, error)) << error;
    return bytes;
}

void write_bytes(const std::string& path, const Bytes& bytes) {
    std::ofstream(path, std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}
Bytes read_bytes(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return Bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}
void write_text(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

// Rewrites the header's CRCs after a change, as a forger would: the loader's own checks pass.
void fix_crcs(Bytes& bytes) {
    table::TableHeader header;
    std::memcpy(&header, bytes.data(), sizeof header);
    header.payload_crc = crc32c(bytes.data() + sizeof header, bytes.size() - sizeof header);
    header.header_crc = 0;
    header.header_crc = crc32c(&header, sizeof header);
    std::memcpy(bytes.data(), &header, sizeof header);
}

bool run(const std::string& command) { return std::system((command + " >/dev/null 2>&1").c_str()) == 0; }

class TableSignature : public ::testing::Test {
protected:
    void SetUp() override {
        char pattern[] = "/tmp/parry-signature-test.XXXXXX";
        ASSERT_NE(::mkdtemp(pattern), nullptr);
        dir_ = pattern;
        ASSERT_TRUE(generate_signing_keys(dir_ + "/keys", private_key_, public_key_, error_)) << error_;
        table_ = dir_ + "/cell-a.parry";
        bytes_ = make_table(kCellA);
        write_bytes(table_, bytes_);
        ASSERT_TRUE(key_.load(public_key_.c_str(), text_)) << text_.c_str();
    }
    void TearDown() override { fs::remove_all(dir_); }

    LoadStatus open(const std::string& path, std::uint64_t cell_hash = kCellA) {
        TableView view;
        return view.open(path.c_str(), cell_hash, text_, HashCheck::kVerify, ShardPolicy::kRequireComplete, &key_);
    }
    void sign(const std::string& path, const std::string& private_key) {
        std::string signature_path;
        ASSERT_TRUE(sign_table_file(path, private_key, signature_path, error_)) << error_;
        EXPECT_EQ(signature_path, path + ".sig");
    }
    // The 64 signature bytes of `<path>.sig`.
    void read_signature(const std::string& path, unsigned char (&signature)[kEd25519SignatureBytes]) {
        const Bytes text = read_bytes(path + ".sig");
        ASSERT_TRUE(parse_signature_file(reinterpret_cast<const char*>(text.data()), text.size(), signature));
    }
    std::string message() const { return text_.c_str(); }

    std::string dir_, private_key_, public_key_, table_, error_;
    Bytes bytes_;
    TablePublicKey key_;
    ErrorText text_;
};

TEST_F(TableSignature, SignedTableLoadsAndTheFileIsOneLine) {
    sign(table_, private_key_);
    EXPECT_EQ(open(table_), LoadStatus::kOk) << message();
    const Bytes text = read_bytes(table_ + ".sig");
    ASSERT_EQ(text.size(), kSignatureFileBytes);
    EXPECT_EQ(std::string(text.begin(), text.begin() + 8), "ed25519 ");
    EXPECT_EQ(text.back(), '\n');
    unsigned char signature[kEd25519SignatureBytes];
    read_signature(table_, signature);
    char again[kSignatureFileBytes];
    format_signature_file(signature, again);
    EXPECT_EQ(std::memcmp(again, text.data(), sizeof again), 0);
    // Ed25519 is deterministic: signing the same bytes again gives the same file.
    sign(table_, private_key_);
    EXPECT_EQ(read_bytes(table_ + ".sig"), text);
}

TEST_F(TableSignature, OpenSslVerifiesOurSignatureAndWeVerifyItsSignature) {
    sign(table_, private_key_);
    unsigned char signature[kEd25519SignatureBytes];
    read_signature(table_, signature);
    const std::string raw = dir_ + "/sig.bin";
    write_bytes(raw, Bytes(signature, signature + sizeof signature));
    EXPECT_TRUE(
        run("openssl pkeyutl -verify -pubin -inkey " + public_key_ + " -rawin -in " + table_ + " -sigfile " + raw));
    // And the other way: a key and a signature made by openssl alone.
    const std::string their_key = dir_ + "/openssl.pem";
    const std::string their_public = dir_ + "/openssl.pub.pem";
    ASSERT_TRUE(run("openssl genpkey -algorithm ED25519 -out " + their_key));
    ASSERT_TRUE(run("openssl pkey -in " + their_key + " -pubout -out " + their_public));
    ASSERT_TRUE(run("openssl pkeyutl -sign -inkey " + their_key + " -rawin -in " + table_ + " -out " + raw));
    const Bytes theirs = read_bytes(raw);
    ASSERT_EQ(theirs.size(), kEd25519SignatureBytes);
    unsigned char their_signature[kEd25519SignatureBytes];
    std::memcpy(their_signature, theirs.data(), sizeof their_signature);
    TablePublicKey their_public_key;
    ASSERT_TRUE(their_public_key.load(their_public.c_str(), text_)) << message();
    EXPECT_TRUE(their_public_key.verify(bytes_.data(), bytes_.size(), their_signature));
    EXPECT_FALSE(key_.verify(bytes_.data(), bytes_.size(), their_signature));
}

TEST_F(TableSignature, UnsignedTableIsRefusedNamingTheMissingFile) {
    EXPECT_EQ(open(table_), LoadStatus::kUnsigned);
    EXPECT_NE(message().find(table_ + ".sig"), std::string::npos) << message();
    EXPECT_NE(message().find("unsigned"), std::string::npos) << message();
    // Without an authenticator nothing changes: the same file loads.
    TableView view;
    EXPECT_EQ(view.open(table_.c_str(), kCellA, text_), LoadStatus::kOk) << message();
}

TEST_F(TableSignature, OneFlippedByteAnywhereInTheTableFails) {
    sign(table_, private_key_);
    unsigned char signature[kEd25519SignatureBytes];
    read_signature(table_, signature);
    ASSERT_TRUE(key_.verify(bytes_.data(), bytes_.size(), signature));
    std::mt19937 rng(7);
    std::uniform_int_distribution<std::size_t> position(0, bytes_.size() - 1);
    std::uniform_int_distribution<int> bit(0, 7);
    for (int trial = 0; trial < 2000; ++trial) {
        Bytes changed = bytes_;
        const std::size_t at =
            trial < 64 ? static_cast<std::size_t>(trial) : position(rng);  // all of the header start too
        changed[at] = static_cast<unsigned char>(changed[at] ^ (1u << bit(rng)));
        EXPECT_FALSE(key_.verify(changed.data(), changed.size(), signature)) << "byte " << at;
    }
    // A forged table whose CRCs were recomputed passes every loader check but the signature.
    int forged_past_the_loader = 0;
    for (int trial = 0; trial < 20; ++trial) {
        Bytes forged = bytes_;
        const std::size_t at =
            std::uniform_int_distribution<std::size_t>(sizeof(table::TableHeader) + 16, forged.size() - 1)(rng);
        forged[at] = static_cast<unsigned char>(forged[at] ^ 0x01u);
        fix_crcs(forged);
        write_bytes(table_, forged);
        TableView plain;
        const LoadStatus unauthenticated = plain.open(table_.c_str(), kCellA, text_);
        if (unauthenticated != LoadStatus::kOk) continue;  // the flip broke a semantic check instead
        ++forged_past_the_loader;
        EXPECT_EQ(open(table_), LoadStatus::kBadSignature) << "byte " << at << ": " << message();
        EXPECT_NE(message().find("does not verify"), std::string::npos) << message();
    }
    EXPECT_GE(forged_past_the_loader, 10);
    // The untouched table still loads.
    write_bytes(table_, bytes_);
    EXPECT_EQ(open(table_), LoadStatus::kOk) << message();
}

TEST_F(TableSignature, OneFlippedByteInTheSignatureFails) {
    sign(table_, private_key_);
    unsigned char signature[kEd25519SignatureBytes];
    read_signature(table_, signature);
    std::mt19937 rng(11);
    std::uniform_int_distribution<int> bit(0, 7);
    for (std::size_t at = 0; at < kEd25519SignatureBytes; ++at) {
        unsigned char changed[kEd25519SignatureBytes];
        std::memcpy(changed, signature, sizeof changed);
        changed[at] = static_cast<unsigned char>(changed[at] ^ (1u << bit(rng)));
        EXPECT_FALSE(key_.verify(bytes_.data(), bytes_.size(), changed)) << "signature byte " << at;
        char text[kSignatureFileBytes];
        format_signature_file(changed, text);
        write_text(table_ + ".sig", std::string(text, sizeof text));
        EXPECT_EQ(open(table_), LoadStatus::kBadSignature) << "signature byte " << at;
    }
}

TEST_F(TableSignature, MalformedSignatureFilesAreRefused) {
    sign(table_, private_key_);
    const Bytes good = read_bytes(table_ + ".sig");
    const std::string line(good.begin(), good.end());
    std::string upper = line;  // the format is lowercase hex only
    for (std::size_t i = 8; i + 1 < upper.size(); ++i) upper[i] = static_cast<char>(std::toupper(upper[i]));
    const std::vector<std::string> bad = {"",          line.substr(0, line.size() - 1),
                                          line + "\n", "rsa     " + line.substr(8),
                                          upper,       line.substr(0, 20) + "zz" + line.substr(22)};
    for (const std::string& text : bad) {
        unsigned char signature[kEd25519SignatureBytes];
        EXPECT_FALSE(parse_signature_file(text.data(), text.size(), signature)) << text;
        write_text(table_ + ".sig", text);
        EXPECT_EQ(open(table_), LoadStatus::kBadSignature) << text;
        EXPECT_NE(message().find("malformed"), std::string::npos) << message();
    }
}

TEST_F(TableSignature, SignatureFromAnotherKeyFails) {
    std::string other_private, other_public;
    ASSERT_TRUE(generate_signing_keys(dir_ + "/other", other_private, other_public, error_)) << error_;
    sign(table_, other_private);
    EXPECT_EQ(open(table_), LoadStatus::kBadSignature);
    EXPECT_NE(message().find(public_key_), std::string::npos) << message();
    TablePublicKey other;
    ASSERT_TRUE(other.load(other_public.c_str(), text_));
    TableView view;
    EXPECT_EQ(view.open(table_.c_str(), kCellA, text_, HashCheck::kVerify, ShardPolicy::kRequireComplete, &other),
              LoadStatus::kOk)
        << message();
}

TEST_F(TableSignature, ValidlySignedTableForAnotherCellIsRefusedByTheCellHash) {
    const std::string other = dir_ + "/cell-b.parry";
    write_bytes(other, make_table(kCellB));
    sign(other, private_key_);
    EXPECT_EQ(open(other, kCellB), LoadStatus::kOk) << message();  // the signature itself is good
    EXPECT_EQ(open(other, kCellA), LoadStatus::kCellMismatch) << message();
    // Nor can cell B's signature be moved onto cell A's table.
    fs::copy_file(other + ".sig", table_ + ".sig");
    EXPECT_EQ(open(table_, kCellA), LoadStatus::kBadSignature) << message();
}

TEST_F(TableSignature, SlotWithBadSignatureFallsBackToTheOtherSlot) {
    const std::string slots = dir_ + "/slots";
    fs::create_directories(slots);
    write_bytes(slots + "/slot-a.parry", bytes_);
    write_bytes(slots + "/slot-b.parry", bytes_);
    write_text(slots + "/active", "b\n");
    sign(slots + "/slot-a.parry", private_key_);
    std::string other_private, other_public;
    ASSERT_TRUE(generate_signing_keys(dir_ + "/other", other_private, other_public, error_)) << error_;
    sign(slots + "/slot-b.parry", other_private);
    TableView view;
    char used = '?';
    EXPECT_EQ(open_active_slot(slots.c_str(), kCellA, view, text_, &used, HashCheck::kVerify, &key_), LoadStatus::kOk);
    EXPECT_EQ(used, 'a');
    EXPECT_NE(message().find("fell back to slot a"), std::string::npos) << message();
    EXPECT_NE(message().find("bad signature"), std::string::npos) << message();
    fs::remove(slots + "/slot-a.parry.sig");
    EXPECT_EQ(open_active_slot(slots.c_str(), kCellA, view, text_, &used, HashCheck::kVerify, &key_),
              LoadStatus::kBadSignature);
    EXPECT_NE(message().find("unsigned"), std::string::npos) << message();
}

TEST_F(TableSignature, MalformedKeyFilesAreRefusedWithTheReason) {
    const std::string rsa = dir_ + "/rsa.pem";
    const std::string rsa_public = dir_ + "/rsa.pub.pem";
    const std::string ec_public = dir_ + "/ec.pub.pem";
    ASSERT_TRUE(run("openssl genpkey -algorithm RSA -pkeyopt rsa_keygen_bits:2048 -out " + rsa));
    ASSERT_TRUE(run("openssl pkey -in " + rsa + " -pubout -out " + rsa_public));
    ASSERT_TRUE(
        run("openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 | openssl pkey -pubout -out " + ec_public));
    const Bytes good = read_bytes(public_key_);
    write_text(dir_ + "/empty.pem", "");
    write_text(dir_ + "/garbage.pem", "this is not a key\n\x01\x02\x03");
    write_bytes(dir_ + "/truncated.pem", Bytes(good.begin(), good.begin() + static_cast<long>(good.size() / 2)));
    write_text(dir_ + "/huge.pem", std::string(kMaxKeyFileBytes + 1, 'A'));
    struct Case {
        std::string path;
        const char* expected;
    };
    const std::vector<Case> cases = {
        {dir_ + "/missing.pem", "cannot read"},
        {dir_ + "/empty.pem", "empty"},
        {dir_ + "/garbage.pem", "not a PEM public key"},
        {dir_ + "/truncated.pem", "not a PEM public key"},
        {dir_ + "/huge.pem", "more than"},
        {private_key_, "holds a private key"},
        {rsa, "holds a private key"},
        {rsa_public, "key type RSA"},
        {ec_public, "key type EC"},
    };
    for (const Case& c : cases) {
        TablePublicKey key;
        EXPECT_FALSE(key.load(c.path.c_str(), text_)) << c.path;
        EXPECT_FALSE(key.loaded());
        EXPECT_NE(message().find(c.path), std::string::npos) << message();
        EXPECT_NE(message().find(c.expected), std::string::npos) << c.path << ": " << message();
    }
    // A failed load keeps the key loaded before it.
    EXPECT_FALSE(key_.load(rsa_public.c_str(), text_));
    sign(table_, private_key_);
    EXPECT_EQ(open(table_), LoadStatus::kOk) << message();
}

TEST_F(TableSignature, KeygenWritesAPrivateFileOnlyTheOwnerReadsAndNeverOverwrites) {
    struct stat st {};
    ASSERT_EQ(::stat(private_key_.c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 0777, 0600u);
    ASSERT_EQ(::stat(public_key_.c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 0777, 0644u);
    const Bytes before = read_bytes(private_key_);
    std::string p, q;
    EXPECT_FALSE(generate_signing_keys(dir_ + "/keys", p, q, error_));
    EXPECT_NE(error_.find("exists"), std::string::npos) << error_;
    EXPECT_EQ(read_bytes(private_key_), before);
    // The signing tool refuses a public key and a table that fails validation.
    EXPECT_FALSE(sign_table_file(table_, public_key_, p, error_));
    EXPECT_NE(error_.find("not a PEM private key"), std::string::npos) << error_;
    write_bytes(dir_ + "/broken.parry", Bytes(bytes_.begin(), bytes_.end() - 64));
    EXPECT_FALSE(sign_table_file(dir_ + "/broken.parry", private_key_, p, error_));
    EXPECT_NE(error_.find("refusing to sign"), std::string::npos) << error_;
    EXPECT_FALSE(fs::exists(dir_ + "/broken.parry.sig"));
}

}  // namespace
