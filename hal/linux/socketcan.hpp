// SocketCAN (the board's CAN), in two parts, so each can be tested where the
// kernel allows:
//  - openSocketCan(): socket(PF_CAN, SOCK_RAW, CAN_RAW), bound to an
//    interface, with receive filters, error frames enabled and O_NONBLOCK;
//  - SocketCanBus: frame I/O on an already open descriptor (a raw CAN socket
//    carries one struct can_frame per read and per write).
// The bitrate and restart-ms are the interface's (ip link), set by the
// deployment's service, not here.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "hal/can_bus.hpp"

struct can_frame;

namespace rigidlift::hal::linux_board {

// A receive filter: a frame passes when (received_id & mask) == (id & mask),
// ids with CAN_EFF_FLAG etc. as in linux/can.h.
struct SocketCanFilter {
    std::uint32_t id = 0;
    std::uint32_t mask = 0;
};

// The filter for one DroneCAN message type from any node: extended frames
// whose data type id bits (23..8) are `data_type_id` and service bit 7 clear.
SocketCanFilter droneCanMessageFilter(int data_type_id) noexcept;

// Error classes reported as error frames: bus-off, restarted, controller
// (error-passive, overflows), protocol violations, transceiver, lost
// arbitration is not asked for (it is normal on a shared bus).
std::uint32_t socketCanErrorMask() noexcept;

// The open descriptor (owned by the caller), or an empty optional and
// `error` naming the interface and the system's reason, e.g.
// "can0: Address family not supported by protocol".
std::optional<int> openSocketCan(const std::string& interface_name,
                                 std::span<const SocketCanFilter> filters, std::string& error);

class SocketCanBus final : public CanBus {
  public:
    struct Counters {
        std::uint64_t sent = 0;
        std::uint64_t received = 0;
        std::uint64_t standard_dropped = 0;  // 11-bit id frames
        std::uint64_t remote_dropped = 0;    // RTR frames
        std::uint64_t malformed = 0;         // short reads, dlc > 8
        std::uint64_t read_errors = 0;       // read failed other than EAGAIN
        std::uint64_t read_bound_hits = 0;   // receive() calls that stopped at kMaxReadsPerReceive
    };
    // The most recvmsg calls one receive() makes while skipping frames that
    // are not extended data frames.
    static constexpr int kMaxReadsPerReceive = 16;

    // Takes ownership of `fd` (closed by the destructor). The descriptor must
    // deliver one struct can_frame per record and be non-blocking.
    explicit SocketCanBus(int fd) noexcept;
    ~SocketCanBus() override;
    SocketCanBus(const SocketCanBus&) = delete;
    SocketCanBus& operator=(const SocketCanBus&) = delete;

    bool send(const CanFrame& frame) noexcept override;
    bool receive(CanFrame& frame) noexcept override;
    CanBusStatus status() const noexcept override { return status_; }
    const Counters& counters() const noexcept { return counters_; }

  private:
    void onErrorFrame(const ::can_frame& frame) noexcept;

    int fd_;
    CanBusStatus status_{};
    Counters counters_{};
    std::uint32_t kernel_drops_ = 0;  // the last SO_RXQ_OVFL count seen
};

}  // namespace rigidlift::hal::linux_board
