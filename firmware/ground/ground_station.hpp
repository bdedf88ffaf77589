// The workstation side (Section 4): streams motion capture of the whole system
// and the reference to the leader at 100 Hz, sends arm / take-off / land /
// disarm / kill, and reads the leader's telemetry. The motion-capture source is
// behind an interface (the simulator's model today; a NatNet or VRPN client on
// the rig later).
#pragma once

#include <cstdint>

#include "control/trajectory.hpp"
#include "firmware/config/board_config.hpp"
#include "firmware/link_credentials.hpp"
#include "firmware/link_protocol.hpp"
#include "firmware/link_receiver.hpp"
#include "hal/clock.hpp"
#include "hal/datagram_link.hpp"

namespace rigidlift::firmware {

struct MocapFix {
    bool valid = false;
    hal::Nanoseconds time = 0;  // when the cameras took it, on the ground station's clock
    control::Vec3 position = control::Vec3::Zero();  // the team's CoM C, world frame
    double yaw = 0.0;
};

class MocapSource {
  public:
    virtual ~MocapSource() = default;
    // The newest fix, if one arrived since the last call.
    virtual bool poll(MocapFix& fix) noexcept = 0;
};

class GroundStation {
  public:
    // The reference is `trajectory` evaluated at (clock time - start).
    // `credentials`: the team key and this ground station's session nonce.
    GroundStation(const BoardConfig& config, const control::Trajectory& trajectory,
                  hal::DatagramLink& leader, const hal::Clock& clock, MocapSource& mocap,
                  hal::Nanoseconds start, const link::Credentials& credentials);

    // Queue a command; it is repeated with one sequence number for 0.2 s so a
    // lost datagram does not lose it (the leader runs it once).
    void command(link::Command c) noexcept;

    // Call at 1 kHz: streams at 100 Hz (every 10 ms of the clock from the
    // first call), repeats commands, reads telemetry.
    void tick() noexcept;

    // The leader's accepted parameter changes (ParamChanged), each distinct
    // (revision, name) once, oldest first; false when none is waiting. The
    // leader sends each three times; repeats are dropped here.
    bool nextParamChange(link::ParamChanged& out) noexcept;
    // Distinct changes dropped because nobody took them (queue full).
    std::uint32_t paramChangesDropped() const noexcept { return param_dropped_; }

    bool telemetrySeen() const noexcept { return telemetry_seen_; }
    const link::Telemetry& telemetry() const noexcept { return telemetry_; }
    control::ReferenceSample reference() const noexcept;
    // The setpoints' own reference now, without the corner blend: what the
    // flight is scored against.
    control::ReferenceSample plannedReference() const noexcept;
    const link::LinkReceiver& receiver() const noexcept { return rx_; }
    // Datagrams to the leader not sent (the link or the encoder refused).
    std::uint32_t sendFailures() const noexcept { return send_failures_; }

  private:
    void noteParamChange(const link::ParamChanged& p) noexcept;

    const hal::Clock& clock_;
    hal::DatagramLink& leader_;
    MocapSource& mocap_;
    const control::Trajectory& trajectory_;
    hal::Nanoseconds start_;
    std::uint64_t team_hash_;
    link::SenderStamp stamp_;
    link::LinkReceiver rx_;
    std::uint32_t send_failures_ = 0;
    MocapFix fix_{};
    static constexpr hal::Nanoseconds kStreamPeriod = 10'000'000;  // 100 Hz (Section 4)
    bool streamed_ = false;
    hal::Nanoseconds next_stream_ = 0;
    std::uint32_t command_sequence_ = 0;
    link::Command command_ = link::Command::kArm;
    int command_repeats_left_ = 0;
    std::array<std::uint8_t, link::kMaxDatagramSize> buffer_{};
    link::Telemetry telemetry_{};
    bool telemetry_seen_ = false;

    // The (revision, name) pairs seen lately, a ring: one revision names at
    // most kMaxParamChanges (32) parameters, so two revisions' worth.
    struct ParamKey {
        std::uint32_t revision = 0;
        std::array<char, link::kParamNameBytes> name{};
    };
    static constexpr std::size_t kSeenKeys = 64;
    std::array<ParamKey, kSeenKeys> seen_{};
    std::size_t seen_count_ = 0, seen_next_ = 0;
    static constexpr std::size_t kParamQueue = 32;
    std::array<link::ParamChanged, kParamQueue> param_queue_{};
    std::size_t param_head_ = 0, param_count_ = 0;
    std::uint32_t param_dropped_ = 0;
};

}  // namespace rigidlift::firmware
