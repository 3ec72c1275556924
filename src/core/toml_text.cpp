#include "core/toml_text.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace parry {

namespace {
// A TOML syntax error as a message naming the file, line and column (every TOML file we read).
void set_syntax_error(const toml::parse_error& e, const char* path, ErrorText& error) {
    const std::string_view what = e.description();
    error.set("%s: TOML syntax error at line %u, column %u: %.*s", path, static_cast<unsigned>(e.source().begin.line),
              static_cast<unsigned>(e.source().begin.column), static_cast<int>(what.size()), what.data());
}

}  // namespace

TextPosition toml_non_ascii_outside_comments(std::string_view text) {
    const auto opens = [&](std::size_t i, char quote) {
        return i + 2 < text.size() && text[i] == quote && text[i + 1] == quote && text[i + 2] == quote;
    };
    // A closing triple quote may follow up to two quotes of the string: the run's last three close it.
    const auto run_end = [&](std::size_t i, char quote) {
        while (i + 1 < text.size() && text[i + 1] == quote) ++i;
        return i;
    };
    enum class Mode { kCode, kComment, kBasic, kLiteral, kMultilineBasic, kMultilineLiteral };
    Mode mode = Mode::kCode;
    TextPosition at{1, 1};
    for (std::size_t i = 0; i < text.size(); ++i) {
        const char c = text[i];
        if (static_cast<unsigned char>(c) >= 0x80 && mode != Mode::kComment) return at;
        std::size_t last = i;  // the last byte of this token
        switch (mode) {
            case Mode::kCode:
                if (c == '#') {
                    mode = Mode::kComment;
                } else if (opens(i, '"') || opens(i, '\'')) {
                    mode = c == '"' ? Mode::kMultilineBasic : Mode::kMultilineLiteral;
                    last = i + 2;
                } else if (c == '"') {
                    mode = Mode::kBasic;
                } else if (c == '\'') {
                    mode = Mode::kLiteral;
                }
                break;
            case Mode::kComment:
                if (c == '\n') mode = Mode::kCode;
                break;
            case Mode::kBasic:  // a newline ends it too: unterminated, toml++ says so
                if (c == '\\' && i + 1 < text.size() && text[i + 1] == '"')
                    last = i + 1;
                else if (c == '\\' && i + 1 < text.size() && text[i + 1] == '\\')
                    last = i + 1;
                else if (c == '"' || c == '\n')
                    mode = Mode::kCode;
                break;
            case Mode::kLiteral:
                if (c == '\'' || c == '\n') mode = Mode::kCode;
                break;
            case Mode::kMultilineBasic:
                if (c == '\\' && i + 1 < text.size() && (text[i + 1] == '"' || text[i + 1] == '\\')) {
                    last = i + 1;
                } else if (opens(i, '"')) {
                    last = run_end(i, '"');
                    mode = Mode::kCode;
                }
                break;
            case Mode::kMultilineLiteral:
                if (opens(i, '\'')) {
                    last = run_end(i, '\'');
                    mode = Mode::kCode;
                }
                break;
        }
        for (; i <= last; ++i) {  // the token's bytes are ASCII: quotes, backslashes, a newline
            if (text[i] == '\n') {
                ++at.line;
                at.column = 1;
            } else {
                ++at.column;
            }
        }
        --i;
    }
    return {};
}

bool parse_toml_text(std::string_view text, const char* path, toml::parse_result& out, ErrorText& error) {
    const TextPosition bad = toml_non_ascii_outside_comments(text);
    if (bad.line != 0) {
        error.set(
            "%s: line %u, column %u: a non-ASCII character outside a comment (parry's TOML files are ASCII "
            "but for their comments)",
            path, bad.line, bad.column);
        return false;
    }
    out = toml::parse(text, std::string_view(path));
    if (!out) {
        set_syntax_error(out.error(), path, error);
        return false;
    }
    return true;
}

bool read_text_file(const char* path, std::size_t max_bytes, std::string& text, ErrorText& error) {
    std::FILE* file = std::fopen(path, "rb");
    if (file == nullptr) {
        error.set("%s: cannot open: %s", path, std::strerror(errno));
        return false;
    }
    text.clear();
    char chunk[4096];
    std::size_t got = 0;
    while ((got = std::fread(chunk, 1, sizeof chunk, file)) > 0 && text.size() <= max_bytes) text.append(chunk, got);
    const bool read_error = std::ferror(file) != 0;
    const int saved_errno = errno;
    std::fclose(file);
    if (read_error) {
        error.set("%s: cannot read: %s", path, std::strerror(saved_errno));
        return false;
    }
    if (text.size() > max_bytes) {
        error.set("%s: larger than %zu bytes", path, max_bytes);
        return false;
    }
    return true;
}

}  // namespace parry
