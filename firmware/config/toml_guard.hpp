// A check of TOML text before toml++ parses it, for an input toml++ 3.3.0
// (Debian bookworm) does not survive: a table header broken by a newline,
// such as "[\nvehicle]". toml++ asserts on it (parser.inl, parse_key), and
// with assertions off, as in Debian's library, the failed check is undefined
// behaviour rather than a parse error. Found by the team_file fuzz target
// (tests/fuzz/team_file/regressions). TOML requires a table header on one
// line, so refusing it loses no valid file.
#pragma once

#include <string_view>

namespace rigidlift::firmware {

struct TomlTextProblem {
    bool found = false;
    int line = 0;    // 1-based
    int column = 0;  // 1-based, of the header's '['
};

// The first table header ("[" or "[[" at the start of a line, outside any
// value) that reaches the end of its line, or the end of the text, before
// its closing "]". Strings, comments and multi-line arrays are skipped as
// TOML defines them, so a "[" inside a value is never taken for a header.
TomlTextProblem findUnclosedTableHeader(std::string_view text) noexcept;

}  // namespace rigidlift::firmware
