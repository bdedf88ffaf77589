// DroneCAN transfer CRC against the specification's published values
// (protocols.md A2: CRC-16-CCITT-FALSE check value, libcanard's test vectors,
// and the signature seeds computed from the DSDL signatures).
#include <cstring>

#include "drivers/dronecan/crc16.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift::drivers::dronecan;

TEST_GROUP(DroneCanCrc){};

TEST(DroneCanCrc, CheckValueOfTheCatalogue) {
    const char* text = "123456789";
    const auto* bytes = reinterpret_cast<const std::uint8_t*>(text);
    CHECK_EQUAL(0x29B1, crc16Add(kCrc16Init, bytes, std::strlen(text)));
}

TEST(DroneCanCrc, ShortVectorAndIncrementalFeed) {
    const std::uint8_t abc[] = {'1', '2', '3'};
    CHECK_EQUAL(0x5BCE, crc16Add(kCrc16Init, abc, 3));
    // Feeding in pieces gives the same as feeding at once.
    std::uint16_t crc = crc16Add(kCrc16Init, abc, 1);
    crc = crc16Add(crc, abc + 1, 2);
    CHECK_EQUAL(0x5BCE, crc);
    CHECK_EQUAL(kCrc16Init, crc16Add(kCrc16Init, abc, 0));
}

TEST(DroneCanCrc, SignatureSeedsOfEscMessages) {
    // Seeds = CRC state after the 64-bit signature, LSB first (protocols.md A2/A4).
    CHECK_EQUAL(0xE4B8, crc16Signature(0x217F5C87D7EC951DULL));  // esc.RawCommand
    CHECK_EQUAL(0xF8B4, crc16Signature(0xCE0F9F621CF7E70BULL));  // esc.RPMCommand
    CHECK_EQUAL(0x1591, crc16Signature(0xA9AF28AEA2FBB254ULL));  // esc.Status
}
