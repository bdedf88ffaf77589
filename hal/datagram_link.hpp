// A datagram link (UDP over Wi-Fi on the board, a simulated channel in SIL).
// Non-blocking both ways: the real-time loop reads it every tick.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace rigidlift::hal {

// The most datagrams any receive loop reads from one link in one tick
// (link::drain, the world client, the world server, the ground station's
// world source); the rest wait in the socket for the next tick, so a flood
// costs each tick a bounded time instead of starving it.
// Why 128: the bound must keep up with the flood issue 15 names, 100 000
// datagrams a second at one port (100 a tick). Reading fewer than arrive
// keeps the socket's buffer full, and the kernel then drops the genuine
// peer's datagrams with the flood's: with a bound of 8 the leader accepted
// 96 of its 500 ground datagrams in 5 s and left flying mode
// (rigidlift-rtbench --flood-rate 100000, docs/flood.md). At about 3 us a
// read (a recvmsg on a paravirtualised VM, a CRC and a MAC check) 128 reads
// cost about 0.4 ms of the 1 ms tick. The busiest legitimate stream is a
// follower's 1 kHz commands, about 3 a tick, so the bound is never met
// without a flood (PROTOCOL.md, "Receive loops").
inline constexpr int kMaxDatagramsPerTick = 128;

// What receive() returns when it read a datagram and dropped it.
inline constexpr int kDroppedOversize = -1;  // larger than the caller's buffer
inline constexpr int kDroppedForeign = -2;   // from a source other than the link's peer

class DatagramLink {
  public:
    virtual ~DatagramLink() = default;
    // Queues one datagram; false when it could not be sent (counted by the caller).
    virtual bool send(std::span<const std::uint8_t> datagram) noexcept = 0;
    // Reads one datagram: copies it into `buffer` and returns its size; 0 when
    // none is waiting; kDroppedOversize or kDroppedForeign when the datagram
    // read was dropped (each read counts towards kMaxDatagramsPerTick).
    virtual int receive(std::span<std::uint8_t> buffer) noexcept = 0;
    // Datagrams the kernel dropped on this link's socket before they could be
    // read (its receive buffer was full), since it was opened. A link without
    // a kernel queue (the simulator's) drops nothing unseen: 0.
    virtual std::uint64_t kernelDrops() const noexcept { return 0; }
    // Datagrams send() accepted (returned true) that the transport failed to
    // put on the wire later, when a DatagramBatch flushed them; a link that
    // sends at once (UdpLink, the simulator's) fails only in send(): 0. The
    // caller's count of refused sends plus this is the link's total.
    virtual std::uint64_t deferredSendFailures() const noexcept { return 0; }
};

// Links that share one transport and batch its system calls per tick (the
// leader's team socket, hal/linux/udp_team_socket.hpp: one recvmmsg and one
// sendmmsg a tick for every follower instead of a recvmsg and a sendto per
// follower). The owner marks the tick's boundaries explicitly:
//   poll()   before the tick's first receive() on any of the links: reads what
//            is waiting (a bounded number of datagrams) into the links' queues
//   flush()  after the tick's last send() on any of them: sends what they queued
// Links without a batch (UdpLink, the simulator's) need neither; their owner
// holds a null DatagramBatch pointer. Both non-blocking, no heap.
class DatagramBatch {
  public:
    virtual ~DatagramBatch() = default;
    // True when the read stopped at its bound (more may be waiting: the tick
    // counts as one whose receive loops hit their bound, drain_bound_ticks).
    virtual bool poll() noexcept = 0;
    virtual void flush() noexcept = 0;
};

}  // namespace rigidlift::hal
