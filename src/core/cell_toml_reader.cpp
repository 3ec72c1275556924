// The Reader's typed values: keys, tables, numbers, strings, choices, addresses, faces, paths.
#include "core/cell_toml_reader.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>

namespace parry::cell_toml_detail {

// Every key of `table` must be in `allowed`. Reports the unknown key that comes first in
// the file, and what the table takes.
bool Reader::check_keys(const toml::table& table, const char* table_path, const char* const* allowed, int count,
                        const char* label) {
    const toml::key* first = nullptr;
    std::uint32_t first_line = 0;
    int unknown = 0;
    for (auto&& [key, value] : table) {
        bool known = false;
        for (int i = 0; i < count && !known; ++i) known = key.str() == allowed[i];
        if (known) continue;
        ++unknown;
        const std::uint32_t line = key.source().begin.line > 0 ? key.source().begin.line : line_of(value);
        if (first == nullptr || line < first_line) {
            first = &key;
            first_line = line;
        }
    }
    if (first == nullptr) return true;
    char takes[256] = {};
    std::size_t used = 0;
    for (int i = 0; i < count && used < sizeof takes; ++i) {
        const int n = std::snprintf(takes + used, sizeof takes - used, "%s%s", i == 0 ? "" : ", ", allowed[i]);
        if (n < 0) break;
        used += static_cast<std::size_t>(n);
    }
    const Key full = join(table_path, first->str());
    if (unknown > 1) {
        return fail(ConfigStatus::kUnknownKey, first_line, "unknown key %s (and %d more): %s takes %s", full.text,
                    unknown - 1, label, takes);
    }
    return fail(ConfigStatus::kUnknownKey, first_line, "unknown key %s: %s takes %s", full.text, label, takes);
}

bool Reader::missing(const toml::table& table, const char* table_path, const char* key) {
    const Key full = join(table_path, key);
    if (table_path[0] == '\0') {
        return fail(ConfigStatus::kMissingKey, 0, "missing required key %s (top level)", full.text);
    }
    return fail(ConfigStatus::kMissingKey, line_of(table), "missing required key %s in [%s]", full.text, table_path);
}

// `out` = the sub-table, or nullptr if it is optional and absent.
bool Reader::table(const toml::table& parent, const char* parent_path, const char* key, Need need,
                   const toml::table*& out) {
    out = nullptr;
    const toml::node* node = parent.get(key);
    if (node == nullptr) return need == Need::kOptional || missing(parent, parent_path, key);
    const Key full = join(parent_path, key);
    out = node->as_table();
    if (out == nullptr) {
        return fail(ConfigStatus::kWrongType, line_of(*node), "%s is %s: must be a table ([%s])", full.text,
                    type_phrase(*node), full.text);
    }
    return true;
}

bool Reader::number_value(const toml::node& node, const char* key, const Range& range, double& out) {
    double v = 0.0;
    if (const auto* f = node.as_floating_point()) {
        v = f->get();
    } else if (const auto* i = node.as_integer()) {
        v = static_cast<double>(i->get());
    } else {
        return fail(ConfigStatus::kWrongType, line_of(node), "%s is %s: must be a number (%s)", key, type_phrase(node),
                    range.unit);
    }
    if (!std::isfinite(v)) {
        return fail(ConfigStatus::kOutOfRange, line_of(node), "%s = %g is out of range: must be finite", key, v);
    }
    if (!range.contains(v)) {
        char rule[128];
        describe_range(range, rule, sizeof rule);
        return fail(ConfigStatus::kOutOfRange, line_of(node), "%s = %.10g is out of range: %s", key, v, rule);
    }
    out = v;
    return true;
}

bool Reader::number(const toml::table& table, const char* table_path, const char* key, const Range& range, double& out,
                    Need need) {
    const toml::node* node = table.get(key);
    if (node == nullptr) return need == Need::kOptional || missing(table, table_path, key);
    return number_value(*node, join(table_path, key).text, range, out);
}

// A fixed-length array of numbers.
bool Reader::numbers(const toml::table& table, const char* table_path, const char* key, std::size_t count,
                     const Range& range, double* out) {
    const toml::node* node = table.get(key);
    if (node == nullptr) return missing(table, table_path, key);
    const Key full = join(table_path, key);
    const toml::array* array = node->as_array();
    if (array == nullptr) {
        return fail(ConfigStatus::kWrongType, line_of(*node), "%s is %s: must be an array of %zu numbers (%s)",
                    full.text, type_phrase(*node), count, range.unit);
    }
    if (array->size() != count) {
        return fail(ConfigStatus::kWrongType, line_of(*node), "%s has %zu elements: must have exactly %zu", full.text,
                    array->size(), count);
    }
    for (std::size_t i = 0; i < count; ++i) {
        if (!number_value(*array->get(i), indexed(full.text, i).text, range, out[i])) return false;
    }
    return true;
}

bool Reader::integer(const toml::table& table, const char* table_path, const char* key, std::int64_t lo,
                     std::int64_t hi, int& out, Need need) {
    const toml::node* node = table.get(key);
    if (node == nullptr) return need == Need::kOptional || missing(table, table_path, key);
    const Key full = join(table_path, key);
    const auto* value = node->as_integer();
    if (value == nullptr) {
        return fail(ConfigStatus::kWrongType, line_of(*node), "%s is %s: must be an integer", full.text,
                    type_phrase(*node));
    }
    const std::int64_t v = value->get();
    if (v < lo || v > hi) {
        return fail(ConfigStatus::kOutOfRange, line_of(*node), "%s = %lld is out of range: must be >= %lld and <= %lld",
                    full.text, static_cast<long long>(v), static_cast<long long>(lo), static_cast<long long>(hi));
    }
    out = static_cast<int>(v);
    return true;
}

bool Reader::boolean(const toml::table& table, const char* table_path, const char* key, bool& out, Need need) {
    const toml::node* node = table.get(key);
    if (node == nullptr) return need == Need::kOptional || missing(table, table_path, key);
    const auto* value = node->as_boolean();
    if (value == nullptr) {
        return fail(ConfigStatus::kWrongType, line_of(*node), "%s is %s: must be true or false",
                    join(table_path, key).text, type_phrase(*node));
    }
    out = value->get();
    return true;
}

bool Reader::string(const toml::table& table, const char* table_path, const char* key, std::string_view& out,
                    std::uint32_t& line) {
    const toml::node* node = table.get(key);
    if (node == nullptr) return missing(table, table_path, key);
    const auto* value = node->as_string();
    if (value == nullptr) {
        return fail(ConfigStatus::kWrongType, line_of(*node), "%s is %s: must be a string", join(table_path, key).text,
                    type_phrase(*node));
    }
    out = value->get();
    line = line_of(*node);
    if (out.find('\0') != std::string_view::npos) {
        return fail(ConfigStatus::kOutOfRange, line, "%s contains a NUL character", join(table_path, key).text);
    }
    return true;
}

// A string that must be one of `choices`; `index` = its position.
bool Reader::choice(const toml::table& table, const char* table_path, const char* key, const char* const* choices,
                    int count, int& index) {
    std::string_view value;
    std::uint32_t line = 0;
    if (!string(table, table_path, key, value, line)) return false;
    for (int i = 0; i < count; ++i) {
        if (value == choices[i]) {
            index = i;
            return true;
        }
    }
    char allowed[160] = {};
    std::size_t used = 0;
    for (int i = 0; i < count && used < sizeof allowed; ++i) {
        const int n = std::snprintf(allowed + used, sizeof allowed - used, "%s\"%s\"", i == 0 ? "" : ", ", choices[i]);
        if (n < 0) break;
        used += static_cast<std::size_t>(n);
    }
    return fail(ConfigStatus::kOutOfRange, line, "%s = \"%.*s\" is not allowed: allowed values are %s",
                join(table_path, key).text, static_cast<int>(value.size() > 64 ? 64 : value.size()), value.data(),
                allowed);
}

// A short identifier copied into a fixed buffer: 1..capacity-1 characters of [A-Za-z0-9._-].
bool Reader::identifier(const toml::table& table, const char* table_path, const char* key, char* out,
                        std::size_t capacity) {
    std::string_view value;
    std::uint32_t line = 0;
    if (!string(table, table_path, key, value, line)) return false;
    const Key full = join(table_path, key);
    if (value.empty() || value.size() >= capacity) {
        return fail(ConfigStatus::kOutOfRange, line, "%s is %zu characters long: must be 1 to %zu", full.text,
                    value.size(), capacity - 1);
    }
    for (const char c : value) {
        const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
                        c == '_' || c == '-';
        if (!ok) {
            return fail(ConfigStatus::kOutOfRange, line,
                        "%s = \"%.*s\" is not allowed: only letters, digits, '.', '_' and '-'", full.text,
                        static_cast<int>(value.size()), value.data());
        }
    }
    std::memcpy(out, value.data(), value.size());
    out[value.size()] = '\0';
    return true;
}

// An IPv4 address in dotted-decimal text ("192.168.125.1"), copied into `out` (NUL-ended).
// Unicast host addresses only; "0.0.0.0" (every interface) only where `allow_any`.
bool Reader::ipv4_address(const toml::table& table, const char* table_path, const char* key, bool allow_any,
                          char (&out)[kIpv4TextCapacity], Need need) {
    if (table.get(key) == nullptr) return need == Need::kOptional || missing(table, table_path, key);
    std::string_view value;
    std::uint32_t line = 0;
    if (!string(table, table_path, key, value, line)) return false;
    const Key full = join(table_path, key);
    const int shown = static_cast<int>(value.size() > 40 ? 40 : value.size());
    std::uint32_t address = 0;
    if (!parse_ipv4(value, address)) {
        return fail(ConfigStatus::kOutOfRange, line,
                    "%s = \"%.*s\" is not allowed: must be an IPv4 address in dotted-decimal form, e.g. "
                    "\"192.168.125.1\"",
                    full.text, shown, value.data());
    }
    const std::uint32_t first_octet = address >> 24;
    if (address == 0xffffffffu || (first_octet >= 224 && first_octet <= 239)) {
        return fail(ConfigStatus::kOutOfRange, line,
                    "%s = \"%.*s\" is not allowed: must be a unicast address (not broadcast or multicast)", full.text,
                    shown, value.data());
    }
    if (address == 0 && !allow_any) {
        return fail(ConfigStatus::kOutOfRange, line,
                    "%s = \"%.*s\" is not allowed: must be the robot controller's own address", full.text, shown,
                    value.data());
    }
    std::memcpy(out, value.data(), value.size());
    out[value.size()] = '\0';
    return true;
}

// Four decimal octets 0..255 separated by dots, no leading zeros (they read as octal elsewhere).
bool Reader::parse_ipv4(std::string_view text, std::uint32_t& address) {
    if (text.empty() || text.size() >= static_cast<std::size_t>(kIpv4TextCapacity)) return false;
    std::uint32_t result = 0;
    int octets = 0;
    std::size_t i = 0;
    while (octets < 4) {
        if (i >= text.size() || text[i] < '0' || text[i] > '9') return false;
        const std::size_t start = i;
        std::uint32_t octet = 0;
        while (i < text.size() && text[i] >= '0' && text[i] <= '9' && i - start < 3) {
            octet = octet * 10 + static_cast<std::uint32_t>(text[i] - '0');
            ++i;
        }
        if (octet > 255 || (i - start > 1 && text[start] == '0')) return false;
        result = (result << 8) | octet;
        ++octets;
        if (octets < 4) {
            if (i >= text.size() || text[i] != '.') return false;
            ++i;
        }
    }
    if (i != text.size()) return false;
    address = result;
    return true;
}

// A non-empty list of distinct face names ("+x", "-x", "+y", "-y", "+z", "-z").
bool Reader::faces(const toml::table& table, const char* table_path, const char* key, FaceMask& out) {
    const toml::node* node = table.get(key);
    if (node == nullptr) return missing(table, table_path, key);
    const Key full = join(table_path, key);
    const toml::array* array = node->as_array();
    if (array == nullptr) {
        return fail(ConfigStatus::kWrongType, line_of(*node),
                    "%s is %s: must be an array of face names, e.g. [\"+x\", \"+z\"]", full.text, type_phrase(*node));
    }
    if (array->empty()) {
        return fail(ConfigStatus::kOutOfRange, line_of(*node),
                    "%s is empty: must list at least one of \"+x\", \"-x\", \"+y\", \"-y\", \"+z\", \"-z\"", full.text);
    }
    FaceMask mask = 0;
    for (std::size_t i = 0; i < array->size(); ++i) {
        const toml::node& element = *array->get(i);
        const Key item = indexed(full.text, i);
        const auto* name = element.as_string();
        if (name == nullptr) {
            return fail(ConfigStatus::kWrongType, line_of(element), "%s is %s: must be a face name string", item.text,
                        type_phrase(element));
        }
        const std::string_view value = name->get();
        int face = -1;
        for (int f = 0; f < kFaceCount; ++f) {
            if (value == face_name(f)) face = f;
        }
        if (face < 0) {
            return fail(ConfigStatus::kOutOfRange, line_of(element),
                        "%s = \"%.*s\" is not a face: allowed values are \"+x\", \"-x\", \"+y\", \"-y\", \"+z\", "
                        "\"-z\"",
                        item.text, static_cast<int>(value.size() > 16 ? 16 : value.size()), value.data());
        }
        const auto bit = static_cast<FaceMask>(1u << face);
        if ((mask & bit) != 0) {
            return fail(ConfigStatus::kOutOfRange, line_of(element), "%s = \"%s\" is listed twice", item.text,
                        face_name(face));
        }
        mask = static_cast<FaceMask>(mask | bit);
    }
    out = mask;
    return true;
}

// An optional enumerated string; `index` keeps its default when absent.
bool Reader::optional_choice(const toml::table& table, const char* table_path, const char* key,
                             const char* const* choices, int count, int& index) {
    return table.get(key) == nullptr || choice(table, table_path, key, choices, count, index);
}

// An optional non-empty string copied into a fixed buffer.
bool Reader::optional_text(const toml::table& table, const char* table_path, const char* key, char* out,
                           std::size_t capacity) {
    if (table.get(key) == nullptr) return true;
    std::string_view value;
    std::uint32_t line = 0;
    if (!string(table, table_path, key, value, line)) return false;
    if (value.empty() || value.size() >= capacity) {
        return fail(ConfigStatus::kOutOfRange, line, "%s is %zu characters long: must be 1 to %zu",
                    join(table_path, key).text, value.size(), capacity - 1);
    }
    std::memcpy(out, value.data(), value.size());
    out[value.size()] = '\0';
    return true;
}

// An optional file name, resolved relative to the folder of the cell.toml.
bool Reader::optional_path(const toml::table& table, const char* table_path, const char* key,
                           char (&out)[kPathCapacity]) {
    if (table.get(key) == nullptr) return true;
    std::string_view value;
    std::uint32_t line = 0;
    if (!string(table, table_path, key, value, line)) return false;
    const Key full = join(table_path, key);
    if (value.empty()) {
        return fail(ConfigStatus::kOutOfRange, line,
                    "%s is empty: must name a file (relative to the folder of "
                    "this file)",
                    full.text);
    }
    return resolve_relative(full.text, value, line, out);
}

bool Reader::optional_numbers(const toml::table& table, const char* table_path, const char* key,
                              const Range (&ranges)[3], double (&out)[3]) {
    if (table.get(key) == nullptr) return true;
    double values[3];
    if (!numbers(table, table_path, key, 3, kAnyNumber, values)) return false;
    for (std::size_t i = 0; i < 3; ++i) {
        if (!number_value(*table.get(key)->as_array()->get(i), indexed(join(table_path, key).text, i).text, ranges[i],
                          out[i])) {
            return false;
        }
    }
    return true;
}

bool Reader::optional_vector(const toml::table& table, const char* table_path, const char* key, const Range& range,
                             Eigen::Vector3d& out) {
    if (table.get(key) == nullptr) return true;
    double values[3];
    if (!numbers(table, table_path, key, 3, range, values)) return false;
    out = Eigen::Vector3d(values[0], values[1], values[2]);
    return true;
}

// `value` relative to the folder of the cell.toml (absolute paths are kept).
bool Reader::resolve_relative(const char* key, std::string_view value, std::uint32_t line, char (&out)[kPathCapacity]) {
    const int shown = static_cast<int>(value.size() > 96 ? 96 : value.size());
    std::size_t dir_length = 0;
    if (value.front() != '/') {
        const char* slash = std::strrchr(path_, '/');
        dir_length = slash == nullptr ? 0 : static_cast<std::size_t>(slash - path_) + 1;
    }
    if (dir_length + value.size() >= sizeof out) {
        return fail(ConfigStatus::kOutOfRange, line,
                    "%s = \"%.*s\" resolves to a path of %zu characters: at most %zu are allowed", key, shown,
                    value.data(), dir_length + value.size(), sizeof out - 1);
    }
    std::memcpy(out, path_, dir_length);
    std::memcpy(out + dir_length, value.data(), value.size());
    out[dir_length + value.size()] = '\0';
    return true;
}

// robot.urdf relative to the folder of the cell.toml, and a readable file.
bool Reader::resolve_urdf(std::string_view urdf, std::uint32_t line, char (&out)[kPathCapacity]) {
    const int shown = static_cast<int>(urdf.size() > 96 ? 96 : urdf.size());
    if (urdf.empty()) {
        return fail(ConfigStatus::kOutOfRange, line,
                    "robot.urdf is empty: must name the robot's URDF file (relative to the folder of this file)");
    }
    if (!resolve_relative("robot.urdf", urdf, line, out)) return false;

    std::FILE* file = std::fopen(out, "rb");
    if (file == nullptr) {
        return fail(ConfigStatus::kUrdfError, line, "robot.urdf = \"%.*s\": cannot open %s: %s", shown, urdf.data(),
                    out, std::strerror(errno));
    }
    unsigned char chunk[4096];
    std::size_t total = 0;
    std::size_t got = 0;
    while ((got = std::fread(chunk, 1, sizeof chunk, file)) > 0 && total <= kMaxUrdfBytes) total += got;
    const bool read_error = std::ferror(file) != 0;
    const int saved_errno = errno;
    std::fclose(file);
    if (read_error) {
        return fail(ConfigStatus::kUrdfError, line, "robot.urdf = \"%.*s\": cannot read %s: %s", shown, urdf.data(),
                    out, std::strerror(saved_errno));
    }
    if (total == 0) {
        return fail(ConfigStatus::kUrdfError, line, "robot.urdf = \"%.*s\": %s is empty", shown, urdf.data(), out);
    }
    if (total > kMaxUrdfBytes) {
        return fail(ConfigStatus::kUrdfError, line, "robot.urdf = \"%.*s\": %s is larger than %zu bytes", shown,
                    urdf.data(), out, kMaxUrdfBytes);
    }
    return true;
}

}  // namespace parry::cell_toml_detail
