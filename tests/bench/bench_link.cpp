// Link protocol cost on the 1 kHz path: encode and decode of the leader's
// per-tick FollowerCommand and the ground station's 100 Hz GroundToLeader
// (issue 6 budgets 20 us of CPU for the whole leader tick).
#include <benchmark/benchmark.h>

#include <array>
#include <cstdint>

#include "firmware/link_protocol.hpp"

using namespace rigidlift::firmware::link;

namespace {

constexpr std::uint64_t kHash = 0x0123456789ABCDEFull;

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
    SendHeader h{1, 0, kHash, 0};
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
    const std::size_t n = encode(m, SendHeader{1, 7, kHash, 0}, buffer);
    const std::span<const std::uint8_t> datagram(buffer.data(), n);
    for (auto _ : state) {
        DecodeResult r = decode(datagram, kHash);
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

}  // namespace

BENCHMARK(BM_LinkEncodeFollowerCommand);
BENCHMARK(BM_LinkDecodeFollowerCommand);
BENCHMARK(BM_LinkEncodeGroundToLeader);
BENCHMARK(BM_LinkDecodeGroundToLeader);
