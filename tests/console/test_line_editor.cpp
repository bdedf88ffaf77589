// The console's line rules, byte for byte: what is echoed and what each line
// end produces (firmware/console/line_editor.hpp).
#include "firmware/console/line_editor.hpp"

#include <string>

#include <CppUTest/TestHarness.h>

using namespace rigidlift::firmware::console;

namespace {

// Feeds `bytes`; returns all the echo, and the last event and line seen.
struct Fed {
    std::string echo;
    LineEvent last = LineEvent::kNone;
    std::string line;
    int events = 0;
};

Fed feed(LineEditor& editor, std::string_view bytes) {
    Fed fed;
    for (char c : bytes) {
        const LineEditor::Step step = editor.feed(static_cast<std::uint8_t>(c));
        fed.echo += step.echo;
        if (step.event != LineEvent::kNone) {
            fed.last = step.event;
            fed.line = std::string(step.line);
            ++fed.events;
        }
    }
    return fed;
}

}  // namespace

TEST_GROUP(LineEditor) {
    LineEditor editor;
};

TEST(LineEditor, PrintableBytesAreEchoedAndEndWithCr) {
    Fed fed = feed(editor, "get rate");
    STRCMP_EQUAL("get rate", fed.echo.c_str());
    CHECK_EQUAL(0, fed.events);
    fed = feed(editor, "\r");
    STRCMP_EQUAL("\r\n", fed.echo.c_str());
    CHECK(fed.last == LineEvent::kLine);
    STRCMP_EQUAL("get rate", fed.line.c_str());
    CHECK_EQUAL(1u, editor.counters().lines);
}

TEST(LineEditor, EveryPrintableByteIsKept) {
    std::string all;
    for (int c = 0x20; c <= 0x7E; ++c) all += static_cast<char>(c);
    const Fed fed = feed(editor, all + "\n");
    STRCMP_EQUAL((all + "\r\n").c_str(), fed.echo.c_str());
    STRCMP_EQUAL(all.c_str(), fed.line.c_str());
}

TEST(LineEditor, CrLfAndLfCrAreOneLineEnd) {
    Fed fed = feed(editor, "a\r\nb\n\rc\r\r\n");
    // a, b, c, then one empty line: the second CR is a second Enter, its LF pairs with it.
    CHECK_EQUAL(4, fed.events);
    CHECK(fed.last == LineEvent::kEmpty);
    STRCMP_EQUAL("a\r\nb\r\nc\r\n\r\n", fed.echo.c_str());
    CHECK_EQUAL(3u, editor.counters().lines);
    // The pair is only the byte right after the end: LF after a printable byte ends a line.
    fed = feed(editor,
               "d\r"
               "e\n");
    CHECK_EQUAL(2, fed.events);
    STRCMP_EQUAL("e", fed.line.c_str());
}

TEST(LineEditor, LfLfIsTwoEnds) {
    const Fed fed = feed(editor, "x\n\n");
    CHECK_EQUAL(2, fed.events);
    CHECK(fed.last == LineEvent::kEmpty);
}

TEST(LineEditor, EmptyLineIsEmptyEvent) {
    const Fed fed = feed(editor, "\r");
    CHECK(fed.last == LineEvent::kEmpty);
    STRCMP_EQUAL("\r\n", fed.echo.c_str());
    CHECK_EQUAL(0u, editor.counters().lines);
}

TEST(LineEditor, BackspaceAndDelEraseOne) {
    Fed fed = feed(editor, "ab\x08");
    STRCMP_EQUAL("ab\b \b", fed.echo.c_str());
    fed = feed(editor, "\x7f");
    STRCMP_EQUAL("\b \b", fed.echo.c_str());
    fed = feed(editor, "\x7f\x08");  // empty: nothing to erase, nothing echoed
    STRCMP_EQUAL("", fed.echo.c_str());
    fed = feed(editor, "ok\r");
    STRCMP_EQUAL("ok", fed.line.c_str());
}

TEST(LineEditor, CtrlUErasesTheWholeLine) {
    Fed fed = feed(editor, "abc\x15");
    STRCMP_EQUAL("abc\b \b\b \b\b \b", fed.echo.c_str());
    fed = feed(editor, "\x15");
    STRCMP_EQUAL("", fed.echo.c_str());
    fed = feed(editor, "help\r");
    STRCMP_EQUAL("help", fed.line.c_str());
}

