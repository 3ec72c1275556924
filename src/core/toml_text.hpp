#pragma once
// TOML text for the core library's readers (the cell config, the hand-eye file): toml++ in its
// noexcept mode, assertions off for the stated reason, and the guard every TOML text passes before
// toml++ sees it. Private to src/core: the contract (include/parry/) never includes toml++.
#ifndef TOML_EXCEPTIONS
#define TOML_EXCEPTIONS 0
#endif
// toml++'s implementation is compiled once per build tree (the Makefile's toml_impl.o in the core
// library: TOML_IMPLEMENTATION before this header), not in every including translation unit
// (that cost each of them ~6 s). Define TOML_HEADER_ONLY 1 for a standalone program.
#ifndef TOML_HEADER_ONLY
#define TOML_HEADER_ONLY 0
#endif
#if TOML_EXCEPTIONS
#error "parry uses toml++ in noexcept mode: define TOML_EXCEPTIONS 0 (or leave it undefined)"
#endif
#if TOML_SHARED_LIB
#error "parry compiles toml++ itself in noexcept mode (Debian's libtomlplusplus is built with exceptions)"
#endif
// toml++ 3.3's parser asserts preconditions its own code then handles as input errors: a table
// header "[" followed by a newline, '=', '#', '.' or ',' (tests/fuzz/regressions/) trips
// `assert(is_bare_key_character(*cp) || ...)` in parse_key(), whose next lines report exactly
// that input as "expected bare key starting character". An assert there aborts the reader of a
// bad file (parryd at start-up) and under NDEBUG it becomes an assumption, i.e. undefined
// behaviour. So its assertions are off (the parser's error paths stay) and NDEBUG is refused.
#if defined(NDEBUG)
#error "parry keeps assertions on (no NDEBUG): toml++ would turn its parser's assertions into assumptions"
#endif
#ifndef TOML_ASSERT
#define TOML_ASSERT(expr) static_assert(true)
#endif
#include <toml++/toml.h>

#include <cstddef>
#include <string>
#include <string_view>

#include "parry/error_text.hpp"

namespace parry {

// Where a byte >= 0x80 stands outside a comment: line and column (1-based; the column counts
// bytes), or line 0 when there is none. toml++ 3.3 (Debian 12) reaches __builtin_unreachable on
// most non-ASCII characters it tests for whitespace (is_non_ascii_horizontal_whitespace: found by
// the cell_config and hand_eye fuzz targets; upstream marzer/tomlplusplus #190 and #295, fixed
// after 3.3). It tests them in bare keys, in values it scans ahead (a quote right after a number
// does not open a string there) and after a line-ending backslash in a multi-line string, but
// never inside a comment. So parry's TOML files are ASCII but for their comments, and every
// TOML text we read is checked here first. Strings are followed only to tell a comment's '#'
// from one inside a string: a quote this takes for an opening one, wrongly or not, can only
// make it refuse more.
struct TextPosition {
    unsigned line = 0;
    unsigned column = 0;
};
[[nodiscard]] TextPosition toml_non_ascii_outside_comments(std::string_view text);

// toml::parse with the guard above; false with `error` set ("<path>: TOML syntax error at line L,
// column C: ...") when the text is not TOML.
[[nodiscard]] bool parse_toml_text(std::string_view text, const char* path, toml::parse_result& out, ErrorText& error);

// The whole of a text file of at most `max_bytes`; false with `error` naming the file and why.
[[nodiscard]] bool read_text_file(const char* path, std::size_t max_bytes, std::string& text, ErrorText& error);

}  // namespace parry
