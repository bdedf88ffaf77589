// DroneCAN ids, tail bytes, frames and message codecs against the
// specification (protocols.md A1-A5). Every expected byte is either a public
// worked frame (ISSUE68, SDP) or computed by hand in the comment above it.
#include <cmath>

#include "drivers/dronecan/crc16.hpp"
#include "drivers/dronecan/messages.hpp"
#include "drivers/dronecan/transport.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift::drivers::dronecan;
using rigidlift::hal::CanFrame;

TEST_GROUP(DroneCanMessages){};

TEST(DroneCanMessages, MessageIdComposeAndParse) {
    // ISSUE68: 0x1404067F = priority 0x14 (20) << 24 | 1030 (0x0406) << 8 | node 127 (0x7F).
    CHECK_EQUAL(0x1404067Fu, composeMessageId(20, 1030, 127));
    MessageId m;
    CHECK(parseMessageId(0x1404067Fu, m));
    CHECK_EQUAL(20, m.priority);
    CHECK_EQUAL(1030, m.data_type_id);
    CHECK_EQUAL(127, m.source_node);
    // SDP: NodeStatus from node 22 at priority 0 is (341 << 8) | 22 = 0x15516.
    CHECK_EQUAL(0x00015516u, composeMessageId(0, 341, 22));
    // Status 1034 = 0x040A from node 10 at LOW (24 = 0x18): 0x18040A0A.
    CHECK_EQUAL(0x18040A0Au, composeMessageId(24, 1034, 10));
    // A service frame (bit 7 set) is not a message.
    CHECK_FALSE(parseMessageId(0x1404068Fu, m));
}

TEST(DroneCanMessages, TailByte) {
    // 0xD3 = 1101 0011: start, end, toggle 0, transfer id 19 (ISSUE68).
    const Tail t = parseTail(0xD3);
    CHECK(t.start);
    CHECK(t.end);
    CHECK_FALSE(t.toggle);
    CHECK_EQUAL(19, t.transfer_id);
    CHECK_EQUAL(0xD3, makeTail(true, true, false, 19));
    // A middle frame with toggle 1, id 31: 0010 0000 | 11111 = 0x3F.
    CHECK_EQUAL(0x3F, makeTail(false, false, true, 31));
    // The last of three frames, toggle 0, id 0: 0100 0000 = 0x40.
    CHECK_EQUAL(0x40, makeTail(false, true, false, 0));
    // Forward distance mod 32: 31 -> 0 is one step ahead, 0 -> 31 is 31.
    CHECK_EQUAL(1, transferIdForwardDistance(31, 0));
    CHECK_EQUAL(31, transferIdForwardDistance(0, 31));
    CHECK_EQUAL(0, transferIdForwardDistance(7, 7));
}

TEST(DroneCanMessages, RawCommandPublicFrame) {
    // ISSUE68's frame: 0x1404067F: 13 5B 05 5F F3 C7 5D D3 = [5651, 5569, 4095, 7453].
    const int values[] = {5651, 5569, 4095, 7453};
    std::uint8_t payload[35];
    CHECK_EQUAL(7u, encodeRawCommand(values, 4, payload));  // 4 x 14 = 56 bits, TAO
    CanFrame frame;
    CHECK_EQUAL(1, encodeTransfer(composeMessageId(20, kRawCommandId, 127), kRawCommandSignature,
                                  payload, 7, 19, &frame, 1));
    const std::uint8_t expected[] = {0x13, 0x5B, 0x05, 0x5F, 0xF3, 0xC7, 0x5D, 0xD3};
    CHECK_EQUAL(0x1404067Fu, frame.id);
    CHECK_EQUAL(8, frame.size);
    for (int k = 0; k < 8; ++k) CHECK_EQUAL(expected[k], frame.data[k]);
    RawCommand decoded;
    CHECK(decodeRawCommand(expected, 7, decoded));
    CHECK_EQUAL(4, decoded.count);
    for (int k = 0; k < 4; ++k) CHECK_EQUAL(values[k], decoded.cmd[k]);
}

