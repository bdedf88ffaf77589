// DroneCAN (UAVCAN v0) CAN transport: 29-bit message ids, the tail byte,
// single- and multi-frame transfer encoding, and a receiver that reassembles
// transfers per (source node, data type) by the receiver rules of the
// specification (../shared/reference/protocols.md A1, A2). Fixed-size state,
// no heap, no exceptions: the receiver runs in the 1 kHz tick.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "hal/can_bus.hpp"
#include "hal/clock.hpp"

namespace rigidlift::drivers::dronecan {

// libcanard's named priorities (0 highest .. 31 lowest).
inline constexpr int kPriorityHighest = 0;
inline constexpr int kPriorityHigh = 8;
inline constexpr int kPriorityMedium = 16;
inline constexpr int kPriorityLow = 24;
inline constexpr int kPriorityLowest = 31;

inline constexpr int kTransferIdCount = 32;  // 5-bit transfer id, wraps
inline constexpr hal::Nanoseconds kTransferIdTimeout = 2 * hal::kNanosecondsPerSecond;

// Message (broadcast) frame id: priority 28..24, data type id 23..8,
// service_not_message (bit 7) = 0, source node 6..0.
struct MessageId {
    int priority = 0;
    int data_type_id = 0;
    int source_node = 0;
};
std::uint32_t composeMessageId(int priority, int data_type_id, int source_node) noexcept;
// False for service frames (bit 7 set). An anonymous message (source 0) has
// its data type id masked to its 2 low bits, as the specification says.
bool parseMessageId(std::uint32_t id, MessageId& out) noexcept;

// Tail byte, MSB down: start_of_transfer, end_of_transfer, toggle, transfer id.
struct Tail {
    bool start = false;
    bool end = false;
    bool toggle = false;
    int transfer_id = 0;
};
std::uint8_t makeTail(bool start, bool end, bool toggle, int transfer_id) noexcept;
Tail parseTail(std::uint8_t byte) noexcept;

// (b - a) mod 32: how far transfer id b is ahead of a.
int transferIdForwardDistance(int a, int b) noexcept;

// One transfer of `size` payload bytes as CAN frames. Up to 7 bytes: one frame,
// no CRC. More: the transfer CRC (seeded with `signature`, low byte first)
// then the payload, cut in 7-byte chunks, toggle 0, 1, 0, ...; every frame but
// the last carries 7 data bytes. Returns the frame count, 0 when `out` holds
// fewer than needed.
int encodeTransfer(std::uint32_t id, std::uint64_t signature, const std::uint8_t* payload,
                   std::size_t size, int transfer_id, hal::CanFrame* out, int max_frames) noexcept;
// The frames a transfer of `size` bytes needs: 1 up to 7, else ceil((size + 2) / 7).
int framesForPayload(std::size_t size) noexcept;

inline constexpr std::size_t kMaxTransferPayload = 32;  // esc.Status is 14, NodeStatus 7
inline constexpr int kMaxAcceptedTypes = 4;
inline constexpr int kReceiverSlots = 12;  // (source, data type) pairs tracked at once

struct DataTypeInfo {
    int data_type_id = 0;
    std::uint64_t signature = 0;
};

struct Transfer {
    int data_type_id = 0;
    int source_node = 0;
    int priority = 0;
    int transfer_id = 0;
    std::size_t size = 0;
    std::array<std::uint8_t, kMaxTransferPayload> payload{};
};

// Why a frame did not complete (or start) a transfer; each counted.
struct ReceiverCounters {
    std::uint64_t transfers = 0;     // complete transfers delivered
    std::uint64_t ignored = 0;       // service frames, data types not accepted
    std::uint64_t short_frame = 0;   // empty frame, or a multi-frame start of <= 3 bytes
    std::uint64_t missed_start = 0;  // a continuation with no transfer in progress
    std::uint64_t wrong_toggle = 0;  // a continuation out of toggle order (a frame lost)
    std::uint64_t unexpected_tid =
        0;                      // a transfer id behind the expected one, or not the one in progress
    std::uint64_t bad_crc = 0;  // a multi-frame transfer whose CRC disagrees
    std::uint64_t overflow = 0;   // longer than kMaxTransferPayload
    std::uint64_t abandoned = 0;  // a transfer in progress cut off by a new start or timeout
    std::uint64_t no_slot = 0;    // every slot busy with a live (source, type)
};

// Receiver rules (protocols.md A2, after the specification and libcanard):
// - state per (source, data type); a new one takes only a start frame;
// - a start frame begins a new transfer when the state is new, when the last
//   frame of that state is more than 2 s old (transfer-id timeout), or when
//   its transfer id is the expected one or ahead of it (forward distance < 16,
//   so 31 -> 0 is a step forward); a start frame behind the expected id (a
//   repeat of a transfer already delivered) is unexpected_tid;
// - continuation frames must carry the transfer id in progress and the next
//   toggle (the first frame's toggle is 0);
// - a multi-frame transfer's CRC (signature seed, then payload) must match.
class Receiver {
  public:
    // The data types to reassemble (at most kMaxAcceptedTypes; the rest are ignored).
    Receiver(const DataTypeInfo* types, int count) noexcept;

    // Feeds one received frame at time `now`: true when it completed a
    // transfer, then in `out`.
    bool accept(const hal::CanFrame& frame, hal::Nanoseconds now, Transfer& out) noexcept;
    const ReceiverCounters& counters() const noexcept { return counters_; }

  private:
    struct Slot {
        bool used = false;
        int source = 0;
        int data_type_id = 0;
        std::uint64_t signature = 0;
        hal::Nanoseconds last_frame = 0;
        int expected_tid = 0;  // the transfer in progress, or the next one
        bool in_progress = false;
        bool next_toggle = false;
        std::uint16_t crc_expected = 0;
        std::uint16_t crc = 0;
        std::size_t size = 0;
        std::array<std::uint8_t, kMaxTransferPayload> buffer{};
    };
    Slot* findSlot(int source, int data_type_id, hal::Nanoseconds now) noexcept;

    std::array<DataTypeInfo, kMaxAcceptedTypes> types_{};
    int type_count_ = 0;
    std::array<Slot, kReceiverSlots> slots_{};
    ReceiverCounters counters_{};
};

}  // namespace rigidlift::drivers::dronecan
