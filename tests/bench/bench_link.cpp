// Link protocol cost on the 1 kHz path: encode and decode of the leader's
// per-tick FollowerCommand and the ground station's 100 Hz GroundToLeader
// (issue 6 budgets 20 us of CPU for the whole leader tick).
#include <benchmark/benchmark.h>

#include <array>
#include <cstdint>

#include "firmware/link_auth.hpp"
#include "firmware/link_protocol.hpp"

#include <sodium.h>

using namespace rigidlift::firmware::link;
using rigidlift::hal::Nanoseconds;

namespace {

constexpr std::uint64_t kHash = 0x0123456789ABCDEFull;

const MacKey& benchKey() {
    static const MacKey key = deriveMacKey(TeamKey{1, 2, 3}, 1, 2);
    return key;
}

SendHeader signedHeader(std::uint32_t sequence, Nanoseconds timestamp) {
    SendHeader h{1, sequence, kHash, timestamp};
    h.key = &benchKey();
    h.auth = {0x5E55, 0x0EC0, timestamp - 1'000'000};
    return h;
}

FollowerCommand followerCommand() {
    FollowerCommand m;
    m.target_id = 2;
    m.u = {13.7, 0.012, -0.034, 0.0021};
    m.leader_mode = Mode::kFlying;
    m.motors_enabled = true;
    return m;
}

GroundToLeader groundToLeader() {
    GroundToLeader m;
    m.mocap_position = {0.01, -0.02, 0.6};
    m.mocap_yaw = 0.1;
    m.mocap_age = 5'000'000;
    m.mocap_valid = true;
    m.ref_position = {0.0, 0.5, 0.6};
    m.ref_velocity = {0.0, 0.1, 0.0};
    m.ref_acceleration = {0.0, 0.01, 0.0};
    m.ref_jerk = {0.0, 0.001, 0.0};
    m.ref_yaw = 0.1;
    return m;
}

template <class T>
void encodeLoop(benchmark::State& state, const T& m) {
    std::array<std::uint8_t, kMaxDatagramSize> out{};
    SendHeader h = signedHeader(0, 0);
    for (auto _ : state) {
        ++h.sequence;
        h.timestamp += 1'000'000;
        benchmark::DoNotOptimize(encode(m, h, out));
        benchmark::ClobberMemory();
    }
    state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) *
                            static_cast<std::int64_t>(encode(m, h, out)));
}

template <class T>
void decodeLoop(benchmark::State& state, const T& m) {
    std::array<std::uint8_t, kMaxDatagramSize> buffer{};
    const std::size_t n = encode(m, signedHeader(7, 0), buffer);
    const std::span<const std::uint8_t> datagram(buffer.data(), n);
    for (auto _ : state) {
        DecodeResult r = decode(datagram, kHash, benchKey());
        benchmark::DoNotOptimize(r);
    }
    state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) *
                            static_cast<std::int64_t>(n));
}

void BM_LinkEncodeFollowerCommand(benchmark::State& state) {
    encodeLoop(state, followerCommand());
}
void BM_LinkDecodeFollowerCommand(benchmark::State& state) {
    decodeLoop(state, followerCommand());
}
void BM_LinkEncodeGroundToLeader(benchmark::State& state) {
    encodeLoop(state, groundToLeader());
}
void BM_LinkDecodeGroundToLeader(benchmark::State& state) {
    decodeLoop(state, groundToLeader());
}

// The MAC alone, per datagram of the FollowerCommand's size (the bytes it
// covers: 32 + 20 + 24 = 76) and of the Telemetry's (32 + 372 + 24 = 428):
// sign, verify (constant-time compare included), and HMAC-SHA-256 truncated to
// 16 bytes for comparison (PROTOCOL.md, "Why BLAKE2b").
void BM_LinkMacSign(benchmark::State& state) {
    std::array<std::uint8_t, 512> covered{};
    const std::span<const std::uint8_t> c(covered.data(), static_cast<std::size_t>(state.range(0)));
    for (auto _ : state) {
        ++covered[12];
        benchmark::DoNotOptimize(computeMac(benchKey(), c));
    }
}
void BM_LinkMacVerify(benchmark::State& state) {
    std::array<std::uint8_t, 512> covered{};
    const std::span<const std::uint8_t> c(covered.data(), static_cast<std::size_t>(state.range(0)));
    const MacTag tag = computeMac(benchKey(), c);
    for (auto _ : state) benchmark::DoNotOptimize(verifyMac(benchKey(), c, tag));
}
void BM_LinkHmacSha256Sign(benchmark::State& state) {
    std::array<std::uint8_t, 512> covered{};
    std::array<std::uint8_t, crypto_auth_hmacsha256_BYTES> tag{};
    for (auto _ : state) {
        ++covered[12];
        crypto_auth_hmacsha256(tag.data(), covered.data(), static_cast<std::size_t>(state.range(0)),
                               benchKey().bytes.data());
        benchmark::DoNotOptimize(tag);
    }
}

}  // namespace

BENCHMARK(BM_LinkMacSign)->Arg(76)->Arg(428);
BENCHMARK(BM_LinkMacVerify)->Arg(76)->Arg(428);
BENCHMARK(BM_LinkHmacSha256Sign)->Arg(76)->Arg(428);
BENCHMARK(BM_LinkEncodeFollowerCommand);
BENCHMARK(BM_LinkDecodeFollowerCommand);
BENCHMARK(BM_LinkEncodeGroundToLeader);
BENCHMARK(BM_LinkDecodeGroundToLeader);
