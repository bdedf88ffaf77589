// The leader's small wire helpers, shared by its two files (leader.cpp: the
// task table and the 1 kHz path; leader_reports.cpp: the telemetry).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "firmware/link_protocol.hpp"
#include "firmware/modes.hpp"
#include "hal/datagram_link.hpp"

namespace rigidlift::firmware::leader_wire {

inline link::Mode wireMode(Mode m) noexcept {
    return static_cast<link::Mode>(static_cast<std::uint8_t>(m));
}

// Each change of a new revision goes to the ground station this many times
// (one ParamChanged a telemetry slot, round-robin): UDP may drop one.
inline constexpr int kParamChangedRounds = 3;

// Sends the `size` bytes encoded in `buffer`; a refused send, or a message
// the encoder refused (size 0), is counted as a send failure of that link.
inline void sendEncoded(hal::DatagramLink& link, std::span<const std::uint8_t> buffer,
                        std::size_t size, std::uint32_t& failures) noexcept {
    if (size == 0 || !link.send(buffer.first(size))) ++failures;
}

}  // namespace rigidlift::firmware::leader_wire
