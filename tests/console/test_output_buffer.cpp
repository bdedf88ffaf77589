// The console's bounded output: what fits is kept, the rest is counted, and
// answers get "\r\n" line ends for a raw terminal.
#include "firmware/console/output_buffer.hpp"

#include <string>

#include <CppUTest/TestHarness.h>

using namespace rigidlift::firmware::console;

TEST_GROUP(OutputBuffer){};

TEST(OutputBuffer, KeepsWhatFitsAndCountsTheRest) {
    OutputBuffer out(8);
    CHECK_EQUAL(0u, out.append("abcde"));
    CHECK_EQUAL(2u, out.append("fghij"));
    STRCMP_EQUAL("abcdefgh", std::string(out.pending()).c_str());
    out.consume(3);
    STRCMP_EQUAL("defgh", std::string(out.pending()).c_str());
    // Room freed at the front is used again (the pending bytes move down).
    CHECK_EQUAL(0u, out.append("xyz"));
    STRCMP_EQUAL("defghxyz", std::string(out.pending()).c_str());
    out.consume(100);
    CHECK(out.pending().empty());
}

TEST(OutputBuffer, AnswersGetCrLf) {
    OutputBuffer out(256);
    out.appendAnswer("one\ntwo\r\nthree");
    STRCMP_EQUAL("one\r\ntwo\r\nthree\r\n", std::string(out.pending()).c_str());
    out.clear();
    out.appendAnswer("done\n");
    STRCMP_EQUAL("done\r\n", std::string(out.pending()).c_str());
    out.clear();
    out.appendAnswer("\n\n");
    STRCMP_EQUAL("\r\n\r\n", std::string(out.pending()).c_str());
    out.clear();
    out.appendAnswer("");
    CHECK(out.pending().empty());
}

TEST(OutputBuffer, AnswerDropsAreCounted) {
    OutputBuffer out(4);
    CHECK_EQUAL(4u, out.appendAnswer("ab\ncd"));  // "ab\r\ncd\r\n" is 8 bytes
    STRCMP_EQUAL("ab\r\n", std::string(out.pending()).c_str());
}
