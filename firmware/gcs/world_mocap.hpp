// Motion capture from the live SIL's world (`rigidlift-sim --serve`): the
// world plays the cameras and streams wire::MocapFrames (hal/host/
// world_wire.hpp) to the ground station's slot. The world starts its clock
// when the ground station asks (wire::StartFrame, repeated every 100 ms until
// the first frame arrives), so the first frame is world time 0, and the
// ground station starts the scenario then.
//
// The world already tracks C in the world frame, z-up, with no offset: its
// frames are used as they come and the team file's [mocap] mapping (for the
// rig's cameras) is not applied. Fixes are stamped with the ground station's
// clock at receipt: over loopback the transport delay is microseconds, and
// world_time is the world's clock, not ours. Bad datagrams are counted and dropped.
#pragma once

#include <array>
#include <cstdint>

#include "firmware/ground/ground_station.hpp"
#include "hal/clock.hpp"
#include "hal/datagram_link.hpp"
#include "hal/host/world_wire.hpp"

namespace rigidlift::firmware {

inline constexpr hal::Nanoseconds kStartRepeatPeriod = 100'000'000;  // 0.1 s

class WorldMocapSource final : public MocapSource {
  public:
    struct Counters {
        std::uint64_t frames = 0;      // good MocapFrames
        std::uint64_t bad = 0;         // failed the wire checks, or not a MocapFrame
        std::uint64_t oversize = 0;    // larger than the buffer
        std::uint64_t start_sent = 0;  // StartFrames sent
        std::uint64_t send_failures = 0;
        std::uint64_t ticks_at_bound =
            0;  // tick() calls that stopped at hal::kMaxDatagramsPerTick reads
        hal::host::wire::Status last_bad = hal::host::wire::Status::kOk;
    };

    WorldMocapSource(hal::DatagramLink& world, const hal::Clock& clock) noexcept
        : world_(world), clock_(clock) {}

    // Every tick: drains the link, at most hal::kMaxDatagramsPerTick
    // datagrams (the newest frame read wins), and, until the
    // first frame, asks the world to start every 100 ms.
    void tick() noexcept;
    // The fix from the newest frame, once.
    bool poll(MocapFix& fix) noexcept override;

    bool started() const noexcept { return started_; }
    hal::Nanoseconds firstFrameTime() const noexcept { return first_frame_time_; }
    const hal::host::wire::MocapFrame& lastFrame() const noexcept { return last_; }
    const Counters& counters() const noexcept { return counters_; }

  private:
    hal::DatagramLink& world_;
    const hal::Clock& clock_;
    std::array<std::uint8_t, hal::host::wire::kMaxSize> buffer_{};
    hal::host::wire::MocapFrame last_{};
    MocapFix pending_{};
    bool has_pending_ = false;
    bool started_ = false;
    bool start_sent_once_ = false;
    hal::Nanoseconds first_frame_time_ = 0;
    hal::Nanoseconds next_start_ = 0;
    Counters counters_{};
};

}  // namespace rigidlift::firmware
