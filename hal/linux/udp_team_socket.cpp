#include "hal/linux/udp_team_socket.hpp"

#include <arpa/inet.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace rigidlift::hal::linux_board {
namespace {

// The socket's buffer is full (or the kernel has no memory for it): every
// later datagram of the same flush would be refused the same way.
bool socketFull(int error) noexcept {
    return error == EAGAIN || error == EWOULDBLOCK || error == ENOBUFS;
}

}  // namespace

std::unique_ptr<UdpTeamSocket> UdpTeamSocket::open(const std::string& local,
                                                   const std::vector<std::string>& peers,
                                                   std::string& error) {
    if (peers.empty() || peers.size() > static_cast<std::size_t>(kMaxPeers)) {
        error = "team socket \"" + local + "\": " + std::to_string(peers.size()) + " peers (1.." +
                std::to_string(kMaxPeers) + ")";
        return nullptr;
    }
    const auto l = parseSocketAddress(local, error);
    if (!l) return nullptr;
    std::vector<SocketAddress> addresses;
    for (const std::string& text : peers) {
        const auto p = parseSocketAddress(text, error);
        if (!p) return nullptr;
        if (p->family != l->family) {
            error = "\"" + local + "\" and \"" + text +
                    "\": local and peer addresses are of different families";
            return nullptr;
        }
        for (const SocketAddress& q : addresses) {
            if (sameSocketAddress(p->storage, q)) {
                // Two views on one address could not be told apart on receipt.
                error = "team socket \"" + local + "\": peer \"" + text + "\" is listed twice";
                return nullptr;
            }
        }
        addresses.push_back(*p);
    }
    // As every UdpLink: kernel drops on each datagram read, the larger
    // receive buffer (a refusal leaves the default).
    const int fd = openUdpSocket(*l, local, error);
    if (fd < 0) return nullptr;
    std::unique_ptr<UdpTeamSocket> s(new UdpTeamSocket(fd));
    s->peer_count_ = static_cast<int>(addresses.size());
    for (int k = 0; k < s->peer_count_; ++k) {
        View& v = s->views_[k];
        v.owner = s.get();
        v.index = k;
        v.peer = addresses[k];
    }
    // The receive headers point at fixed buffers: set once, here. The kernel
    // writes only the name and control lengths and the flags back (of the
    // headers it filled), which poll() resets.
    for (int i = 0; i < kBatch; ++i) {
        s->rx_iov_[i] = iovec{s->rx_bytes_[i].data(), s->rx_bytes_[i].size()};
        msghdr& m = s->rx_headers_[i].msg_hdr;
        m.msg_name = &s->rx_from_[i];
        m.msg_namelen = sizeof s->rx_from_[i];
        m.msg_iov = &s->rx_iov_[i];
        m.msg_iovlen = 1;
        m.msg_control = s->rx_control_[i].bytes;
        m.msg_controllen = kControlBytes;
        m.msg_flags = 0;
    }
    return s;
}

UdpTeamSocket::~UdpTeamSocket() {
    if (fd_ >= 0) ::close(fd_);
}

int UdpTeamSocket::peerOf(const sockaddr_storage& from) const noexcept {
    for (int k = 0; k < peer_count_; ++k) {
        if (sameSocketAddress(from, views_[k].peer)) return k;
    }
    return -1;
}

bool UdpTeamSocket::poll() noexcept {
    ++counters_.polls;
    // The places the last poll handed out are reused now: what a reader left
    // in its queue is dropped (the leader drains every link every tick).
    for (int k = 0; k < peer_count_; ++k) {
        View& v = views_[k];
        v.counters.unread += static_cast<std::uint64_t>(v.rx_count - v.rx_head);
        v.rx_head = v.rx_count = 0;
    }
    for (int i = 0; i < rx_used_; ++i) {
        msghdr& m = rx_headers_[i].msg_hdr;
        m.msg_namelen = sizeof rx_from_[i];
        m.msg_controllen = kControlBytes;
        m.msg_flags = 0;
    }
    rx_used_ = 0;
    // The bound: what peer_count_ UdpLinks drained kMaxDatagramsPerTick each
    // would read, strangers' datagrams included, so a flood costs the tick a
    // bounded time (PROTOCOL.md, receive loops).
    const int batch = kMaxDatagramsPerTick * peer_count_;
    // MSG_TRUNC: each length is the datagram's real size, so an oversize one
    // is recognised and dropped instead of read cut short.
    const int n = ::recvmmsg(fd_, rx_headers_.data(), static_cast<unsigned>(batch),
                             MSG_DONTWAIT | MSG_TRUNC, nullptr);
    if (n <= 0) return false;  // EAGAIN: nothing waiting (other errors: nothing usable either)
    rx_used_ = n;
    counters_.datagrams += static_cast<std::uint64_t>(n);
    for (int i = 0; i < n; ++i) {
        const msghdr& m = rx_headers_[i].msg_hdr;
        counters_.kernel_drops += drops_.note(m);
        const int k = peerOf(rx_from_[i]);
        if (k < 0) {
            ++counters_.foreign;
            continue;
        }
        View& v = views_[k];
        if (v.rx_count == kReceiveDepth) {
            ++v.counters.queue_full;
            continue;
        }
        const bool truncated = (m.msg_flags & MSG_TRUNC) != 0;
        rx_length_[i] = truncated ? static_cast<std::uint32_t>(kSlotBytes + 1)
                                  : static_cast<std::uint32_t>(rx_headers_[i].msg_len);
        v.rx[v.rx_count++] = static_cast<std::uint16_t>(i);
    }
    const bool at_bound = n == batch;
    if (at_bound) ++counters_.polls_at_bound;
    return at_bound;
}

