// Simulated devices over the World that the firmware does not reach through a
// driver: the motion capture (the ground station's) and the Wi-Fi links. The
// IMU and the ESCs are bus models under the real drivers
// (hal/host/bmi160_model, esc_model; firmware/sil/bus_devices). Every model is
// judged on the lockstep clock, owns its seeded random source (same seed, same
// output bit for bit) and allocates nothing after construction.
// The defaults live in SimParams (hal/host/world.hpp), one name each.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "hal/clock.hpp"
#include "hal/datagram_link.hpp"
#include "hal/host/world.hpp"
#include "hal/imu.hpp"
#include "hal/motors.hpp"

namespace rigidlift::hal::host {

struct MocapSample {
    Nanoseconds time = 0;          // when the cameras took it (clock time)
    Vec3 position = Vec3::Zero();  // marker origin in the world frame, m
    double yaw = 0.0;              // rad, (-pi, pi], ZYX yaw of R (eq. 21)
};

// Motion capture of the system's position and yaw. Frames are taken every
// 1/mocap_rate s on the clock's grid and become readable mocap_latency later;
// Gaussian noise of mocap_position_noise per axis and mocap_yaw_noise.
// By default it reports the TRUE CoM C; setMarkerOffset() moves the tracked
// origin (e.g. to the nominal CoM, as a calibrated rigid body would be).
class SimMocap {
  public:
    static constexpr int kQueueDepth = 32;  // > mocap_latency * mocap_rate + 1
    static constexpr int kMaxDropouts = 8;

    SimMocap(const World& world, const Clock& clock, const SimParams& params, std::uint64_t seed);

    // Call once per world step, after World::step(): takes a frame when one is
    // due (none inside a dropout window).
    void tick() noexcept;
    // The newest frame whose latency has elapsed and that was not read yet;
    // false when none.
    bool read(MocapSample& sample) noexcept;

    // Frames taken in [from, to) (clock seconds) are lost; false when all
    // kMaxDropouts windows are used.
    bool setDropout(double from, double to) noexcept;
    void setMarkerOffset(const Vec3& offset_body) noexcept { marker_offset_ = offset_body; }
    int overflowCount() const noexcept { return overflows_; }

  private:
    struct Entry {
        Nanoseconds due = 0;
        MocapSample sample;
    };
    bool inDropout(Nanoseconds t) const noexcept;

    const World& world_;
    const Clock& clock_;
    SimRandom rng_;
    Nanoseconds period_;
    Nanoseconds latency_;
    double position_noise_;
    double yaw_noise_;
    Nanoseconds next_capture_;
    Vec3 marker_offset_ = Vec3::Zero();
    std::array<Entry, kQueueDepth> queue_{};
    int head_ = 0;
    int count_ = 0;
    int overflows_ = 0;
    std::array<std::array<Nanoseconds, 2>, kMaxDropouts> dropouts_{};
    int dropout_count_ = 0;
};

struct LinkParams {
    double latency = 0.002;  // s
    double jitter = 0.001;   // s, delay uniform in [latency - jitter, latency + jitter]
    double loss = 0.0;       // probability a datagram is lost
};
LinkParams followerLinkParams(const SimParams& p) noexcept;
LinkParams groundLinkParams(const SimParams& p) noexcept;

// A datagram channel between two endpoints, a() and b(), each a DatagramLink.
// A datagram sent at t is delivered at max(t + latency + U(-jitter, +jitter),
// the previous delivery in that direction, t): the jitter is uniform but the
// order is kept (FIFO; one Wi-Fi hop between two stations does not reorder,
// and the protocol's reordering defences are tested by its own unit tests).
// Loss is Bernoulli(loss) per datagram, decided at send; send() still returns
// true, as UDP does. setDown(true) models link loss: datagrams sent while down,
// and those falling due while down, are lost. send() returns false only for an
// empty or oversize datagram (> kDatagramSize) or a full queue.
class SimLinkPair {
  public:
    // The link protocol's receive buffer (firmware::link::kMaxDatagramSize):
    // every message of its version fits (firmware/sil asserts it).
    static constexpr std::size_t kDatagramSize = 512;
    // Room for two ticks of a flood at the receive bound and a 64 ms
    // backlog of a 1 kHz stream (follower_latency), so that the receive
    // loops' bound, not the channel, is what a flood in SIL meets.
    static constexpr int kQueueDepth = 2 * kMaxDatagramsPerTick + 64;

    struct Stats {
        std::int64_t sent = 0;       // accepted by send()
        std::int64_t delivered = 0;  // handed to receive()
        std::int64_t lost = 0;       // random loss
        std::int64_t lost_down = 0;  // sent or due while the link was down
        std::int64_t rejected = 0;   // send() returned false
        std::int64_t too_large = 0;  // receive() buffer too small (-1)
    };

    SimLinkPair(const Clock& clock, const LinkParams& params, std::uint64_t seed);
    SimLinkPair(const SimLinkPair&) = delete;  // the endpoints point into it
    SimLinkPair& operator=(const SimLinkPair&) = delete;

    DatagramLink& a() noexcept { return a_; }
    DatagramLink& b() noexcept { return b_; }
    void setDown(bool down) noexcept { down_ = down; }
    bool down() const noexcept { return down_; }
    const Stats& statsAtoB() const noexcept { return ab_.stats; }
    const Stats& statsBtoA() const noexcept { return ba_.stats; }

  private:
    struct Slot {
        Nanoseconds due = 0;
        std::uint16_t size = 0;
        std::array<std::uint8_t, kDatagramSize> data{};
    };
    struct Direction {
        explicit Direction(std::uint64_t seed) : rng(seed) {}
        SimRandom rng;
        std::array<Slot, kQueueDepth> slots{};
        int head = 0;
        int count = 0;
        Nanoseconds last_due = 0;
        Stats stats;
    };
    class Endpoint final : public DatagramLink {
      public:
        Endpoint(SimLinkPair& pair, Direction& out, Direction& in)
            : pair_(pair), out_(out), in_(in) {}
        bool send(std::span<const std::uint8_t> datagram) noexcept override;
        int receive(std::span<std::uint8_t> buffer) noexcept override;

      private:
        SimLinkPair& pair_;
        Direction& out_;
        Direction& in_;
    };

    const Clock& clock_;
    Nanoseconds latency_;
    Nanoseconds jitter_;
    double loss_;
    bool down_ = false;
    Direction ab_;
    Direction ba_;
    Endpoint a_;
    Endpoint b_;
};

}  // namespace rigidlift::hal::host