TEST(DroneCanMessages, RawCommandClampsAndRejectsWrongLengths) {
    // [8192, -9000] clamps to [8191, -8192]; 2 x 14 = 28 bits -> 4 bytes.
    // 8191 = 0x1FFF: stream bits 0..7 = 0xFF, bits 8..13 = 0x1F = 011111.
    // -8192 -> 14-bit 0x2000: bits 14..21 = 0x00, bits 22..27 = 0x20 = 100000.
    // byte1 = 011111|00 = 0x7C, byte2 = 000000|10 = 0x02, byte3 = 0000|pad = 0x00.
    const int values[] = {8192, -9000};
    std::uint8_t payload[35];
    CHECK_EQUAL(4u, encodeRawCommand(values, 2, payload));
    CHECK_EQUAL(0xFF, payload[0]);
    CHECK_EQUAL(0x7C, payload[1]);
    CHECK_EQUAL(0x02, payload[2]);
    CHECK_EQUAL(0x00, payload[3]);
    RawCommand decoded;
    CHECK(decodeRawCommand(payload, 4, decoded));
    CHECK_EQUAL(2, decoded.count);
    CHECK_EQUAL(8191, decoded.cmd[0]);
    CHECK_EQUAL(-8192, decoded.cmd[1]);
    // 8 bytes: floor(64 / 14) = 4 values need 7 bytes, not 8: a padded payload.
    const std::uint8_t eight[8] = {};
    CHECK_FALSE(decodeRawCommand(eight, 8, decoded));
    // 1 byte: 0 values need 0 bytes.
    CHECK_FALSE(decodeRawCommand(eight, 1, decoded));
    // 36 bytes: 20 values need 35; 36 holds floor(288 / 14) = 20 -> 35 != 36.
    const std::uint8_t big[36] = {};
    CHECK_FALSE(decodeRawCommand(big, 36, decoded));
}

TEST(DroneCanMessages, NodeStatusPublicAndHandVectors) {
    // SDP: node 22, uptime 28, rest 0 -> 1C 00 00 00 00 00 00 C0 (tid 0).
    NodeStatus s;
    s.uptime_sec = 28;
    std::uint8_t payload[7];
    CHECK_EQUAL(7u, encodeNodeStatus(s, payload));
    CanFrame frame;
    CHECK_EQUAL(1, encodeTransfer(composeMessageId(0, kNodeStatusId, 22), kNodeStatusSignature,
                                  payload, 7, 0, &frame, 1));
    const std::uint8_t sdp[] = {0x1C, 0, 0, 0, 0, 0, 0, 0xC0};
    CHECK_EQUAL(0x00015516u, frame.id);
    for (int k = 0; k < 8; ++k) CHECK_EQUAL(sdp[k], frame.data[k]);
    // By hand: uptime 1 -> 01 00 00 00; health ERROR (2), mode INITIALIZATION
    // (1), sub_mode 0 -> byte 4 = 2 << 6 | 1 << 3 = 0x88; vendor 0x1234 -> 34 12.
    s = NodeStatus{1, 2, 1, 0, 0x1234};
    encodeNodeStatus(s, payload);
    const std::uint8_t hand[] = {0x01, 0x00, 0x00, 0x00, 0x88, 0x34, 0x12};
    for (int k = 0; k < 7; ++k) CHECK_EQUAL(hand[k], payload[k]);
    NodeStatus d;
    CHECK(decodeNodeStatus(hand, 7, d));
    CHECK_EQUAL(1u, d.uptime_sec);
    CHECK_EQUAL(2, d.health);
    CHECK_EQUAL(1, d.mode);
    CHECK_EQUAL(0, d.sub_mode);
    CHECK_EQUAL(0x1234, d.vendor_specific_status_code);
    CHECK_FALSE(decodeNodeStatus(hand, 6, d));
}

