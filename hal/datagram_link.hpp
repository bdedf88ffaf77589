// A datagram link (UDP over Wi-Fi on the board, a simulated channel in SIL).
// Non-blocking both ways: the real-time loop drains it every tick.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace rigidlift::hal {

class DatagramLink {
  public:
    virtual ~DatagramLink() = default;
    // Queues one datagram; false when it could not be sent (counted by the caller).
    virtual bool send(std::span<const std::uint8_t> datagram) noexcept = 0;
    // Copies the next received datagram into `buffer` and returns its size, or
    // 0 when none is waiting. A datagram larger than the buffer is dropped and
    // reported as -1.
    virtual int receive(std::span<std::uint8_t> buffer) noexcept = 0;
};

}  // namespace rigidlift::hal
