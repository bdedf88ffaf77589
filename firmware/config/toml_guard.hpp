// A check of TOML text before toml++ parses it, for inputs toml++ 3.3.0
// (Debian bookworm) does not survive: a table header whose key does not start
// with a key character, such as "[\nvehicle]" or "[\x02veh.0]". toml++
// asserts on it (parser.inl:3037, parse_key), and with assertions off, as in
// Debian's library, the failed check is undefined behaviour rather than a
// parse error. Found by the team_file and scenario_file fuzz targets
// (tests/fuzz/*/regressions). The check accepts exactly TOML's header
// grammar on one line, so refusing the rest loses no valid file.
#pragma once

#include <string_view>

namespace rigidlift::firmware {

struct TomlTextProblem {
    bool found = false;
    int line = 0;    // 1-based
    int column = 0;  // 1-based
    const char* reason = "";
};

// The first of, in text order:
// - a byte that is not printable ASCII, tab, CR or LF (toml++'s UTF-8 code
//   has undefined behaviour on some invalid sequences; the project's team and
//   scenario files are ASCII, as every name they hold must be on the wire);
// - a "{" or "}" outside strings and comments (inline tables, which no file
//   of the project uses; toml++ asserts on a "}" where a value must start);
// - a table header ("[" or "[[" at the start of a line, outside any value)
//   that is not "[" blanks key ("." key)* blanks "]" on its line (keys bare,
//   A-Za-z0-9_-, or one-line quoted strings; "[[...]]" alike).
// Strings, comments and multi-line arrays are skipped as TOML defines them,
// so a "[" inside a value is never taken for a header.
TomlTextProblem findMalformedTableHeader(std::string_view text) noexcept;

}  // namespace rigidlift::firmware
