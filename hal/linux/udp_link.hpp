// A datagram link over UDP (Wi-Fi on the rig, loopback in the live SIL):
// IPv4 or IPv6, non-blocking both ways, one fixed peer. Datagrams from any
// other address are dropped and counted: the link protocol's team hash and
// sender id are the real check, this only keeps strangers out of the ring.
// The socket reports its kernel drops (SO_RXQ_OVFL, socket(7)): a full
// receive buffer is the one loss a receiver could not otherwise see.
#pragma once

#include <netinet/in.h>
#include <sys/socket.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "hal/datagram_link.hpp"

namespace rigidlift::hal::linux_board {

// "HOST:PORT" with HOST an IPv4 literal, or "[IPv6]:PORT". Names are not
// resolved (no DNS on the flight path). Empty optional and `error` set on a
// malformed address.
struct SocketAddress {
    sockaddr_storage storage{};
    socklen_t length = 0;
    int family = 0;
};
std::optional<SocketAddress> parseSocketAddress(const std::string& text, std::string& error);

// True when `from` (as recvmsg filled it in) is `peer`: same family, port and address.
bool sameSocketAddress(const sockaddr_storage& from, const SocketAddress& peer) noexcept;

// The socket's kernel drops as SO_RXQ_OVFL reports them (socket(7)): a
// cumulative u32 on each datagram read, left out while it is 0. note() returns
// the drops since the last datagram that carried it (modulo 2^32, so the
// 64-bit totals its callers keep stay right across the wrap).
class KernelDropCount {
  public:
    std::uint32_t note(const msghdr& message) noexcept;

  private:
    std::uint32_t last_ = 0;
};

// A non-blocking UDP socket bound to `local` (`local_text` names it in an
// error), reporting its kernel drops on every datagram read (SO_RXQ_OVFL) and
// asking for kReceiveBufferBytes of receive buffer; -1 and `error` naming the
// call and the system's reason on failure.
int openUdpSocket(const SocketAddress& local, const std::string& local_text, std::string& error);

// What each UdpLink asks for as its receive buffer (SO_RCVBUF; the kernel
// caps it at net.core.rmem_max, 212992 bytes on a default Debian, and doubles
// it for its bookkeeping). About 1 KiB a small datagram: a few hundred
// datagrams, three ticks of a flood at the receive bound.
inline constexpr int kReceiveBufferBytes = 512 * 1024;

class UdpLink final : public DatagramLink {
  public:
    // receive() reads ahead: one recvmmsg takes up to kReadAhead waiting
    // datagrams into the link's own slots, and the next receive() calls hand
    // them out one at a time, so a tick that drains many datagrams (a flood at
    // the receive bound, 100 a tick) pays one system call per kReadAhead of
    // them instead of one each. Each handed-out datagram still counts towards
    // the caller's kMaxDatagramsPerTick, and at most kReadAhead - 1 wait in
    // the link for the next tick. A caller's buffer longer than kSlotBytes is
    // served by a plain recvmsg per datagram instead (the slots could cut a
    // datagram it would take short).
    static constexpr int kReadAhead = 16;
    static constexpr std::size_t kSlotBytes = 512;  // the link protocol's kMaxDatagramSize

    struct Counters {
        std::uint64_t sent = 0;
        std::uint64_t send_failures = 0;
        std::uint64_t received = 0;
        std::uint64_t oversize = 0;  // larger than the caller's buffer: dropped
        std::uint64_t foreign = 0;   // from an address other than the peer: dropped
        // Dropped by the kernel (receive buffer full), as SO_RXQ_OVFL reports
        // them: the count rides on each datagram read, so drops show once the
        // next datagram after them is read.
        std::uint64_t kernel_drops = 0;
    };

    // Binds `local` and sends to `peer` (same family). Empty optional and
    // `error` naming the address and the system's reason on failure.
    static std::optional<UdpLink> open(const std::string& local, const std::string& peer,
                                       std::string& error);

    UdpLink(UdpLink&& other) noexcept;
    UdpLink& operator=(UdpLink&&) = delete;
    UdpLink(const UdpLink&) = delete;
    ~UdpLink() override;

    bool send(std::span<const std::uint8_t> datagram) noexcept override;
    int receive(std::span<std::uint8_t> buffer) noexcept override;
    std::uint64_t kernelDrops() const noexcept override { return counters_.kernel_drops; }

    const Counters& counters() const noexcept { return counters_; }
    // The port actually bound (useful with port 0).
    int localPort() const noexcept;

  private:
    struct ReadAhead;  // the recvmmsg slots (udp_link.cpp), allocated by open()
    UdpLink(int fd, const SocketAddress& peer);
    int receiveOne(std::span<std::uint8_t> buffer) noexcept;
    // The next read-ahead datagram into `buffer`: its size or a kDropped* code.
    int handOut(std::span<std::uint8_t> buffer) noexcept;
    // A datagram just read, by either path: counts its kernel drops, then 0
    // (accepted, counted) or the kDropped* code it is dropped with.
    int judge(const msghdr& message, const sockaddr_storage& from, bool too_long) noexcept;

    int fd_ = -1;
    SocketAddress peer_;
    Counters counters_{};
    KernelDropCount drops_;
    std::unique_ptr<ReadAhead> ahead_;
};

// Two links on one host, bound to free ports and aimed at each other (the
// timing benchmarks' team on loopback, the tests of real sockets). `host` is
// an IPv4 literal or a bracketed IPv6 one ("[::1]"). Empty optionals and
// `error` set when a socket cannot be opened.
struct UdpLinkPair {
    std::optional<UdpLink> a, b;
};
UdpLinkPair openUdpLinkPair(const std::string& host, std::string& error);

}  // namespace rigidlift::hal::linux_board
