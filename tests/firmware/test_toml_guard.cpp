// The pre-parse check for toml++ 3.3.0's crash on a table header broken by a
// newline (firmware/config/toml_guard.hpp; the fuzz targets' regression).
#include <string>

#include "firmware/config/board_config.hpp"
#include "firmware/config/config_error.hpp"
#include "firmware/config/toml_guard.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift::firmware;

TEST_GROUP(TomlGuard){};

TEST(TomlGuard, TheFuzzersInputIsFoundWhereItIs) {
    // tests/fuzz/team_file/regressions/toml-assert-table-header-newline.toml
    const TomlTextProblem p = findMalformedTableHeader("[\nveh.0]\n");
    CHECK(p.found);
    CHECK_EQUAL(1, p.line);
    CHECK_EQUAL(1, p.column);
    const TomlTextProblem later = findMalformedTableHeader("schema = 1\n\n  [[vehicle\n]]\n");
    CHECK(later.found);
    CHECK_EQUAL(3, later.line);
    CHECK_EQUAL(3, later.column);
    CHECK(findMalformedTableHeader("[a.\"b\n\"]\n").found);  // a quoted part cannot span lines
    CHECK(findMalformedTableHeader("[vehicle").found);       // the end of the text
    // The fuzzers' later finds: a control character, and a comment, where the
    // key must start (toml++ asserts on both alike).
    CHECK(findMalformedTableHeader("[\x02veh.0]\n").found);
    CHECK(findMalformedTableHeader("[# Hover, then the loint]]\nt = 5.0\n").found);
    CHECK(findMalformedTableHeader("[a.]\n").found);
    CHECK(findMalformedTableHeader("[]\n").found);
    CHECK(findMalformedTableHeader("[[a]\n").found);
    // And the rest: a '}' where a value must start, and bytes toml++'s UTF-8
    // code mishandles (both found by the fuzzers too).
    const TomlTextProblem brace = findMalformedTableHeader("x = [0.4, }0.5]\n");
    CHECK(brace.found);
    CHECK_EQUAL(11, brace.column);
    STRCMP_CONTAINS("inline table", brace.reason);
    const TomlTextProblem utf8 = findMalformedTableHeader("# ok\ns = [0.0\xCA\x8F]\n");
    CHECK(utf8.found);
    CHECK_EQUAL(2, utf8.line);
    CHECK_EQUAL(9, utf8.column);
    STRCMP_CONTAINS("ASCII", utf8.reason);
    CHECK(findMalformedTableHeader("# \xEF\xBB\xBF in a comment too\n").found);
}

TEST(TomlGuard, ValidTomlIsNeverRefused) {
    // '[' at a line's start inside a multi-line array, in strings and
    // comments, and ']' inside a quoted header key: none is a broken header.
    const char* const valid[] = {
        "x = [\n  [1, 2],\n  [\n    3,\n  ],\n]\n[table]\n",
        "s = \"\"\"\n[not a header\n\"\"\"\n[t]\n",
        "s = '''\n[nor this\n'''\n",
        "# [comment\n[t] # [x\n",
        "[\"a]b\".c]\nk = 1\n",
        "[[vehicle]]\nid = 1\n[[vehicle]]\nid = 2\n",
        "s = \"\\\"[\"\n[t]\n",
        "[ a . b ]\n[[ c ]]\n[d.\"e.f\".'g']\n",
        "",
    };
    for (const char* text : valid) CHECK_TEXT(!findMalformedTableHeader(text).found, text);
}

TEST(TomlGuard, ABoardFileWithABrokenHeaderGetsAConfigErrorWithItsLine) {
    try {
        parseBoardConfig("schema = 1\n[\nnetwork]\n", "broken.toml");
        FAIL("a broken header was accepted");
    } catch (const ConfigError& e) {
        STRCMP_CONTAINS("broken.toml:2:1", e.what());
        STRCMP_CONTAINS("malformed table header", e.what());
    }
}
