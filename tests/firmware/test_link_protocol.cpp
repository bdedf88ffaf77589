// Link protocol: CRC-32C and FNV-1a against published vectors, the byte layout
// against PROTOCOL.md (hand-built vectors), round trips of every message, and
// every rejection reason of decode().
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "firmware/crc32c.hpp"
#include "firmware/link_protocol.hpp"

#include "link_test_auth.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift::firmware;
using namespace rigidlift::firmware::link;
using rigidlift::test::kTestSession;
using rigidlift::test::signedFor;
using rigidlift::test::testMacKey;

namespace {

using Bytes = std::vector<std::uint8_t>;

std::span<const std::uint8_t> textBytes(const char* text) {
    return {reinterpret_cast<const std::uint8_t*>(text), std::strlen(text)};
}

constexpr std::uint64_t kHash = 0x1122334455667788ull;

// The test datagrams are signed for vehicle 2 (the ground station's for the leader, 1).
constexpr std::uint16_t kReceiver = 2;
std::uint16_t receiverOf(std::uint16_t sender) {
    return sender == kGroundStationId ? 1 : kReceiver;
}

SendHeader header(std::uint16_t sender = 1, std::uint32_t sequence = 0x01020304u) {
    return signedFor(SendHeader{sender, sequence, kHash, 1'234'567'890}, receiverOf(sender));
}

SendHeader header(const SendHeader& plain) {
    return signedFor(plain, receiverOf(plain.sender_id));
}

// Decodes as a tool would (decodeUnverified) and, whenever that accepts,
// checks that the receiver's decode, which verifies the MAC under the key of
// the direction, accepts it too.
DecodeResult decodeChecked(std::span<const std::uint8_t> b) {
    const DecodeResult r = decodeUnverified(b);
    if (r.ok())
        CHECK_TEXT(decode(b, r.header.team_hash,
                          testMacKey(r.header.sender_id, receiverOf(r.header.sender_id)))
                       .ok(),
                   "decodeUnverified accepts what the MAC check refuses");
    return r;
}
DecodeResult decodeChecked(std::span<const std::uint8_t> b, std::uint64_t hash) {
    const DecodeResult r = decodeUnverified(b, hash);
    if (r.ok())
        CHECK_TEXT(
            decode(b, hash, testMacKey(r.header.sender_id, receiverOf(r.header.sender_id))).ok(),
            "decodeUnverified accepts what the MAC check refuses");
    return r;
}

GroundToLeader sampleGroundToLeader() {
    GroundToLeader m;
    // Values with long binary expansions, a negative zero and a subnormal: an
    // exact round trip of these means the full binary64 pattern travelled.
    m.mocap_position = {0.1, -2.0 / 3.0, 1.0e-300};
    m.mocap_yaw = -M_PI;
    m.mocap_age = 4'999'999;
    m.mocap_valid = true;
    m.ref_position = {1.0 / 7.0, -0.0, 0.6};
    m.ref_velocity = {std::numeric_limits<double>::denorm_min(), 0.25, -0.3};
    m.ref_acceleration = {std::numeric_limits<double>::max(), 1e-3, -9.81};
    m.ref_jerk = {0.0, -1e10, 3.3};
    m.ref_yaw = 0.7853981633974483;
    m.ref_yaw_rate = -0.01;
    return m;
}

FollowerCommand sampleFollowerCommand() {
    FollowerCommand m;
    m.target_id = 2;
    m.u = {13.0 / 3.0, 0.1, -0.2 / 7.0, 1e-4};  // none exact in float32
    m.leader_mode = Mode::kFlying;
    m.motors_enabled = true;
    m.kill = false;
    return m;
}

FollowerHealth sampleFollowerHealth() {
    FollowerHealth m;
    m.mode = Mode::kLanding;
    m.imu_healthy = true;
    m.mixer_saturated = true;
    m.esc_fault = rigidlift::hal::EscFault::kBusOff;  // the last code, 4
    m.last_command_sequence = 0xFFFFFFFEu;
    m.commands_received = 123456;
    m.command_age = 1'500'000;
    m.params_revision = 0xFFFFFFFFu;
    return m;
}

link::FollowerParams sampleFollowerParams() {
    link::FollowerParams m;
    m.target_id = 3;
    m.revision = 7;
    m.command_timeout = 20'000'000;
    m.command_hold = 2.0 / 3.0;  // not exact in binary: the full pattern must travel
    m.idle_command = 0.3;        // the range's top end
    return m;
}

ParamChanged sampleParamChanged() {
    ParamChanged m;
    m.revision = 2;
    m.tick = 10'001;
    m.width = 3;
    const char name[] = "control.kp";
    for (std::size_t k = 0; k + 1 < sizeof name; ++k) m.name[k] = name[k];
    m.old_value = {6.9, 5.56, 35.0, 0.0};
    m.new_value = {7.0, 5.56, 35.0, 0.0};
    return m;
}

FollowerInertial sampleFollowerInertial() {
    FollowerInertial m;
    // None exact in float32; the ends of the ranges are (35, 157).
    m.gyro = {0.1, -2.0 / 3.0, 35.0};
    m.accel = {-0.3, 1.0 / 7.0, -157.0};
    m.sample_age = 100'000'000;  // kMaxInertialAge, the range's top end
    m.sample_sequence = 0xFFFFFFFFu;
    m.imu_healthy = true;
    return m;
}

Telemetry sampleTelemetry() {
    Telemetry m;
    m.mode = Mode::kFailsafe;
    m.position = {0.1, 0.2, 0.3};
    m.velocity = {-0.4, 0.5, -0.6};
    m.attitude = {0.01, -0.02, 3.0};
    m.position_error = {1e-3, -2e-3, 3e-3};
    m.follower_count = 3;
    m.followers[0] = {2, true, 1};
    m.followers[1] = {3, false, kNeverHeardMs};
    m.followers[2] = {65535, true, 0};
    m.followers[1].esc_fault = rigidlift::hal::EscFault::kMissing;
    m.followers[2].params_confirmed = true;
    m.failures = kFailImu | kFailEsc | kFailParams;
    m.standby_lane = true;  // standby_ready clear: the two bits travel apart
    m.param_revision = 0x89ABCDEFu;
    m.links = {1, 2, 3, 4, 5, 6, 7, 8, 9};
    m.timing = {0x0123456789ABCDEFull, 42, 87'000};
    return m;
}

template <class T>
Bytes encoded(const T& m, const SendHeader& h = header()) {
    Bytes out(kMaxDatagramSize);
    const std::size_t n = encode(m, h, out);
    CHECK_TEXT(n > 0, "encode failed");
    out.resize(n);
    return out;
}

// Recomputes the CRC after a deliberate edit, as anyone can (a forger too).
void refixCrc(Bytes& b) {
    const std::uint32_t crc = crc32c(std::span<const std::uint8_t>(b).first(b.size() - 4));
    for (int k = 0; k < 4; ++k) b[b.size() - 4 + k] = static_cast<std::uint8_t>(crc >> (8 * k));
}

// Recomputes the MAC (as the key holder would: the key of the direction the
// header names) and then the CRC after a deliberate edit, so that the check
// under test is reached instead of the MAC or CRC check.
void reseal(Bytes& b) {
    if (b.size() >= kMinMessageSize) {
        const auto sender = static_cast<std::uint16_t>(b[8] | (b[9] << 8));
        const std::size_t mac_at = b.size() - 4 - kMacBytes;
        const MacTag tag = computeMac(testMacKey(sender, receiverOf(sender)),
                                      std::span<const std::uint8_t>(b).first(mac_at));
        std::copy(tag.begin(), tag.end(), b.begin() + static_cast<std::ptrdiff_t>(mac_at));
    }
    refixCrc(b);
}

void expectStatus(DecodeStatus expected, const Bytes& b) {
    const DecodeResult r = decodeChecked(b);
    STRCMP_EQUAL(toString(expected), toString(r.status));
    if (expected != DecodeStatus::kOk) CHECK(std::holds_alternative<std::monostate>(r.message));
}

// Float32 round to nearest: |x - float(x)| <= 2^-24 |x| for x in the normal range.
void checkFloat32(double expected, double actual) {
    DOUBLES_EQUAL(expected, actual, std::ldexp(std::fabs(expected), -24));
}

void checkVec(const Vec3Wire& a, const Vec3Wire& b) {
    // Exact: bit patterns, so that -0.0 and 0.0 differ.
    for (int k = 0; k < 3; ++k)
        CHECK_EQUAL(std::bit_cast<std::uint64_t>(a[k]), std::bit_cast<std::uint64_t>(b[k]));
}

}  // namespace

TEST_GROUP(Crc32c){};

TEST(Crc32c, CheckValueOfTheCatalogue) {
    CHECK_EQUAL(0xE3069283u, crc32c(textBytes("123456789")));
}

TEST(Crc32c, Rfc3720AppendixB4Vectors) {
    std::array<std::uint8_t, 32> b{};
    CHECK_EQUAL(0x8A9136AAu, crc32c(b));
    b.fill(0xFF);
    CHECK_EQUAL(0x62A8AB43u, crc32c(b));
    for (int k = 0; k < 32; ++k) b[k] = static_cast<std::uint8_t>(k);
    CHECK_EQUAL(0x46DD794Eu, crc32c(b));
    for (int k = 0; k < 32; ++k) b[k] = static_cast<std::uint8_t>(31 - k);
    CHECK_EQUAL(0x113FDB5Cu, crc32c(b));
}

TEST(Crc32c, IncrementalFeedEqualsOneShot) {
    const auto text = textBytes("123456789");
    std::uint32_t state = crc32cUpdate(kCrc32cInit, text.first(4));
    state = crc32cUpdate(state, text.subspan(4));
    CHECK_EQUAL(0xE3069283u, state ^ kCrc32cFinalXor);
    CHECK_EQUAL(0u, crc32c({}));  // init and final XOR cancel on no data
}

// crc32cUpdate picks a path (the CPU's instruction or slicing-by-8); each
// path is held to the catalogue's values on its own, so the portable one stays
// tested on a CPU that has the instruction.
using CrcUpdate = std::uint32_t (*)(std::uint32_t, std::span<const std::uint8_t>) noexcept;
const std::array<std::pair<const char*, CrcUpdate>, 3> kCrcPaths = {{
    {"portable (slicing-by-8)", &crc32cUpdatePortable},
    {"bytewise", &crc32cUpdateBytewise},
    {"hardware (or its fallback)", &crc32cUpdateHardware},
}};

// The definition itself, one bit at a time (reflected polynomial 0x82F63B78,
// RFC 3720 B.4): the reference no table or instruction shares any code with.
std::uint32_t crc32cBitwise(std::span<const std::uint8_t> data) {
    std::uint32_t crc = 0xFFFFFFFFu;
    for (const std::uint8_t byte : data) {
        crc ^= byte;
        for (int bit = 0; bit < 8; ++bit) crc = (crc >> 1) ^ (0x82F63B78u & (0u - (crc & 1u)));
    }
    return crc ^ 0xFFFFFFFFu;
}

TEST(Crc32c, EveryPathGivesTheCatalogueValues) {
    std::array<std::uint8_t, 32> zeros{}, ones{}, up{}, down{};
    ones.fill(0xFF);
    for (int k = 0; k < 32; ++k) {
        up[k] = static_cast<std::uint8_t>(k);
        down[k] = static_cast<std::uint8_t>(31 - k);
    }
    for (const auto& [name, update] : kCrcPaths) {
        const auto finished = [&](std::span<const std::uint8_t> d) {
            return update(kCrc32cInit, d) ^ kCrc32cFinalXor;
        };
        CHECK_EQUAL_TEXT(0xE3069283u, finished(textBytes("123456789")), name);
        CHECK_EQUAL_TEXT(0x8A9136AAu, finished(zeros), name);
        CHECK_EQUAL_TEXT(0x62A8AB43u, finished(ones), name);
        CHECK_EQUAL_TEXT(0x46DD794Eu, finished(up), name);
        CHECK_EQUAL_TEXT(0x113FDB5Cu, finished(down), name);
    }
}

TEST(Crc32c, EveryPathAgreesWithTheBitwiseDefinitionAtEveryLengthAndOffset) {
    // Lengths 0..300 (the 8-byte blocks and every tail), starting at each
    // offset 0..7 of a buffer (loads need not be aligned), fed whole and in
    // two pieces split anywhere.
    std::array<std::uint8_t, 320> bytes{};
    std::uint32_t x = 0x12345678u;
    for (auto& b : bytes) {
        x = x * 1664525u + 1013904223u;  // Numerical Recipes' LCG: any bytes will do
        b = static_cast<std::uint8_t>(x >> 24);
    }
    UT_PRINT(crc32cHardwareAvailable() ? "CRC-32C instruction: available"
                                       : "CRC-32C instruction: not available (fallback)");
    for (std::size_t offset = 0; offset < 8; ++offset) {
        for (std::size_t length = 0; length <= 300; ++length) {
            const auto data = std::span<const std::uint8_t>(bytes).subspan(offset, length);
            const std::uint32_t expected = crc32cBitwise(data);
            for (const auto& [name, update] : kCrcPaths) {
                CHECK_EQUAL_TEXT(expected, update(kCrc32cInit, data) ^ kCrc32cFinalXor, name);
                const std::size_t cut = (length * 5) / 7;
                const std::uint32_t split =
                    update(update(kCrc32cInit, data.first(cut)), data.subspan(cut));
                CHECK_EQUAL_TEXT(expected, split ^ kCrc32cFinalXor, name);
            }
            CHECK_EQUAL(expected, crc32c(data));
        }
    }
}

TEST_GROUP(TeamFileHash){};

TEST(TeamFileHash, Fnv1a64PublishedVectors) {
    // Fowler-Noll-Vo reference test vectors for FNV-1a 64.
    CHECK_EQUAL(0xcbf29ce484222325ull, teamFileHash(std::span<const std::uint8_t>{}));
    CHECK_EQUAL(0xaf63dc4c8601ec8cull, teamFileHash(textBytes("a")));
    CHECK_EQUAL(0x85944171f73967e8ull, teamFileHash(textBytes("foobar")));
}

TEST(TeamFileHash, OneChangedByteChangesTheHash) {
    const std::uint64_t lf = teamFileHash(textBytes("mass = 0.453\n"));
    CHECK(lf != teamFileHash(textBytes("mass = 0.454\n")));
    CHECK(lf != teamFileHash(textBytes("mass = 0.453\r\n")));
}

TEST_GROUP(LinkLayout){};

TEST(LinkLayout, FollowerCommandBytesMatchProtocolMd) {
    FollowerCommand m;
    m.target_id = 2;
    m.u = {14.5, 0.25, -0.125, 0.0625};  // exact in float32
    m.leader_mode = Mode::kFlying;
    m.motors_enabled = true;
    // Written out by hand from the header, FollowerCommand and AuthFields
    // tables of PROTOCOL.md; the MAC and CRC computed independently in Python
    // (tests/firmware/protocol_vectors.py, which recomputes every vector here)
    // (hashlib.blake2b keyed with the crypto_kdf subkey for 1 -> 2, itself
    // blake2b(key=team key, salt=subkey id, person="rlnk-mac"); a bitwise CRC-32C).
    const Bytes expected = {
        0x52, 0x4C, 0x4E, 0x4B,                          // 0 magic "RLNK"
        0x07,                                            // 4 version
        0x03,                                            // 5 type FollowerCommand
        0x01,                                            // 6 flags: auth fields and MAC follow
        0x28,                                            // 7 auth tag length 40
        0x01, 0x00,                                      // 8 sender id 1
        0x14, 0x00,                                      // 10 payload length 20
        0x04, 0x03, 0x02, 0x01,                          // 12 sequence 0x01020304
        0x88, 0x77, 0x66, 0x55, 0x44, 0x33, 0x22, 0x11,  // 16 team hash
        0xD2, 0x02, 0x96, 0x49, 0x00, 0x00, 0x00, 0x00,  // 24 timestamp 1234567890 ns
        0x02, 0x00,                                      // +0 target id 2
        0x02,                                            // +2 mode flying
        0x01,                                            // +3 flags: motors enabled
        0x00, 0x00, 0x68, 0x41,                          // +4 f = 14.5f
        0x00, 0x00, 0x80, 0x3E,                          // +8 tau_x = 0.25f
        0x00, 0x00, 0x00, 0xBE,                          // +12 tau_y = -0.125f
        0x00, 0x00, 0x80, 0x3D,                          // +16 tau_z = 0.0625f
        0x01, 0x0A, 0x51, 0xE5, 0xA5, 0x10, 0x55, 0x5E,  // auth +0 session
        0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,  // auth +8 echo session: none yet
        0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,  // auth +16 echo timestamp
        0xBB, 0x33, 0x86, 0x28, 0xA4, 0x07, 0x7D, 0x8B,  // MAC (keyed BLAKE2b-128)
        0x80, 0x0E, 0xE0, 0x0F, 0x99, 0x8B, 0xD4, 0xCF,  //
        0x54, 0xB1, 0xD7, 0x22,                          // CRC-32C 0x22D7B154
    };
    const Bytes actual = encoded(m);
    CHECK_EQUAL(expected.size(), actual.size());
    CHECK_EQUAL(messageSize(MessageType::kFollowerCommand), actual.size());
    for (std::size_t k = 0; k < expected.size(); ++k) {
        const std::string what = "byte " + std::to_string(k);
        CHECK_EQUAL_TEXT(expected[k], actual[k], what.c_str());
    }
    const DecodeResult r = decodeChecked(expected, kHash);
    CHECK(r.ok());
    const auto* c = r.get<FollowerCommand>();
    CHECK(c != nullptr);
    DOUBLES_EQUAL(-0.125, c->u[2], 0.0);
}

TEST(LinkLayout, GroundCommandBytesMatchProtocolMd) {
    const Bytes expected = {
        0x52, 0x4C, 0x4E, 0x4B, 0x07, 0x02, 0x01, 0x28,  // magic, version 7, GroundCommand, auth 40
        0x00, 0x00, 0x05, 0x00,                          // sender 0 (ground), length 5
        0x07, 0x00, 0x00, 0x00,                          // sequence 7
        0x88, 0x77, 0x66, 0x55, 0x44, 0x33, 0x22, 0x11,  // team hash
        0x00, 0xF2, 0x05, 0x2A, 0x01, 0x00, 0x00, 0x00,  // timestamp 5 s
        0x2A, 0x00, 0x00, 0x00,                          // +0 command sequence 42
        0x05,                                            // +4 command kill
        0x01, 0x0A, 0x51, 0xE5, 0xA5, 0x10, 0x55, 0x5E,  // session
        0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,  // echo session
        0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,  // echo timestamp
        0x3D, 0xE0, 0xA2, 0x60, 0xA2, 0x46, 0x34, 0xB2,  // MAC, key of 0 -> 1
        0xCC, 0x4C, 0x52, 0xFD, 0xFA, 0x83, 0x16, 0xEB,  //
        0xD7, 0x9D, 0x27, 0x34,                          // CRC-32C 0x34279DD7
    };
    const Bytes actual = encoded(GroundCommand{42, Command::kKill},
                                 header(SendHeader{kGroundStationId, 7, kHash, 5'000'000'000}));
    CHECK(expected == actual);
}

TEST(LinkLayout, FollowerParamsBytesMatchProtocolMd) {
    link::FollowerParams m;
    m.target_id = 2;
    m.revision = 3;
    m.command_timeout = 20'000'000;  // 20 ms
    m.command_hold = 2.0;
    m.idle_command = 0.05;
    // From the header, FollowerParams and AuthFields tables of PROTOCOL.md
    // (Python's struct.pack('<HIqdd', ...), hashlib.blake2b, a bitwise CRC-32C).
    const Bytes expected = {
        0x52, 0x4C, 0x4E, 0x4B, 0x07, 0x06, 0x01, 0x28,  // magic, version 7, FollowerParams
        0x01, 0x00, 0x1E, 0x00,                          // sender 1, length 30
        0x04, 0x03, 0x02, 0x01,                          // sequence 0x01020304
        0x88, 0x77, 0x66, 0x55, 0x44, 0x33, 0x22, 0x11,  // team hash
        0xD2, 0x02, 0x96, 0x49, 0x00, 0x00, 0x00, 0x00,  // timestamp 1234567890 ns
        0x02, 0x00,                                      // +0 target id 2
        0x03, 0x00, 0x00, 0x00,                          // +2 revision 3
        0x00, 0x2D, 0x31, 0x01, 0x00, 0x00, 0x00, 0x00,  // +6 command timeout 20000000 ns
        0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x40,  // +14 command hold 2.0 s
        0x9A, 0x99, 0x99, 0x99, 0x99, 0x99, 0xA9, 0x3F,  // +22 idle command 0.05
        0x01, 0x0A, 0x51, 0xE5, 0xA5, 0x10, 0x55, 0x5E,  // session
        0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,  // echo session
        0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,  // echo timestamp
        0x43, 0x64, 0xED, 0x5A, 0xAA, 0x5C, 0x63, 0xCC,  // MAC, key of 1 -> 2
        0x46, 0x67, 0xD3, 0x43, 0xAA, 0xB8, 0xF9, 0x6C,  //
        0x9E, 0xC8, 0xD6, 0xE4,                          // CRC-32C 0xE4D6C89E
    };
    CHECK(expected == encoded(m));
    const DecodeResult r = decodeChecked(expected, kHash);
    CHECK(r.ok());
    CHECK_EQUAL(20'000'000, r.get<link::FollowerParams>()->command_timeout);
}

TEST(LinkLayout, FollowerInertialBytesMatchProtocolMd) {
    FollowerInertial m;
    m.gyro = {0.5, -0.25, 0.125};    // rad/s, exact in float32
    m.accel = {0.75, -1.5, 9.8125};  // m/s^2, exact in float32
    m.sample_age = 250'000;          // 0.25 ms
    m.sample_sequence = 0x010203FBu;
    m.imu_healthy = true;
    // From the header, FollowerInertial and AuthFields tables of PROTOCOL.md
    // (Python's struct.pack('<ffffffqIB', ...), hashlib.blake2b keyed with the
    // subkey of follower 2 -> leader 1, a bitwise CRC-32C).
    const Bytes expected = {
        0x52, 0x4C, 0x4E, 0x4B, 0x07, 0x08, 0x01, 0x28,  // magic, version 7, FollowerInertial
        0x02, 0x00, 0x25, 0x00,                          // sender 2, length 37
        0x04, 0x03, 0x02, 0x01,                          // sequence 0x01020304
        0x88, 0x77, 0x66, 0x55, 0x44, 0x33, 0x22, 0x11,  // team hash
        0xD2, 0x02, 0x96, 0x49, 0x00, 0x00, 0x00, 0x00,  // timestamp 1234567890 ns
        0x00, 0x00, 0x00, 0x3F,                          // +0 gyro_x 0.5f
        0x00, 0x00, 0x80, 0xBE,                          // +4 gyro_y -0.25f
        0x00, 0x00, 0x00, 0x3E,                          // +8 gyro_z 0.125f
        0x00, 0x00, 0x40, 0x3F,                          // +12 accel_x 0.75f
        0x00, 0x00, 0xC0, 0xBF,                          // +16 accel_y -1.5f
        0x00, 0x00, 0x1D, 0x41,                          // +20 accel_z 9.8125f
        0x90, 0xD0, 0x03, 0x00, 0x00, 0x00, 0x00, 0x00,  // +24 sample age 250000 ns
        0xFB, 0x03, 0x02, 0x01,                          // +32 sample sequence
        0x01,                                            // +36 flags: imu healthy
        0x01, 0x0A, 0x51, 0xE5, 0xA5, 0x10, 0x55, 0x5E,  // session
        0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,  // echo session
        0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,  // echo timestamp
        0xC9, 0x76, 0x48, 0x82, 0x9C, 0xE4, 0x68, 0x50,  // MAC, key of 2 -> 1
        0x06, 0xBA, 0x54, 0x3E, 0x1B, 0x4D, 0x9C, 0xB1,  //
        0x52, 0x6D, 0x01, 0xFF,                          // CRC-32C 0xFF016D52
    };
    const SendHeader h = signedFor(SendHeader{2, 0x01020304u, kHash, 1'234'567'890}, 1);
    CHECK(expected == encoded(m, h));
    const DecodeResult r = decode(expected, kHash, testMacKey(2, 1));
    CHECK(r.ok());
    const auto* d = r.get<FollowerInertial>();
    CHECK(d != nullptr);
    DOUBLES_EQUAL(9.8125, d->accel[2], 0.0);
    CHECK_EQUAL(0x010203FBu, d->sample_sequence);
    CHECK(d->imu_healthy);
}

TEST(LinkLayout, MessageSizesAreTheTablesTotals) {
    // PROTOCOL.md, "Datagram": header 32 + payload + auth fields 24 + MAC 16 + CRC 4.
    CHECK_EQUAL(229u, messageSize(MessageType::kGroundToLeader));
    CHECK_EQUAL(81u, messageSize(MessageType::kGroundCommand));
    CHECK_EQUAL(96u, messageSize(MessageType::kFollowerCommand));
    CHECK_EQUAL(113u, messageSize(MessageType::kFollowerHealth));
    CHECK_EQUAL(448u, messageSize(MessageType::kTelemetry));
    CHECK_EQUAL(106u, messageSize(MessageType::kFollowerParams));
    CHECK_EQUAL(185u, messageSize(MessageType::kParamChanged));
    CHECK_EQUAL(113u, messageSize(MessageType::kFollowerInertial));
    CHECK_EQUAL(0u, messageSize(static_cast<MessageType>(9)));
    CHECK_EQUAL(0u, messageSize(static_cast<MessageType>(0)));
}

TEST_GROUP(LinkRoundTrip){};

TEST(LinkRoundTrip, HeaderFieldsTravelExactly) {
    const SendHeader h = header(
        SendHeader{65535, 0xFFFFFFFFu, 0xFEDCBA9876543210ull, -42});  // a clock may be negative
    const DecodeResult r = decodeChecked(encoded(GroundCommand{1, Command::kArm}, h));
    CHECK(r.ok());
    CHECK_EQUAL(kProtocolVersion, r.header.version);
    CHECK(r.header.type == MessageType::kGroundCommand);
    CHECK_EQUAL(kFlagAuthTagFollows, r.header.flags);
    CHECK_EQUAL(40, r.header.auth_tag_length);
    CHECK_EQUAL(kTestSession, r.auth.session);
    CHECK_EQUAL(65535, r.header.sender_id);
    CHECK_EQUAL(0xFFFFFFFFu, r.header.sequence);
    CHECK_EQUAL(0xFEDCBA9876543210ull, r.header.team_hash);
    CHECK_EQUAL(-42, r.header.timestamp);
    CHECK_EQUAL(5u, r.header.payload_length);  // PROTOCOL.md, GroundCommand
}

TEST(LinkRoundTrip, GroundToLeaderIsExact) {
    const GroundToLeader m = sampleGroundToLeader();
    const DecodeResult r = decodeChecked(encoded(m), kHash);
    CHECK(r.ok());
    const auto* d = r.get<GroundToLeader>();
    CHECK(d != nullptr);
    checkVec(m.mocap_position, d->mocap_position);
    checkVec({m.mocap_yaw, m.ref_yaw, m.ref_yaw_rate}, {d->mocap_yaw, d->ref_yaw, d->ref_yaw_rate});
    CHECK_EQUAL(m.mocap_age, d->mocap_age);
    CHECK(d->mocap_valid);
    checkVec(m.ref_position, d->ref_position);
    checkVec(m.ref_velocity, d->ref_velocity);
    checkVec(m.ref_acceleration, d->ref_acceleration);
    checkVec(m.ref_jerk, d->ref_jerk);
    GroundToLeader invalid = m;
    invalid.mocap_valid = false;
    CHECK_FALSE(decodeChecked(encoded(invalid)).get<GroundToLeader>()->mocap_valid);
}

TEST(LinkRoundTrip, GroundCommandEveryKind) {
    for (const Command c :
         {Command::kArm, Command::kTakeoff, Command::kLand, Command::kDisarm, Command::kKill}) {
        const DecodeResult r = decodeChecked(encoded(GroundCommand{0xDEADBEEFu, c}));
        CHECK(r.ok());
        CHECK(r.get<GroundCommand>()->command == c);
        CHECK_EQUAL(0xDEADBEEFu, r.get<GroundCommand>()->command_sequence);
    }
}

TEST(LinkRoundTrip, FollowerCommandWithinFloat32Rounding) {
    const FollowerCommand m = sampleFollowerCommand();
    const DecodeResult r = decodeChecked(encoded(m));
    CHECK(r.ok());
    const auto* d = r.get<FollowerCommand>();
    CHECK_EQUAL(2, d->target_id);
    for (int k = 0; k < 4; ++k) checkFloat32(m.u[k], d->u[k]);
    // The tolerance is not vacuous: 13/3 does change in float32.
    CHECK(m.u[0] != d->u[0]);
    CHECK(d->leader_mode == Mode::kFlying);
    CHECK(d->motors_enabled);
    CHECK_FALSE(d->kill);
    FollowerCommand killed = m;
    killed.kill = true;
    killed.motors_enabled = false;
    killed.leader_mode = Mode::kFailsafe;
    const DecodeResult rk = decodeChecked(encoded(killed));
    const auto* k = rk.get<FollowerCommand>();
    CHECK(k->kill);
    CHECK_FALSE(k->motors_enabled);
    CHECK(k->leader_mode == Mode::kFailsafe);
}

TEST(LinkRoundTrip, FollowerHealthIsExact) {
    const FollowerHealth m = sampleFollowerHealth();
    const DecodeResult r = decodeChecked(encoded(m));
    CHECK(r.ok());
    const auto* d = r.get<FollowerHealth>();
    CHECK(d->mode == Mode::kLanding);
    CHECK_EQUAL(kProtocolVersion, d->protocol_version);
    CHECK(d->imu_healthy);
    CHECK(d->mixer_saturated);
    CHECK(d->esc_fault == rigidlift::hal::EscFault::kBusOff);
    CHECK_EQUAL(0xFFFFFFFEu, d->last_command_sequence);
    CHECK_EQUAL(123456u, d->commands_received);
    CHECK_EQUAL(1'500'000, d->command_age);
    CHECK_EQUAL(0xFFFFFFFFu, d->params_revision);
    FollowerHealth fresh;  // never commanded: age -1, flags clear, boot parameters
    const DecodeResult rf = decodeChecked(encoded(fresh));
    const auto* f = rf.get<FollowerHealth>();
    CHECK_EQUAL(kNoCommandYet, f->command_age);
    CHECK_EQUAL(0u, f->params_revision);
    CHECK_FALSE(f->imu_healthy);
    CHECK_FALSE(f->mixer_saturated);
}

TEST(LinkRoundTrip, FollowerInertialWithinFloat32Rounding) {
    const FollowerInertial m = sampleFollowerInertial();
    const DecodeResult r = decodeChecked(encoded(m), kHash);
    CHECK(r.ok());
    const auto* d = r.get<FollowerInertial>();
    CHECK(d != nullptr);
    for (int k = 0; k < 3; ++k) {
        checkFloat32(m.gyro[k], d->gyro[k]);
        checkFloat32(m.accel[k], d->accel[k]);
    }
    CHECK(m.gyro[1] != d->gyro[1]);  // the tolerance is not vacuous: -2/3 changes in float32
    CHECK_EQUAL(m.sample_age, d->sample_age);
    CHECK_EQUAL(0xFFFFFFFFu, d->sample_sequence);
    CHECK(d->imu_healthy);
    FollowerInertial unhealthy = m;
    unhealthy.imu_healthy = false;
    unhealthy.sample_age = 0;
    const DecodeResult ru = decodeChecked(encoded(unhealthy));
    CHECK_FALSE(ru.get<FollowerInertial>()->imu_healthy);
    CHECK_EQUAL(0, ru.get<FollowerInertial>()->sample_age);
}

TEST(LinkRoundTrip, TelemetryIsExact) {
    const Telemetry m = sampleTelemetry();
    const DecodeResult r = decodeChecked(encoded(m));
    CHECK(r.ok());
    const auto* d = r.get<Telemetry>();
    CHECK(d->mode == Mode::kFailsafe);
    checkVec(m.position, d->position);
    checkVec(m.velocity, d->velocity);
    checkVec(m.attitude, d->attitude);
    checkVec(m.position_error, d->position_error);
    CHECK_EQUAL(3, d->follower_count);
    CHECK_EQUAL(kFailImu | kFailEsc | kFailParams, d->failures);
    CHECK(d->standby_lane);
    CHECK_FALSE(d->standby_ready);
    CHECK_EQUAL(0x89ABCDEFu, d->param_revision);
    for (int k = 0; k < kMaxFollowers; ++k) {
        CHECK_EQUAL(m.followers[k].id, d->followers[k].id);
        CHECK_EQUAL(m.followers[k].alive, d->followers[k].alive);
        CHECK_EQUAL(m.followers[k].params_confirmed, d->followers[k].params_confirmed);
        CHECK_EQUAL(m.followers[k].last_heard_age_ms, d->followers[k].last_heard_age_ms);
        CHECK(m.followers[k].esc_fault == d->followers[k].esc_fault);
    }
    CHECK_EQUAL(1u, d->links.accepted);
    CHECK_EQUAL(2u, d->links.duplicates);
    CHECK_EQUAL(3u, d->links.out_of_order);
    CHECK_EQUAL(4u, d->links.foreign);
    CHECK_EQUAL(5u, d->links.malformed);
    CHECK_EQUAL(6u, d->links.lost);
    CHECK_EQUAL(7u, d->links.send_failures);
    CHECK_EQUAL(8u, d->links.drain_bound_ticks);
    CHECK_EQUAL(9u, d->links.kernel_drops);
    CHECK_EQUAL(0x0123456789ABCDEFull, d->timing.tick_count);
    CHECK_EQUAL(42u, d->timing.deadline_misses);
    CHECK_EQUAL(87'000, d->timing.max_lateness);
}

TEST(LinkRoundTrip, FollowerParamsIsExact) {
    const link::FollowerParams m = sampleFollowerParams();
    const DecodeResult r = decodeChecked(encoded(m), kHash);
    CHECK(r.ok());
    const auto* d = r.get<link::FollowerParams>();
    CHECK(d != nullptr);
    CHECK_EQUAL(3, d->target_id);
    CHECK_EQUAL(7u, d->revision);
    CHECK_EQUAL(20'000'000, d->command_timeout);
    CHECK_EQUAL(std::bit_cast<std::uint64_t>(m.command_hold),
                std::bit_cast<std::uint64_t>(d->command_hold));
    CHECK_EQUAL(std::bit_cast<std::uint64_t>(0.3), std::bit_cast<std::uint64_t>(d->idle_command));
}

TEST(LinkRoundTrip, ParamChangedIsExact) {
    const ParamChanged m = sampleParamChanged();
    const DecodeResult r = decodeChecked(encoded(m), kHash);
    CHECK(r.ok());
    const auto* d = r.get<ParamChanged>();
    CHECK(d != nullptr);
    CHECK_EQUAL(2u, d->revision);
    CHECK_EQUAL(10'001u, d->tick);
    CHECK_EQUAL(3, d->width);
    STRCMP_EQUAL("control.kp", std::string(d->name.data(), 10).c_str());
    CHECK(m.name == d->name);  // the NUL padding travels too
    for (int k = 0; k < 4; ++k) {
        CHECK_EQUAL(std::bit_cast<std::uint64_t>(m.old_value[k]),
                    std::bit_cast<std::uint64_t>(d->old_value[k]));
        CHECK_EQUAL(std::bit_cast<std::uint64_t>(m.new_value[k]),
                    std::bit_cast<std::uint64_t>(d->new_value[k]));
    }
    // A name that fills all 32 bytes has no terminator and is still valid.
    ParamChanged full = m;
    full.name.fill('x');
    const DecodeResult rf = decodeChecked(encoded(full));
    CHECK(rf.ok());
    CHECK(rf.get<ParamChanged>()->name == full.name);
}

TEST(LinkRoundTrip, TelemetryUnusedSlotsAreWrittenAsZeros) {
    Telemetry m = sampleTelemetry();
    m.followers[5] = {9, true, 5};  // past follower_count: not sent
    const Bytes b = encoded(m);
    for (std::size_t k = 32 + 156 + 24 * 3; k < 32 + 348; ++k) CHECK_EQUAL(0, b[k]);
    CHECK_EQUAL(0, decodeChecked(b).get<Telemetry>()->followers[5].id);
}

TEST_GROUP(LinkEncode){};

TEST(LinkEncode, ReturnsZeroWhenTheBufferIsTooSmall) {
    std::array<std::uint8_t, kMaxDatagramSize> out{};
    const std::size_t need = messageSize(MessageType::kGroundToLeader);
    for (std::size_t n = 0; n < need; ++n)
        CHECK_EQUAL(0u, encode(sampleGroundToLeader(), header(), std::span(out).first(n)));
    CHECK_EQUAL(need, encode(sampleGroundToLeader(), header(), std::span(out).first(need)));
}

TEST(LinkEncode, RefusesWhatThePeerWouldReject) {
    std::array<std::uint8_t, kMaxDatagramSize> out{};
    GroundToLeader g = sampleGroundToLeader();
    g.ref_jerk[2] = std::numeric_limits<double>::quiet_NaN();
    CHECK_EQUAL(0u, encode(g, header(), out));
    g = sampleGroundToLeader();
    g.mocap_age = -1;
    CHECK_EQUAL(0u, encode(g, header(), out));
    FollowerCommand c = sampleFollowerCommand();
    c.u[0] = 1e39;  // finite in double, beyond float32
    CHECK_EQUAL(0u, encode(c, header(), out));
    c.u[0] = static_cast<double>(std::numeric_limits<float>::max());
    CHECK(encode(c, header(), out) > 0);
    c.target_id = kGroundStationId;
    CHECK_EQUAL(0u, encode(c, header(), out));
    c = sampleFollowerCommand();
    c.leader_mode = static_cast<Mode>(5);
    CHECK_EQUAL(0u, encode(c, header(), out));
    CHECK_EQUAL(0u, encode(GroundCommand{1, static_cast<Command>(0)}, header(), out));
    Telemetry t = sampleTelemetry();
    t.follower_count = kMaxFollowers + 1;
    CHECK_EQUAL(0u, encode(t, header(), out));
    FollowerHealth h;
    h.command_age = -2;
    CHECK_EQUAL(0u, encode(h, header(), out));
    // FollowerParams: every range rule of its table.
    CHECK(encode(sampleFollowerParams(), header(), out) > 0);
    link::FollowerParams p = sampleFollowerParams();
    p.target_id = kGroundStationId;
    CHECK_EQUAL(0u, encode(p, header(), out));
    p = sampleFollowerParams();
    p.revision = 0;  // a follower's own boot values are never pushed
    CHECK_EQUAL(0u, encode(p, header(), out));
    p = sampleFollowerParams();
    p.command_timeout = 0;
    CHECK_EQUAL(0u, encode(p, header(), out));
    p = sampleFollowerParams();
    p.command_hold = 0.0;  // > 0: zero is out
    CHECK_EQUAL(0u, encode(p, header(), out));
    p.command_hold = std::numeric_limits<double>::infinity();
    CHECK_EQUAL(0u, encode(p, header(), out));
    p = sampleFollowerParams();
    p.idle_command = std::nextafter(0.3, 1.0);
    CHECK_EQUAL(0u, encode(p, header(), out));
    p.idle_command = -0.0;  // 0..0.3 holds -0 (it equals 0)
    CHECK(encode(p, header(), out) > 0);
    p.idle_command = -1e-300;
    CHECK_EQUAL(0u, encode(p, header(), out));
    // ParamChanged: width 1..4, a printable name then NULs, finite values.
    ParamChanged pc = sampleParamChanged();
    CHECK(encode(pc, header(), out) > 0);
    pc.width = 0;
    CHECK_EQUAL(0u, encode(pc, header(), out));
    pc.width = 5;
    CHECK_EQUAL(0u, encode(pc, header(), out));
    pc = sampleParamChanged();
    pc.name[3] = '\n';
    CHECK_EQUAL(0u, encode(pc, header(), out));
    pc = sampleParamChanged();
    pc.name[12] = 'x';  // after the terminating NUL
    CHECK_EQUAL(0u, encode(pc, header(), out));
    pc = sampleParamChanged();
    pc.new_value[3] = std::numeric_limits<double>::quiet_NaN();
    CHECK_EQUAL(0u, encode(pc, header(), out));
    // FollowerInertial: the BMI160's full scales, the age 0..100 ms, finite.
    FollowerInertial fi = sampleFollowerInertial();
    CHECK(encode(fi, header(), out) > 0);
    fi.gyro[2] = std::nextafter(35.0, 36.0);  // beyond 35 rad/s, even by one double step
    CHECK_EQUAL(0u, encode(fi, header(), out));
    fi = sampleFollowerInertial();
    fi.gyro[0] = -35.5;
    CHECK_EQUAL(0u, encode(fi, header(), out));
    fi = sampleFollowerInertial();
    fi.accel[2] = -157.5;
    CHECK_EQUAL(0u, encode(fi, header(), out));
    fi = sampleFollowerInertial();
    fi.accel[0] = std::numeric_limits<double>::quiet_NaN();
    CHECK_EQUAL(0u, encode(fi, header(), out));
    fi = sampleFollowerInertial();
    fi.sample_age = 100'000'001;
    CHECK_EQUAL(0u, encode(fi, header(), out));
    fi.sample_age = -1;
    CHECK_EQUAL(0u, encode(fi, header(), out));
}

TEST_GROUP(LinkReject){};

TEST(LinkReject, EverySingleBitFlipIsRejected) {
    // CRC-32C detects every 1-bit error; a flip in the magic or version byte is
    // caught before the CRC by those checks.
    const std::array<Bytes, 8> messages = {
        encoded(sampleGroundToLeader()),  encoded(GroundCommand{3, Command::kLand}),
        encoded(sampleFollowerCommand()), encoded(sampleFollowerHealth()),
        encoded(sampleTelemetry()),       encoded(sampleFollowerParams()),
        encoded(sampleParamChanged()),    encoded(sampleFollowerInertial())};
    for (const Bytes& original : messages) {
        CHECK(decodeChecked(original).ok());
        for (std::size_t bit = 0; bit < original.size() * 8; ++bit) {
            Bytes b = original;
            b[bit / 8] ^= static_cast<std::uint8_t>(1u << (bit % 8));
            const DecodeStatus s = decodeChecked(b).status;
            const DecodeStatus want = bit < 32   ? DecodeStatus::kBadMagic
                                      : bit < 40 ? DecodeStatus::kUnsupportedVersion
                                                 : DecodeStatus::kBadCrc;
            const std::string what = "bit " + std::to_string(bit) + ": " + toString(s);
            CHECK_TEXT(s == want, what.c_str());
        }
    }
}

TEST(LinkReject, EveryTruncationAndExtensionIsRejected) {
    const Bytes original = encoded(sampleTelemetry());
    for (std::size_t n = 0; n < original.size(); ++n) {
        const DecodeStatus s = decodeChecked(std::span(original).first(n)).status;
        const std::string what = "length " + std::to_string(n) + ": " + toString(s);
        CHECK_TEXT(n < kMinMessageSize ? s == DecodeStatus::kTooShort : s == DecodeStatus::kBadCrc,
                   what.c_str());
    }
    Bytes longer = original;
    longer.push_back(0);
    expectStatus(DecodeStatus::kBadCrc, longer);  // the CRC is taken from the last 4 bytes
    reseal(longer);                               // even with a valid CRC over the longer datagram:
    expectStatus(DecodeStatus::kLengthMismatch, longer);
}

TEST(LinkReject, TooLongAndTooShort) {
    expectStatus(DecodeStatus::kTooLong, Bytes(kMaxDatagramSize + 1, 0));
    expectStatus(DecodeStatus::kTooShort, Bytes(kMinMessageSize - 1, 0));
    expectStatus(DecodeStatus::kTooShort, Bytes{});
}

TEST(LinkReject, BadMagicAndUnsupportedVersion) {
    Bytes b = encoded(sampleFollowerCommand());
    b[3] = 'X';
    reseal(b);
    expectStatus(DecodeStatus::kBadMagic, b);
    b = encoded(sampleFollowerCommand());
    b[4] =
        kProtocolVersion + 1;  // a newer version: its CRC may sit elsewhere, so it is not checked
    expectStatus(DecodeStatus::kUnsupportedVersion, b);
    CHECK_EQUAL(kProtocolVersion + 1, decodeChecked(b).header.version);
    b[4] = 5;  // the version before, authenticated but without FollowerInertial
    expectStatus(DecodeStatus::kUnsupportedVersion, b);
    b[4] = 4;  // the unauthenticated one before it (no auth fields, no MAC)
    expectStatus(DecodeStatus::kUnsupportedVersion, b);
    b[4] = 3;  // and the older one, with no parameter push (FollowerHealth 4 bytes shorter)
    expectStatus(DecodeStatus::kUnsupportedVersion, b);
    b[4] = 2;  // and the one before, whose FollowerHealth had no esc_fault
    expectStatus(DecodeStatus::kUnsupportedVersion, b);
    b[4] = 1;  // and the first, whose Telemetry was 8 bytes shorter
    expectStatus(DecodeStatus::kUnsupportedVersion, b);
}

TEST(LinkReject, WithoutTheAuthFlagOrItsLengthADatagramIsUnauthenticated) {
    Bytes b = encoded(sampleFollowerCommand());
    b[6] = 0;  // flag clear, length 40
    reseal(b);
    expectStatus(DecodeStatus::kUnauthenticated, b);
    for (const int length : {0, 16, 39, 41, 255}) {
        b = encoded(sampleFollowerCommand());
        b[7] = static_cast<std::uint8_t>(length);
        reseal(b);
        expectStatus(DecodeStatus::kUnauthenticated, b);
    }
    for (const int flags : {0x81, 0x03}) {  // reserved bits, with bit 0 set
        b = encoded(sampleFollowerCommand());
        b[6] = static_cast<std::uint8_t>(flags);
        reseal(b);
        expectStatus(DecodeStatus::kUnsupportedFlags, b);
    }
}

TEST(LinkReject, AVersion4DatagramBuiltByItsOwnTablesIsRefused) {
    // A version-4 GroundCommand `kill` exactly as version 4 sent it (its CRC
    // from the old vector): no auth fields, no MAC. It must never be acted on.
    const Bytes v4 = {
        0x52, 0x4C, 0x4E, 0x4B, 0x04, 0x02, 0x00, 0x00, 0x00, 0x00, 0x05, 0x00, 0x07, 0x00,
        0x00, 0x00, 0x88, 0x77, 0x66, 0x55, 0x44, 0x33, 0x22, 0x11, 0x00, 0xF2, 0x05, 0x2A,
        0x01, 0x00, 0x00, 0x00, 0x2A, 0x00, 0x00, 0x00, 0x05, 0xAA, 0x80, 0xC4, 0x5B,
    };
    expectStatus(DecodeStatus::kTooShort, v4);  // 41 bytes: shorter than any version-5 datagram
    Bytes padded = v4;  // the same with version 5's byte and room for a tag: still no tag
    padded[4] = kProtocolVersion;
    padded.resize(kMinMessageSize);
    reseal(padded);
    expectStatus(DecodeStatus::kUnauthenticated, padded);
}

TEST(LinkReject, SessionZeroIsUnauthenticated) {
    const Bytes b = encoded(sampleFollowerCommand(), signedFor(header(), kReceiver, {1, 0, 0}));
    Bytes zero = b;
    const std::size_t session_at = b.size() - 4 - kMacBytes - kAuthFieldsSize;
    for (std::size_t k = 0; k < 8; ++k) zero[session_at + k] = 0;
    reseal(zero);
    expectStatus(DecodeStatus::kUnauthenticated, zero);
}

TEST(LinkReject, UnknownType) {
    for (const int type : {0, 9, 255}) {
        Bytes b = encoded(sampleFollowerCommand());
        b[5] = static_cast<std::uint8_t>(type);
        reseal(b);
        expectStatus(DecodeStatus::kUnknownType, b);
    }
}

TEST(LinkReject, LengthMismatch) {
    // The length field disagrees with the datagram.
    Bytes b = encoded(sampleFollowerCommand());
    b[10] = 19;
    reseal(b);
    expectStatus(DecodeStatus::kLengthMismatch, b);
    // Field and datagram agree, but not with the type's payload size: a
    // FollowerHealth relabelled as GroundCommand.
    b = encoded(sampleFollowerHealth());
    b[5] = static_cast<std::uint8_t>(MessageType::kGroundCommand);
    reseal(b);
    expectStatus(DecodeStatus::kLengthMismatch, b);
}

TEST(LinkReject, ForeignTeamHashOnlyWhenChecked) {
    const Bytes b = encoded(sampleFollowerCommand());
    CHECK(decodeChecked(b).ok());
    CHECK(decodeChecked(b, kHash).ok());
    const DecodeResult r = decodeChecked(b, kHash ^ 1);
    CHECK(r.status == DecodeStatus::kForeignTeamHash);
    CHECK_EQUAL(kHash, r.header.team_hash);  // the header is still reported, for counting
    CHECK_EQUAL(1, r.header.sender_id);
}

namespace {

// Overwrites `size` payload bytes at `offset` with `value` (little-endian) and reseals.
template <class T>
Bytes withPayloadField(const Bytes& original, std::size_t offset, T value) {
    Bytes b = original;
    std::uint64_t v = 0;
    if constexpr (std::is_floating_point_v<T>) {
        if constexpr (sizeof(T) == 8)
            v = std::bit_cast<std::uint64_t>(value);
        else
            v = std::bit_cast<std::uint32_t>(value);
    } else {
        v = static_cast<std::uint64_t>(value);
    }
    for (std::size_t k = 0; k < sizeof(T); ++k)
        b[kHeaderSize + offset + k] = static_cast<std::uint8_t>(v >> (8 * k));
    reseal(b);
    return b;
}

void expectField(DecodeStatus status, std::size_t offset, const Bytes& b) {
    const DecodeResult r = decodeChecked(b);
    const std::string what =
        std::string(toString(r.status)) + " at " + std::to_string(r.field_offset);
    CHECK_TEXT(r.status == status, what.c_str());
    CHECK_EQUAL_TEXT(offset, r.field_offset, what.c_str());
}

}  // namespace

TEST(LinkReject, NonFiniteNumbers) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double inf = std::numeric_limits<double>::infinity();
    const Bytes g = encoded(sampleGroundToLeader());
    expectField(DecodeStatus::kNonFiniteField, 0, withPayloadField(g, 0, nan));
    expectField(DecodeStatus::kNonFiniteField, 112, withPayloadField(g, 112, -inf));
    expectField(DecodeStatus::kNonFiniteField, 144, withPayloadField(g, 144, inf));
    const Bytes c = encoded(sampleFollowerCommand());
    expectField(DecodeStatus::kNonFiniteField, 4,
                withPayloadField(c, 4, std::numeric_limits<float>::quiet_NaN()));
    expectField(DecodeStatus::kNonFiniteField, 16,
                withPayloadField(c, 16, std::numeric_limits<float>::infinity()));
    const Bytes t = encoded(sampleTelemetry());
    expectField(DecodeStatus::kNonFiniteField, 88, withPayloadField(t, 88, nan));
}

TEST(LinkReject, FieldsOutOfRange) {
    const Bytes g = encoded(sampleGroundToLeader());
    expectField(DecodeStatus::kFieldOutOfRange, 152, withPayloadField(g, 152, std::uint8_t{2}));
    expectField(DecodeStatus::kFieldOutOfRange, 32, withPayloadField(g, 32, std::int64_t{-1}));
    const Bytes gc = encoded(GroundCommand{1, Command::kArm});
    expectField(DecodeStatus::kFieldOutOfRange, 4, withPayloadField(gc, 4, std::uint8_t{0}));
    expectField(DecodeStatus::kFieldOutOfRange, 4, withPayloadField(gc, 4, std::uint8_t{6}));
    const Bytes c = encoded(sampleFollowerCommand());
    expectField(DecodeStatus::kFieldOutOfRange, 0, withPayloadField(c, 0, std::uint16_t{0}));
    expectField(DecodeStatus::kFieldOutOfRange, 2, withPayloadField(c, 2, std::uint8_t{5}));
    expectField(DecodeStatus::kFieldOutOfRange, 3, withPayloadField(c, 3, std::uint8_t{0x04}));
    const Bytes h = encoded(sampleFollowerHealth());
    expectField(DecodeStatus::kFieldOutOfRange, 0, withPayloadField(h, 0, std::uint8_t{255}));
    expectField(DecodeStatus::kFieldOutOfRange, 1, withPayloadField(h, 1, std::uint8_t{0}));
    expectField(DecodeStatus::kFieldOutOfRange, 2, withPayloadField(h, 2, std::uint8_t{0x04}));
    // esc_fault: 0..4 are hal::EscFault's codes (PROTOCOL.md), 5 is none.
    expectField(DecodeStatus::kFieldOutOfRange, 3, withPayloadField(h, 3, std::uint8_t{5}));
    expectField(DecodeStatus::kFieldOutOfRange, 12, withPayloadField(h, 12, std::int64_t{-2}));
    // Ages are at most seconds (PROTOCOL.md): a peer's 2^63 - 1 ns never
    // reaches arithmetic. The caps themselves are accepted.
    expectField(DecodeStatus::kFieldOutOfRange, 12,
                withPayloadField(h, 12, std::int64_t{kMaxReportedAge + 1}));
    CHECK(decodeChecked(withPayloadField(h, 12, std::int64_t{kMaxReportedAge})).ok());
    expectField(DecodeStatus::kFieldOutOfRange, 32,
                withPayloadField(g, 32, std::numeric_limits<std::int64_t>::max()));
    expectField(DecodeStatus::kFieldOutOfRange, 32,
                withPayloadField(g, 32, std::int64_t{kMaxMocapAge + 1}));
    CHECK(decodeChecked(withPayloadField(g, 32, std::int64_t{kMaxMocapAge})).ok());
    const Bytes t = encoded(sampleTelemetry());
    expectField(DecodeStatus::kFieldOutOfRange, 104, withPayloadField(t, 104, std::int64_t{-1}));
    expectField(DecodeStatus::kFieldOutOfRange, 104,
                withPayloadField(t, 104, std::int64_t{kMaxReportedAge + 1}));
    expectField(DecodeStatus::kFieldOutOfRange, 152, withPayloadField(t, 152, std::uint8_t{5}));
    expectField(DecodeStatus::kFieldOutOfRange, 153, withPayloadField(t, 153, std::uint8_t{9}));
    expectField(DecodeStatus::kFieldOutOfRange, 154, withPayloadField(t, 154, std::uint8_t{64}));
    // Byte 155: the lane flags, bits 0 and 1; the other six are reserved.
    CHECK(decodeChecked(withPayloadField(t, 155, std::uint8_t{0x03})).ok());
    expectField(DecodeStatus::kFieldOutOfRange, 155, withPayloadField(t, 155, std::uint8_t{0x04}));
    expectField(DecodeStatus::kFieldOutOfRange, 156, withPayloadField(t, 156, std::uint16_t{0}));
    expectField(DecodeStatus::kFieldOutOfRange, 158, withPayloadField(t, 158, std::uint8_t{0x80}));
    // Slot 0's esc_fault: 0..4, 5 is no hal::EscFault.
    expectField(DecodeStatus::kFieldOutOfRange, 159, withPayloadField(t, 159, std::uint8_t{5}));
    // A non-zero byte in an unused follower slot (slot 3 starts at 156 + 3 * 24).
    expectField(DecodeStatus::kFieldOutOfRange, 228 + 4,
                withPayloadField(t, 228 + 4, std::uint8_t{1}));
    // Slot 0's flag byte: bit 0 alive, bit 1 params_confirmed, bit 2 reserved.
    CHECK(decodeChecked(withPayloadField(t, 158, std::uint8_t{0x03})).ok());
    expectField(DecodeStatus::kFieldOutOfRange, 158, withPayloadField(t, 158, std::uint8_t{0x04}));
    CHECK(decodeChecked(withPayloadField(t, 154, std::uint8_t{63})).ok());  // every FailureBits bit
}

TEST(LinkReject, FollowerParamsOutOfRangeIsMalformed) {
    // The follower never sees values it could not run on: the decoder drops them.
    const Bytes p = encoded(sampleFollowerParams());
    expectField(DecodeStatus::kFieldOutOfRange, 0, withPayloadField(p, 0, std::uint16_t{0}));
    expectField(DecodeStatus::kFieldOutOfRange, 2, withPayloadField(p, 2, std::uint32_t{0}));
    expectField(DecodeStatus::kFieldOutOfRange, 6, withPayloadField(p, 6, std::int64_t{0}));
    expectField(DecodeStatus::kFieldOutOfRange, 6, withPayloadField(p, 6, std::int64_t{-5}));
    CHECK(decodeChecked(withPayloadField(p, 6, std::int64_t{1})).ok());
    CHECK(decodeChecked(withPayloadField(p, 6, std::int64_t{kMaxPushedTimeout})).ok());
    expectField(DecodeStatus::kFieldOutOfRange, 6,
                withPayloadField(p, 6, std::int64_t{kMaxPushedTimeout + 1}));
    expectField(DecodeStatus::kFieldOutOfRange, 14, withPayloadField(p, 14, 0.0));
    expectField(DecodeStatus::kFieldOutOfRange, 14, withPayloadField(p, 14, -2.0));
    CHECK(decodeChecked(withPayloadField(p, 14, std::numeric_limits<double>::denorm_min())).ok());
    expectField(DecodeStatus::kNonFiniteField, 14,
                withPayloadField(p, 14, std::numeric_limits<double>::infinity()));
    expectField(DecodeStatus::kFieldOutOfRange, 22, withPayloadField(p, 22, 0.30000000000000004));
    expectField(DecodeStatus::kFieldOutOfRange, 22, withPayloadField(p, 22, -0.01));
    CHECK(decodeChecked(withPayloadField(p, 22, 0.0)).ok());
    expectField(DecodeStatus::kNonFiniteField, 22,
                withPayloadField(p, 22, std::numeric_limits<double>::quiet_NaN()));
}

TEST(LinkReject, ParamChangedOutOfRangeIsMalformed) {
    const Bytes c = encoded(sampleParamChanged());
    expectField(DecodeStatus::kFieldOutOfRange, 0, withPayloadField(c, 0, std::uint32_t{0}));
    expectField(DecodeStatus::kFieldOutOfRange, 12, withPayloadField(c, 12, std::uint8_t{0}));
    expectField(DecodeStatus::kFieldOutOfRange, 12, withPayloadField(c, 12, std::uint8_t{5}));
    // name at 13: "control.kp" then NULs. A control byte, DEL, a byte >= 0x80,
    // a character after the NULs: each out of range at its own offset.
    expectField(DecodeStatus::kFieldOutOfRange, 13, withPayloadField(c, 13, std::uint8_t{0x01}));
    expectField(DecodeStatus::kFieldOutOfRange, 15, withPayloadField(c, 15, std::uint8_t{0x7F}));
    expectField(DecodeStatus::kFieldOutOfRange, 16, withPayloadField(c, 16, std::uint8_t{0xC3}));
    expectField(DecodeStatus::kFieldOutOfRange, 13 + 20,
                withPayloadField(c, 13 + 20, std::uint8_t{'a'}));
    CHECK(decodeChecked(withPayloadField(c, 13 + 10, std::uint8_t{'x'})).ok());  // one longer: fine
    expectField(DecodeStatus::kNonFiniteField, 45 + 8,
                withPayloadField(c, 45 + 8, std::numeric_limits<double>::infinity()));
    expectField(DecodeStatus::kNonFiniteField, 77 + 24,
                withPayloadField(c, 77 + 24, std::numeric_limits<double>::quiet_NaN()));
}

TEST(LinkReject, FollowerInertialOutOfRangeIsMalformed) {
    // A reading beyond the BMI160's full scale (+-2000 deg/s = 34.9 rad/s,
    // +-16 g = 156.9 m/s^2) is no measurement; the leader's standby lane never sees it.
    const Bytes m = encoded(sampleFollowerInertial());
    expectField(DecodeStatus::kFieldOutOfRange, 0, withPayloadField(m, 0, 35.5f));
    expectField(DecodeStatus::kFieldOutOfRange, 4,
                withPayloadField(m, 4, std::nextafter(-35.0f, -36.0f)));
    CHECK(decodeChecked(withPayloadField(m, 4, -35.0f)).ok());
    expectField(DecodeStatus::kFieldOutOfRange, 20, withPayloadField(m, 20, 158.0f));
    expectField(DecodeStatus::kFieldOutOfRange, 12,
                withPayloadField(m, 12, -std::numeric_limits<float>::max()));
    CHECK(decodeChecked(withPayloadField(m, 16, 157.0f)).ok());
    expectField(DecodeStatus::kNonFiniteField, 8,
                withPayloadField(m, 8, std::numeric_limits<float>::quiet_NaN()));
    expectField(DecodeStatus::kNonFiniteField, 16,
                withPayloadField(m, 16, std::numeric_limits<float>::infinity()));
    // The age: 0..100 ms; the flag byte's other bits are reserved.
    expectField(DecodeStatus::kFieldOutOfRange, 24, withPayloadField(m, 24, std::int64_t{-1}));
    expectField(DecodeStatus::kFieldOutOfRange, 24,
                withPayloadField(m, 24, std::int64_t{kMaxInertialAge + 1}));
    CHECK(decodeChecked(withPayloadField(m, 24, std::int64_t{0})).ok());
    expectField(DecodeStatus::kFieldOutOfRange, 36, withPayloadField(m, 36, std::uint8_t{0x03}));
}

TEST(LinkReject, AForgedOrWronglyKeyedMacIsRefusedBeforeAnyField) {
    const Bytes good = encoded(sampleFollowerCommand());
    const MacKey& key = testMacKey(1, kReceiver);
    CHECK(decode(good, kHash, key).ok());
    // Every byte the MAC covers, changed, with the CRC made valid again as a
    // forger would: the MAC check refuses each.
    const std::size_t covered = good.size() - 4 - kMacBytes;
    for (std::size_t k = 0; k < good.size() - 4; ++k) {
        Bytes b = good;
        b[k] ^= 0x01;
        refixCrc(b);
        const DecodeStatus st = decode(b, kHash, key).status;
        const std::string what = "byte " + std::to_string(k) + ": " + toString(st);
        // Bytes before the auth fields fail earlier checks or the MAC; none passes.
        CHECK_TEXT(st != DecodeStatus::kOk, what.c_str());
        if (k >= kHeaderSize && k < covered)
            CHECK_TEXT(st == DecodeStatus::kBadMac || st == DecodeStatus::kUnauthenticated,
                       what.c_str());
        if (k >= covered) CHECK_TEXT(st == DecodeStatus::kBadMac, what.c_str());
    }
    // A NaN thrust under a forged MAC is reported as a bad MAC, not a bad field:
    // nothing of the payload is read before the MAC verified. Signed, the
    // same bytes are a bad field.
    Bytes nan = good;
    nan[kHeaderSize + 6] = 0xC0;  // f: 0x7FC00000, a quiet NaN
    nan[kHeaderSize + 7] = 0x7F;
    refixCrc(nan);
    CHECK(decode(nan, kHash, key).status == DecodeStatus::kBadMac);
    reseal(nan);
    CHECK(decode(nan, kHash, key).status == DecodeStatus::kNonFiniteField);
    // Keys per direction: the leader's datagram for follower 2 verifies
    // neither at follower 3, nor at the ground station, nor reflected back.
    CHECK(decode(good, kHash, testMacKey(1, 3)).status == DecodeStatus::kBadMac);
    CHECK(decode(good, kHash, testMacKey(1, kGroundStationId)).status == DecodeStatus::kBadMac);
    CHECK(decode(good, kHash, testMacKey(kReceiver, 1)).status == DecodeStatus::kBadMac);
    // Another team's key.
    TeamKey other = rigidlift::test::testTeamKey();
    other[31] ^= 0x80;
    CHECK(decode(good, kHash, deriveMacKey(other, 1, kReceiver)).status == DecodeStatus::kBadMac);
}

TEST(LinkEncode, NothingLeavesUnauthenticated) {
    Bytes out(kMaxDatagramSize);
    SendHeader h = header();
    h.key = nullptr;
    CHECK_EQUAL(0u, encode(sampleFollowerCommand(), h, out));
    h = header();
    h.auth.session = 0;
    CHECK_EQUAL(0u, encode(sampleFollowerCommand(), h, out));
}