void UdpTeamSocket::flush() noexcept {
    int queued = 0;
    for (int k = 0; k < peer_count_; ++k) {
        View& v = views_[k];
        for (int j = 0; j < v.tx_count; ++j) {
            tx_iov_[queued] = iovec{v.tx[j].bytes.data(), v.tx[j].size};
            msghdr& m = tx_headers_[queued].msg_hdr;
            m = msghdr{};
            m.msg_name = &v.peer.storage;
            m.msg_namelen = v.peer.length;
            m.msg_iov = &tx_iov_[queued];
            m.msg_iovlen = 1;
            tx_headers_[queued].msg_len = 0;
            tx_view_[queued] = k;
            ++queued;
        }
        v.tx_count = 0;
    }
    if (queued == 0) return;
    ++counters_.flushes;
    // sendmmsg stops at the first datagram the kernel refuses: a short count
    // (the error itself is not reported, sendmmsg(2)) means "try again from
    // there", and the next call returns that datagram's error. A refused
    // datagram is a failure of its link; the rest are tried again unless the
    // refusal says the socket is full (they would be refused alike). Every
    // call advances by at least one datagram: at most `queued` calls.
    int at = 0;
    while (at < queued) {
        ++counters_.send_calls;
        const int n = ::sendmmsg(fd_, tx_headers_.data() + at, static_cast<unsigned>(queued - at),
                                 MSG_DONTWAIT);
        if (n > 0) {
            for (int i = at; i < at + n; ++i) {
                // A UDP datagram goes whole or not at all; checked all the same.
                PeerCounters& c = views_[tx_view_[i]].counters;
                ++(tx_headers_[i].msg_len == tx_iov_[i].iov_len ? c.sent : c.flush_failures);
            }
            at += n;
            continue;
        }
        const bool full = socketFull(errno);
        ++views_[tx_view_[at++]].counters.flush_failures;
        if (full) {
            for (; at < queued; ++at) ++views_[tx_view_[at]].counters.flush_failures;
        }
    }
}

bool UdpTeamSocket::View::send(std::span<const std::uint8_t> datagram) noexcept {
    if (tx_count == kSendDepth || datagram.size() > kSlotBytes) {
        ++counters.send_refused;
        return false;
    }
    Slot& slot = tx[tx_count++];
    std::memcpy(slot.bytes.data(), datagram.data(), datagram.size());
    slot.size = static_cast<std::uint16_t>(datagram.size());
    return true;
}

int UdpTeamSocket::View::receive(std::span<std::uint8_t> buffer) noexcept {
    if (rx_head == rx_count) return 0;
    const int i = rx[rx_head++];
    const std::uint32_t size = owner->rx_length_[i];
    if (size > kSlotBytes || size > buffer.size()) {
        ++counters.oversize;
        return kDroppedOversize;
    }
    std::memcpy(buffer.data(), owner->rx_bytes_[i].data(), size);
    ++counters.received;
    return static_cast<int>(size);
}

std::uint64_t UdpTeamSocket::View::kernelDrops() const noexcept {
    return index == 0 ? owner->counters_.kernel_drops : 0;
}

int UdpTeamSocket::localPort() const noexcept {
    sockaddr_storage s{};
    socklen_t len = sizeof s;
    if (::getsockname(fd_, reinterpret_cast<sockaddr*>(&s), &len) != 0) return -1;
    if (s.ss_family == AF_INET) return ntohs(reinterpret_cast<sockaddr_in&>(s).sin_port);
    return ntohs(reinterpret_cast<sockaddr_in6&>(s).sin6_port);
}

}  // namespace rigidlift::hal::linux_board
