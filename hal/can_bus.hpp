// A classic CAN bus interface, as a driver sees it (SocketCAN on the board, a
// simulated bus of device models in SIL). DroneCAN uses only extended frames
// (29-bit ids), so that is all this carries: standard, remote and CAN FD
// frames read from the bus are dropped and counted by the backend.
// Non-blocking both ways: the real-time loop calls it every tick.
#pragma once

#include <array>
#include <cstdint>

namespace rigidlift::hal {

inline constexpr std::uint32_t kCanExtendedIdMask = 0x1FFF'FFFFu;

struct CanFrame {
    std::uint32_t id = 0;                // 29-bit identifier
    std::uint8_t size = 0;               // data bytes, 0..8
    std::array<std::uint8_t, 8> data{};  // data[size..7] are zero
};

// What the controller reported, counted since the interface was opened.
struct CanBusStatus {
    bool bus_off = false;              // the controller left the bus (TEC > 255)
    std::uint64_t bus_off_count = 0;   // times it went bus-off
    std::uint64_t restarts = 0;        // times it came back (restart-ms, or by hand)
    std::uint64_t error_frames = 0;    // error frames seen (bus errors, error-passive, ...)
    std::uint64_t send_failures = 0;   // send() returned false
    std::uint64_t dropped_frames = 0;  // received frames that were not extended data frames
    std::uint64_t rx_overflows = 0;    // frames the receive queue lost before they were read
};

class CanBus {
  public:
    // The most frames any receive loop reads from one bus in one tick, so a
    // babbling node costs each tick a bounded time. Four ESCs' Status at up to
    // 1 kHz is 3 frames each, 12 a tick; 32 leaves room for NodeStatus and
    // bunching.
    static constexpr int kMaxFramesPerTick = 32;

    virtual ~CanBus() = default;
    // Queues one frame (id <= kCanExtendedIdMask, size <= 8); false when it
    // could not (transmit queue full, bus-off), counted in status().
    virtual bool send(const CanFrame& frame) noexcept = 0;
    // Reads one received data frame into `frame`: true, or false when none is
    // waiting. Error frames met on the way update status() and are not returned.
    virtual bool receive(CanFrame& frame) noexcept = 0;
    virtual CanBusStatus status() const noexcept = 0;
};

}  // namespace rigidlift::hal