TEST(DroneCanMessages, ArmingStatus) {
    // One uint8: FULLY_ARMED 255 -> FF; single frame tail 0xC0 | tid 5 = 0xC5.
    std::uint8_t payload[1];
    CHECK_EQUAL(1u, encodeArmingStatus(kArmingFullyArmed, payload));
    CanFrame frame;
    CHECK_EQUAL(1, encodeTransfer(composeMessageId(7, kArmingStatusId, 1), kArmingStatusSignature,
                                  payload, 1, 5, &frame, 1));
    // 7 << 24 | 1100 (0x044C) << 8 | 1 = 0x07044C01.
    CHECK_EQUAL(0x07044C01u, frame.id);
    CHECK_EQUAL(2, frame.size);
    CHECK_EQUAL(0xFF, frame.data[0]);
    CHECK_EQUAL(0xC5, frame.data[1]);
    std::uint8_t status = 1;
    CHECK(decodeArmingStatus(payload, 1, status));
    CHECK_EQUAL(255, status);
    CHECK_FALSE(decodeArmingStatus(payload, 2, status));
}

TEST(DroneCanMessages, Float16) {
    // binary16: 1.0 = 0x3C00, -2.0 = 0xC000, 65504 = 0x7BFF (largest), 2^-24 =
    // 0x0001 (smallest subnormal), 1e6 overflows to +inf 0x7C00.
    CHECK_EQUAL(0x3C00, floatToHalf(1.0f));
    CHECK_EQUAL(0xC000, floatToHalf(-2.0f));
    CHECK_EQUAL(0x7BFF, floatToHalf(65504.0f));
    CHECK_EQUAL(0x0001, floatToHalf(std::ldexp(1.0f, -24)));
    CHECK_EQUAL(0x7C00, floatToHalf(1e6f));
    CHECK_EQUAL(0x0000, floatToHalf(0.0f));
    // Ties to even: 0.5 = 0x3800, its ulp is 2^-11. 0.5 + 2^-12 is halfway
    // between 0x3800 and 0x3801 -> 0x3800; 0.5 + 3 * 2^-12 between 0x3801 and
    // 0x3802 -> 0x3802.
    CHECK_EQUAL(0x3800, floatToHalf(0.5f + std::ldexp(1.0f, -12)));
    CHECK_EQUAL(0x3802, floatToHalf(0.5f + 3 * std::ldexp(1.0f, -12)));
    DOUBLES_EQUAL(65504.0, halfToFloat(0x7BFF), 0.0);
    DOUBLES_EQUAL(-2.0, halfToFloat(0xC000), 0.0);
    DOUBLES_EQUAL(std::ldexp(1.0, -24), halfToFloat(0x0001), 0.0);
    CHECK(std::isinf(halfToFloat(0x7C00)));
    CHECK(std::isnan(halfToFloat(0x7E00)));
}

namespace {

// esc.Status by hand: error_count 0x01020304 -> 04 03 02 01; voltage 16.0 =
// 2^4 -> exponent 19 -> 0x4C00 -> 00 4C; current 2.5 = 1.25 * 2^1 -> 0x4000 |
// 0.25 * 1024 -> 0x4100 -> 00 41; temperature 300 K = 1.171875 * 2^8 ->
// 23 << 10 | 176 = 0x5CB0 -> B0 5C; rpm 10000 = 0x02710 at bit 80: 10 27, then
// 2 bits 00 (bits 96, 97); power 50 = 0110010 (bits 98..104); esc_index 3 =
// 00011 (bits 105..109). Byte 12 = 00|011001 = 0x19, byte 13 = 0|00011|00 = 0x0C.
const std::uint8_t kStatusPayload[14] = {0x04, 0x03, 0x02, 0x01, 0x00, 0x4C, 0x00,
                                         0x41, 0xB0, 0x5C, 0x10, 0x27, 0x19, 0x0C};

EscStatus handStatus() {
    EscStatus s;
    s.error_count = 0x01020304;
    s.voltage = 16.0f;
    s.current = 2.5f;
    s.temperature = 300.0f;
    s.rpm = 10000;
    s.power_rating_pct = 50;
    s.esc_index = 3;
    return s;
}

}  // namespace