TEST(LineEditor, CtrlUOnAFullLineErasesAll256) {
    feed(editor, std::string(256, 'x'));
    const Fed fed = feed(editor, "\x15");
    CHECK_EQUAL(3u * 256u, fed.echo.size());
    std::string expected;
    for (int k = 0; k < 256; ++k) expected += "\b \b";
    STRCMP_EQUAL(expected.c_str(), fed.echo.c_str());
}

TEST(LineEditor, CtrlCDiscardsTheLine) {
    Fed fed = feed(editor, "arm\x03");
    STRCMP_EQUAL("arm^C\r\n", fed.echo.c_str());
    CHECK(fed.last == LineEvent::kCancelled);
    CHECK_EQUAL(1u, editor.counters().cancelled);
    fed = feed(editor, "\r");
    CHECK(fed.last == LineEvent::kEmpty);
}

TEST(LineEditor, TabIsASpace) {
    const Fed fed = feed(editor, "set\tx\r");
    STRCMP_EQUAL("set x\r\n", fed.echo.c_str());
    STRCMP_EQUAL("set x", fed.line.c_str());
}

TEST(LineEditor, OtherBytesMarkTheLineBinary) {
    // An arrow key (ESC [ A): nothing echoed from the ESC on, kBinary at the end.
    Fed fed = feed(editor, "ab\x1b[A");
    STRCMP_EQUAL("ab", fed.echo.c_str());
    fed = feed(editor, "cd\x7f\r");
    STRCMP_EQUAL("\r\n", fed.echo.c_str());
    CHECK(fed.last == LineEvent::kBinary);
    CHECK_EQUAL(1u, editor.counters().binary);
    CHECK_EQUAL(0u, editor.counters().lines);
    // The next line is clean again.
    fed = feed(editor, "ok\r");
    CHECK(fed.last == LineEvent::kLine);
    STRCMP_EQUAL("ok", fed.line.c_str());
}

TEST(LineEditor, HighBytesNulAndControlCodesAreBinary) {
    for (const std::string& bytes :
         {std::string("\x80\r"), std::string("\xff\r"), std::string(1, '\0') + "\r",
          std::string("\x01\r"), std::string("\x1f\r"), std::string("\x0b\r")}) {
        LineEditor fresh;
        const Fed fed = feed(fresh, bytes);
        CHECK(fed.last == LineEvent::kBinary);
        STRCMP_EQUAL("\r\n", fed.echo.c_str());
    }
}

TEST(LineEditor, CtrlCAndCtrlUGetOutOfAMarkedLine) {
    Fed fed = feed(editor, "x\x01\x03");
    CHECK(fed.last == LineEvent::kCancelled);
    fed = feed(editor, "ab\x01\x15");  // erases the "ab" shown, the mark goes too
    STRCMP_EQUAL("ab\b \b\b \b", fed.echo.c_str());
    fed = feed(editor, "ok\r");
    CHECK(fed.last == LineEvent::kLine);
    STRCMP_EQUAL("ok", fed.line.c_str());
}

TEST(LineEditor, Exactly256IsALine) {
    const Fed fed = feed(editor, std::string(256, 'a') + "\r");
    CHECK(fed.last == LineEvent::kLine);
    CHECK_EQUAL(256u, fed.line.size());
}

TEST(LineEditor, MoreThan256IsTooLongUntilTheEnd) {
    Fed fed = feed(editor, std::string(257, 'a'));
    CHECK_EQUAL(256u, fed.echo.size());  // the 257th byte is not echoed
    fed = feed(editor, "more\x7f\r");    // discarded, backspace included
    STRCMP_EQUAL("\r\n", fed.echo.c_str());
    CHECK(fed.last == LineEvent::kTooLong);
    CHECK_EQUAL(1u, editor.counters().too_long);
    CHECK_EQUAL(0u, editor.counters().lines);
    fed = feed(editor, "ok\r");
    STRCMP_EQUAL("ok", fed.line.c_str());
}

TEST(LineEditor, ResetForgetsTheLineKeepsCounters) {
    feed(editor,
         "a\r"
         "half");
    editor.reset();
    const Fed fed = feed(editor, "b\r");
    STRCMP_EQUAL("b", fed.line.c_str());
    CHECK_EQUAL(2u, editor.counters().lines);
}
