// The leader's one UDP socket for all its follower links (issue 15): bound to
// ADDR:team_port, a fixed table of peers (one per follower), and one
// hal::DatagramLink view per peer, so the leader keeps a link per follower
// while the system calls are batched per tick (hal::DatagramBatch):
//   poll()   one recvmmsg(MSG_DONTWAIT) reads at most kMaxDatagramsPerTick
//            datagrams per peer in total (strangers' count towards it) and
//            sorts them by source address into each peer's queue; a datagram
//            from an address that is no peer is dropped and counted
//            (`foreign`, UdpLink's meaning); a peer whose queue is full has the
//            datagram dropped and counted (`queue_full`), never a wait
//   send()   a view copies the datagram into its peer's send slots (false
//            when they are full: the caller counts a send failure)
//   flush()  one sendmmsg(MSG_DONTWAIT) sends every queued datagram; one the
//            kernel refuses is a deferred send failure of its view's link
// On a paravirtualised board every system call costs microseconds, so the
// tick with n followers pays 2 instead of about 2n (firmware/PROTOCOL.md,
// "Receive loops"). The socket's kernel drops (SO_RXQ_OVFL, as UdpLink) are
// the socket's, not any one peer's: view 0 reports them, the others 0, so a
// sum over the links counts each once.
//
// Real time: open() allocates (the object and its fixed buffers: about
// 0.8 MB with kMaxDatagramsPerTick = 128, mostly poll()'s batch of
// kMaxDatagramsPerTick x kMaxPeers datagrams); after it,
// no heap, no lock, no blocking call. Not thread-safe: the 1 kHz thread owns it.
#pragma once

#include <netinet/in.h>
#include <sys/socket.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "control/math.hpp"
#include "hal/datagram_link.hpp"
#include "hal/linux/udp_link.hpp"

namespace rigidlift::hal::linux_board {

class UdpTeamSocket final : public DatagramBatch {
  public:
    static constexpr int kMaxPeers = control::kMaxVehicles;
    // The largest datagram a slot holds (link::kMaxDatagramSize, checked
    // where both are visible); a longer one is read as oversize and dropped.
    static constexpr std::size_t kSlotBytes = 512;
    // Each peer's receive queue: one tick's receive bound, which is what the
    // leader's drain reads from a link each tick, so the queue is empty again
    // after every tick's drain. It holds places in poll()'s batch (no copy):
    // the next poll reuses them, so what a reader left unread is dropped then
    // (and counted, `unread`; the leader's drain never leaves any).
    static constexpr int kReceiveDepth = kMaxDatagramsPerTick;
    // Each peer's send slots: a tick sends a FollowerCommand and, on the push
    // slot, a FollowerParams; twice that is room to spare.
    static constexpr int kSendDepth = 4;

    struct PeerCounters {
        std::uint64_t sent = 0;            // flushed and accepted by the kernel
        std::uint64_t send_refused = 0;    // send() with the slots full, or too long: false
        std::uint64_t flush_failures = 0;  // queued, then refused by the kernel at flush
        std::uint64_t received = 0;        // delivered to the view's reader
        std::uint64_t oversize = 0;        // longer than the slot or the reader's buffer
        std::uint64_t queue_full = 0;      // read from the socket with the queue full: dropped
        std::uint64_t unread = 0;          // still queued at the next poll: dropped
    };
    struct Counters {
        std::uint64_t polls = 0;
        std::uint64_t polls_at_bound = 0;  // the read filled the whole batch
        std::uint64_t datagrams = 0;       // read from the socket, whoever sent them
        std::uint64_t foreign = 0;         // from an address that is no peer: dropped
        std::uint64_t kernel_drops = 0;    // SO_RXQ_OVFL, as UdpLink's
        std::uint64_t flushes = 0;         // flush() calls that had something to send
        std::uint64_t send_calls = 0;      // sendmmsg calls (one a flush unless one failed)
    };

    // Binds `local` and takes `peers` (each "HOST:PORT" of the same family as
    // `local`, all different, at most kMaxPeers). Null and `error` naming the
    // address and the reason on failure.
    static std::unique_ptr<UdpTeamSocket> open(const std::string& local,
                                               const std::vector<std::string>& peers,
                                               std::string& error);

    UdpTeamSocket(const UdpTeamSocket&) = delete;
    UdpTeamSocket& operator=(const UdpTeamSocket&) = delete;
    ~UdpTeamSocket() override;

    bool poll() noexcept override;
    void flush() noexcept override;

    // The link to peer k (open()'s order); valid while this object lives.
    DatagramLink& link(int k) noexcept { return views_[k]; }
    int peerCount() const noexcept { return peer_count_; }
    const PeerCounters& peerCounters(int k) const noexcept { return views_[k].counters; }
    const Counters& counters() const noexcept { return counters_; }
    int localPort() const noexcept;

  private:
    struct Slot {
        std::uint16_t size = 0;
        std::array<std::uint8_t, kSlotBytes> bytes{};
    };
    class View final : public DatagramLink {
      public:
        bool send(std::span<const std::uint8_t> datagram) noexcept override;
        int receive(std::span<std::uint8_t> buffer) noexcept override;
        std::uint64_t kernelDrops() const noexcept override;
        std::uint64_t deferredSendFailures() const noexcept override {
            return counters.flush_failures;
        }

        UdpTeamSocket* owner = nullptr;
        int index = 0;
        SocketAddress peer;
        PeerCounters counters;
        // Receive queue: places in the owner's batch, in arrival order.
        std::array<std::uint16_t, kReceiveDepth> rx{};
        int rx_head = 0, rx_count = 0;
        // Send slots, sent in order at flush.
        std::array<Slot, kSendDepth> tx{};
        int tx_count = 0;
    };
    static constexpr int kBatch = kMaxDatagramsPerTick * kMaxPeers;
    static_assert(kBatch <= 65536, "a queue holds places in the batch as u16");
    static constexpr std::size_t kControlBytes = CMSG_SPACE(sizeof(std::uint32_t));

    explicit UdpTeamSocket(int fd) : fd_(fd) {}
    int peerOf(const sockaddr_storage& from) const noexcept;

    int fd_ = -1;
    int peer_count_ = 0;
    std::array<View, kMaxPeers> views_{};
    Counters counters_{};
    KernelDropCount drops_;
    // poll()'s batch: where recvmmsg puts each datagram before it is sorted.
    std::array<mmsghdr, kBatch> rx_headers_{};
    std::array<iovec, kBatch> rx_iov_{};
    std::array<sockaddr_storage, kBatch> rx_from_{};
    struct alignas(cmsghdr) Control {
        std::uint8_t bytes[kControlBytes];
    };
    std::array<Control, kBatch> rx_control_{};
    std::array<std::array<std::uint8_t, kSlotBytes + 1>, kBatch> rx_bytes_{};
    std::array<std::uint32_t, kBatch> rx_length_{};  // the datagram's real size (MSG_TRUNC)
    int rx_used_ = 0;  // headers the last recvmmsg filled (their lengths need resetting)
    // flush()'s batch: one header per queued datagram, pointing into the views' slots.
    static constexpr int kSendBatch = kSendDepth * kMaxPeers;
    std::array<mmsghdr, kSendBatch> tx_headers_{};
    std::array<iovec, kSendBatch> tx_iov_{};
    std::array<int, kSendBatch> tx_view_{};
};

}  // namespace rigidlift::hal::linux_board
