// The codec under the link protocol and the world wire: byte order as the
// protocol documents (least significant byte first), IEEE 754 bit patterns for
// floats, and cursors that refuse to run past the buffer.
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "base/little_endian.hpp"

#include <CppUTest/TestHarness.h>

using rigidlift::base::LittleEndianReader;
using rigidlift::base::LittleEndianWriter;
using rigidlift::base::loadLittleEndian;
using rigidlift::base::storeLittleEndian;

TEST_GROUP(LittleEndian){};

TEST(LittleEndian, LeastSignificantByteFirst) {
    std::array<std::uint8_t, 8> b{};
    storeLittleEndian(b.data(), 0x0102030405060708ull, 8);
    const std::array<std::uint8_t, 8> want{0x08, 0x07, 0x06, 0x05, 0x04, 0x03, 0x02, 0x01};
    for (int k = 0; k < 8; ++k) LONGS_EQUAL(want[k], b[k]);
    CHECK(loadLittleEndian(b.data(), 8) == 0x0102030405060708ull);
    // A shorter field reads only its own bytes.
    LONGS_EQUAL(0x0708, loadLittleEndian(b.data(), 2));
}

TEST(LittleEndian, FloatsAreTheirIeeeBitPatterns) {
    std::array<std::uint8_t, 12> b{};
    LittleEndianWriter w(b);
    w.f64(1.0);    // 0x3FF0000000000000
    w.f32(-2.0f);  // 0xC0000000
    CHECK(w.ok());
    LONGS_EQUAL(12, w.position());
    LONGS_EQUAL(0xF0, b[6]);
    LONGS_EQUAL(0x3F, b[7]);
    LONGS_EQUAL(0xC0, b[11]);
    LittleEndianReader r(b);
    DOUBLES_EQUAL(1.0, r.f64(), 0.0);
    DOUBLES_EQUAL(-2.0, r.f32(), 0.0);
    CHECK(r.ok());
}

TEST(LittleEndian, EveryWidthRoundTrips) {
    std::array<std::uint8_t, 64> b{};
    LittleEndianWriter w(b);
    w.u8(0xAB);
    w.u16(0xBEEF);
    w.u32(0xDEADBEEFu);
    w.u64(std::numeric_limits<std::uint64_t>::max() - 1);
    w.i64(std::numeric_limits<std::int64_t>::min());
    w.zeros(3);
    w.f64(-0.0);
    CHECK(w.ok());
    LONGS_EQUAL(1 + 2 + 4 + 8 + 8 + 3 + 8, w.position());
    LittleEndianReader r(b);
    LONGS_EQUAL(0xAB, r.u8());
    LONGS_EQUAL(0xBEEF, r.u16());
    CHECK(r.u32() == 0xDEADBEEFu);
    CHECK(r.u64() == std::numeric_limits<std::uint64_t>::max() - 1);
    CHECK(r.i64() == std::numeric_limits<std::int64_t>::min());
    for (int k = 0; k < 3; ++k) LONGS_EQUAL(0, r.u8());
    CHECK(std::signbit(r.f64()));
    CHECK(r.ok());
}

TEST(LittleEndian, WriterPastTheEndDropsTheFieldAndStaysFailed) {
    std::array<std::uint8_t, 5> b{0x55, 0x55, 0x55, 0x55, 0x55};
    LittleEndianWriter w(b);
    w.u32(0x11223344u);
    w.u16(0x6677);  // one byte left: dropped whole, not half written
    CHECK_FALSE(w.ok());
    LONGS_EQUAL(0x55, b[4]);
    w.u8(0x99);  // would fit, but the cursor stays failed
    CHECK_FALSE(w.ok());
    LONGS_EQUAL(0x55, b[4]);
    LONGS_EQUAL(4, w.position());
}

TEST(LittleEndian, ReaderPastTheEndGivesZeroAndStaysFailed) {
    const std::array<std::uint8_t, 3> b{1, 2, 3};
    LittleEndianReader r(b);
    LONGS_EQUAL(0x0201, r.u16());
    LONGS_EQUAL(0, r.u32());
    CHECK_FALSE(r.ok());
    LONGS_EQUAL(0, r.u8());
    LONGS_EQUAL(2, r.position());
}

TEST(LittleEndian, StartOffsetBeyondTheBufferFails) {
    std::array<std::uint8_t, 4> b{};
    LittleEndianWriter w(b, 5);
    CHECK_FALSE(w.ok());
    LittleEndianReader r(b, 4);
    CHECK(r.ok());  // at the end: nothing to read yet
    r.u8();
    CHECK_FALSE(r.ok());
}
