// Devices for the roles' own unit tests. The links are the simulator's
// bus-level datagram model (hal/host/sim_devices) with no latency, so the
// roles' real encoders and receivers run; the IMU and motors are test
// doubles (a still, level IMU and a recorder), because these tests are about
// the shells' wiring, not the physics (the SIL flies the world).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>

#include "control/math.hpp"
#include "firmware/config/board_config.hpp"
#include "firmware/flight_params.hpp"
#include "firmware/link_protocol.hpp"
#include "firmware/link_receiver.hpp"
#include "firmware/team_links.hpp"
#include "hal/host/lockstep_clock.hpp"
#include "hal/host/sim_devices.hpp"
#include "hal/imu.hpp"
#include "hal/motors.hpp"
#include "link_test_auth.hpp"
#include "test_data.hpp"

namespace rigidlift::test {

// The paper's pair (Table 2), the team both shells' tests fly.
inline firmware::BoardConfig pairBoard() {
    return firmware::loadBoardConfig(testDataPath("board/qdrone-pair.toml"));
}

// Test double: reads a still IMU mounted at `mounting` on a level team.
class StillImu final : public hal::Imu {
  public:
    StillImu(const hal::Clock& clock, const control::Mat3& mounting)
        : clock_(clock), accel_(mounting.transpose() * control::Vec3(0, 0, 9.81)) {}
    bool read(hal::ImuSample& s) noexcept override {
        if (!alive) return false;
        s.time = clock_.now();
        s.gyro.setZero();
        s.accel = accel_;
        return true;
    }
    hal::ImuFault fault() const noexcept override { return reported_fault; }
    // The IMU truly mounted at `mounting` (a mounting error: not the board file's).
    void mount(const control::Mat3& mounting) {
        accel_ = mounting.transpose() * control::Vec3(0, 0, 9.81);
    }
    bool alive = true;
    hal::ImuFault reported_fault = hal::ImuFault::kNone;

  private:
    const hal::Clock& clock_;
    control::Vec3 accel_;
};

// Test double: remembers the last write.
class RecordingMotors final : public hal::Motors {
  public:
    void write(const hal::RotorCommands& c, bool armed_now) noexcept override {
        last = c;
        armed = armed_now;
        ++writes;
    }
    hal::EscHealth health() const noexcept override { return reported_health; }
    hal::EscHealth reported_health{};
    hal::RotorCommands last{};
    bool armed = false;
    int writes = 0;
};

// Test double: a link that passes everything through to `inner` and reports
// `kernel_drops` as its socket's (the simulator's links have no kernel queue).
class DroppingLink final : public hal::DatagramLink {
  public:
    explicit DroppingLink(hal::DatagramLink& inner) : inner_(inner) {}
    bool send(std::span<const std::uint8_t> d) noexcept override { return inner_.send(d); }
    int receive(std::span<std::uint8_t> b) noexcept override { return inner_.receive(b); }
    std::uint64_t kernelDrops() const noexcept override { return kernel_drops; }
    std::uint64_t kernel_drops = 0;

  private:
    hal::DatagramLink& inner_;
};

inline hal::host::LinkParams instantLink() {
    hal::host::LinkParams p;
    p.latency = 0.0;
    p.jitter = 0.0;
    return p;
}

// A role's parameters with the test team key and a session of their own.
template <class Params>
Params withTestCredentials(Params p, std::uint64_t session) {
    p.team.credentials = testCredentials(session);
    return p;
}

// The far end of one of a role's links, played by a test: a sender stamp and
// a real LinkReceiver, so that what it sends is signed and echoes what it
// heard, exactly as a real peer's (PROTOCOL.md, "Replay protection"): the
// role under test accepts it only after the peer has heard the role once.
struct FakePeer {
    FakePeer(const firmware::TeamIdentity& team, std::uint16_t own_id, std::uint16_t role_id,
             std::uint64_t session)
        : stamp(own_id, team.team_hash),
          rx(firmware::linkConfig(team.team_hash, testCredentials(session), own_id, role_id)) {}
    firmware::link::SenderStamp stamp;
    firmware::link::LinkReceiver rx;
};

// Sends one message from `peer`, signed with what it has heard.
template <class M>
void sendMessage(hal::DatagramLink& to, FakePeer& peer, firmware::link::MessageType type,
                 const M& m, hal::Nanoseconds now) {
    std::array<std::uint8_t, firmware::link::kMaxDatagramSize> buf{};
    const std::size_t n = firmware::link::encode(m, peer.rx.sign(peer.stamp.next(type, now)), buf);
    to.send(std::span<const std::uint8_t>(buf.data(), n));
}

// Drains a link into `peer`'s receiver (which learns the echo from it) and
// calls `f` with each datagram's decoding (MAC-verified), whatever the verdict.
template <class F>
void drainAll(hal::DatagramLink& from, FakePeer& peer, hal::Nanoseconds now, F&& f) {
    std::array<std::uint8_t, firmware::link::kMaxDatagramSize> buf{};
    for (;;) {
        const int n = from.receive(buf);
        if (n <= 0) return;
        f(peer.rx
              .receive(std::span<const std::uint8_t>(buf.data(), static_cast<std::size_t>(n)), now)
              .decoded);
    }
}

}  // namespace rigidlift::test