TEST(DroneCanMessages, EscStatusHandVector) {
    std::uint8_t payload[14];
    CHECK_EQUAL(14u, encodeEscStatus(handStatus(), payload));
    for (int k = 0; k < 14; ++k) CHECK_EQUAL(kStatusPayload[k], payload[k]);
    EscStatus d;
    CHECK(decodeEscStatus(kStatusPayload, 14, d));
    CHECK_EQUAL(0x01020304u, d.error_count);
    DOUBLES_EQUAL(16.0, d.voltage, 0.0);
    DOUBLES_EQUAL(2.5, d.current, 0.0);
    DOUBLES_EQUAL(300.0, d.temperature, 0.0);
    CHECK_EQUAL(10000, d.rpm);
    CHECK_EQUAL(50, d.power_rating_pct);
    CHECK_EQUAL(3, d.esc_index);
    CHECK_FALSE(decodeEscStatus(kStatusPayload, 13, d));
    // rpm -1 -> 18 bits all ones: FF FF and bits 96, 97 = 11 -> byte 12 = 0xC0.
    EscStatus n;
    n.rpm = -1;
    encodeEscStatus(n, payload);
    CHECK_EQUAL(0xFF, payload[10]);
    CHECK_EQUAL(0xFF, payload[11]);
    CHECK_EQUAL(0xC0, payload[12]);
    CHECK_EQUAL(0x00, payload[13]);
    CHECK(decodeEscStatus(payload, 14, d));
    CHECK_EQUAL(-1, d.rpm);
}

TEST(DroneCanMessages, EscStatusMultiFrameWithSignatureSeededCrc) {
    // Seeds from protocols.md A2 (signature only, LSB first): Status 0x1591,
    // NodeStatus 0xBE5F, RawCommand 0xE4B8.
    CHECK_EQUAL(0x1591, crc16Signature(kEscStatusSignature));
    CHECK_EQUAL(0xBE5F, crc16Signature(kNodeStatusSignature));
    CHECK_EQUAL(0xE4B8, crc16Signature(kRawCommandSignature));
    // 14 bytes + 2 CRC = 16 -> ceil(16 / 7) = 3 frames of 7, 7, 2 data bytes.
    CHECK_EQUAL(3, framesForPayload(14));
    CHECK_EQUAL(1, framesForPayload(7));
    CHECK_EQUAL(2, framesForPayload(8));  // 10 bytes -> 7 + 3
    CanFrame frames[3];
    CHECK_EQUAL(0, encodeTransfer(0, kEscStatusSignature, kStatusPayload, 14, 9, frames, 2));
    CHECK_EQUAL(3, encodeTransfer(composeMessageId(24, kEscStatusId, 10), kEscStatusSignature,
                                  kStatusPayload, 14, 9, frames, 3));
    // The CRC continues from the spec's seed 0x1591 over the payload; low byte first.
    const std::uint16_t crc = crc16Add(0x1591, kStatusPayload, 14);
    CHECK_EQUAL(8, frames[0].size);
    CHECK_EQUAL(crc & 0xFF, frames[0].data[0]);
    CHECK_EQUAL(crc >> 8, frames[0].data[1]);
    for (int k = 0; k < 5; ++k) CHECK_EQUAL(kStatusPayload[k], frames[0].data[2 + k]);
    CHECK_EQUAL(0x89, frames[0].data[7]);  // start, toggle 0, tid 9
    CHECK_EQUAL(8, frames[1].size);
    for (int k = 0; k < 7; ++k) CHECK_EQUAL(kStatusPayload[5 + k], frames[1].data[k]);
    CHECK_EQUAL(0x29, frames[1].data[7]);  // toggle 1, tid 9
    CHECK_EQUAL(3, frames[2].size);
    CHECK_EQUAL(0x19, frames[2].data[0]);
    CHECK_EQUAL(0x0C, frames[2].data[1]);
    CHECK_EQUAL(0x49, frames[2].data[2]);  // end, toggle 0, tid 9
    for (const CanFrame& f : frames) CHECK_EQUAL(0x18040A0Au, f.id);
}
