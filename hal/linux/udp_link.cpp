#include "hal/linux/udp_link.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>

namespace rigidlift::hal::linux_board {

std::optional<SocketAddress> parseSocketAddress(const std::string& text, std::string& error) {
    std::string host, port;
    if (!text.empty() && text.front() == '[') {
        const auto close = text.find(']');
        if (close == std::string::npos || close + 1 >= text.size() || text[close + 1] != ':') {
            error = "\"" + text + "\": expected [IPv6]:PORT";
            return std::nullopt;
        }
        host = text.substr(1, close - 1);
        port = text.substr(close + 2);
    } else {
        const auto colon = text.rfind(':');
        if (colon == std::string::npos) {
            error = "\"" + text + "\": expected HOST:PORT";
            return std::nullopt;
        }
        host = text.substr(0, colon);
        port = text.substr(colon + 1);
    }
    char* end = nullptr;
    const long p = std::strtol(port.c_str(), &end, 10);
    if (port.empty() || *end != '\0' || p < 0 || p > 65535) {
        error = "\"" + text + "\": port must be 0..65535";
        return std::nullopt;
    }
    SocketAddress a;
    auto* v4 = reinterpret_cast<sockaddr_in*>(&a.storage);
    auto* v6 = reinterpret_cast<sockaddr_in6*>(&a.storage);
    if (::inet_pton(AF_INET, host.c_str(), &v4->sin_addr) == 1) {
        v4->sin_family = AF_INET;
        v4->sin_port = htons(static_cast<std::uint16_t>(p));
        a.length = sizeof(sockaddr_in);
        a.family = AF_INET;
        return a;
    }
    if (::inet_pton(AF_INET6, host.c_str(), &v6->sin6_addr) == 1) {
        v6->sin6_family = AF_INET6;
        v6->sin6_port = htons(static_cast<std::uint16_t>(p));
        a.length = sizeof(sockaddr_in6);
        a.family = AF_INET6;
        return a;
    }
    error = "\"" + text + "\": \"" + host + "\" is not an IPv4 or IPv6 address literal";
    return std::nullopt;
}

int openUdpSocket(const SocketAddress& local, const std::string& local_text, std::string& error) {
    const int fd = ::socket(local.family, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd < 0) {
        error = "socket: " + std::string(std::strerror(errno));
        return -1;
    }
    // Every datagram read then carries the socket's count of datagrams the
    // kernel dropped so far (socket(7), SO_RXQ_OVFL; Linux 2.6.33 and later).
    const int one = 1;
    if (::setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one) != 0) {
        error = "setsockopt SO_RXQ_OVFL: " + std::string(std::strerror(errno));
        ::close(fd);
        return -1;
    }
    // The largest receive buffer the system allows an unprivileged socket
    // (SO_RCVBUF is capped at net.core.rmem_max, 212992 bytes by default, and
    // then doubled for the kernel's bookkeeping): room for a few ticks of
    // datagrams, so that a flood the receive loop keeps up with
    // (hal::kMaxDatagramsPerTick a tick) leaves space for the peer's own.
    // A refusal is no error: the default buffer still works, only smaller.
    const int wanted = kReceiveBufferBytes;
    ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &wanted, sizeof wanted);
    if (::bind(fd, reinterpret_cast<const sockaddr*>(&local.storage), local.length) != 0) {
        error = "\"" + local_text + "\": bind: " + std::strerror(errno);
        ::close(fd);
        return -1;
    }
    return fd;
}

bool sameSocketAddress(const sockaddr_storage& from, const SocketAddress& peer) noexcept {
    if (from.ss_family != peer.family) return false;
    if (from.ss_family == AF_INET) {
        const auto& a = reinterpret_cast<const sockaddr_in&>(from);
        const auto& b = reinterpret_cast<const sockaddr_in&>(peer.storage);
        return a.sin_port == b.sin_port && a.sin_addr.s_addr == b.sin_addr.s_addr;
    }
    const auto& a = reinterpret_cast<const sockaddr_in6&>(from);
    const auto& b = reinterpret_cast<const sockaddr_in6&>(peer.storage);
    return a.sin6_port == b.sin6_port &&
           std::memcmp(&a.sin6_addr, &b.sin6_addr, sizeof a.sin6_addr) == 0;
}

std::uint32_t KernelDropCount::note(const msghdr& message) noexcept {
    std::uint32_t dropped = 0;
    for (const cmsghdr* c = CMSG_FIRSTHDR(&message); c != nullptr;
         c = CMSG_NXTHDR(const_cast<msghdr*>(&message), const_cast<cmsghdr*>(c))) {
        if (c->cmsg_level != SOL_SOCKET || c->cmsg_type != SO_RXQ_OVFL ||
            c->cmsg_len < CMSG_LEN(sizeof(std::uint32_t)))
            continue;
        std::uint32_t count = 0;
        std::memcpy(&count, CMSG_DATA(c), sizeof count);
        dropped += static_cast<std::uint32_t>(count - last_);
        last_ = count;
    }
    return dropped;
}

std::optional<UdpLink> UdpLink::open(const std::string& local, const std::string& peer,
                                     std::string& error) {
    const auto l = parseSocketAddress(local, error);
    if (!l) return std::nullopt;
    const auto p = parseSocketAddress(peer, error);
    if (!p) return std::nullopt;
    if (l->family != p->family) {
        error = "\"" + local + "\" and \"" + peer +
                "\": local and peer addresses are of different families";
        return std::nullopt;
    }
    const int fd = openUdpSocket(*l, local, error);
    if (fd < 0) return std::nullopt;
    return UdpLink(fd, *p);
}

// recvmmsg's places: headers, sources, SO_RXQ_OVFL control space and data
// slots, all fixed at open(); `head` of `count` read datagrams handed out.
struct UdpLink::ReadAhead {
    static constexpr std::size_t kControlBytes = CMSG_SPACE(sizeof(std::uint32_t));
    std::array<mmsghdr, kReadAhead> headers{};
    std::array<iovec, kReadAhead> data{};
    std::array<sockaddr_storage, kReadAhead> from{};
    alignas(cmsghdr) std::array<std::array<std::uint8_t, kControlBytes>, kReadAhead> control{};
    std::array<std::array<std::uint8_t, kSlotBytes>, kReadAhead> slots{};
    int head = 0;
    int count = 0;

    ReadAhead() {
        for (int i = 0; i < kReadAhead; ++i) {
            data[i] = iovec{slots[i].data(), slots[i].size()};
            headers[i].msg_hdr.msg_iov = &data[i];
            headers[i].msg_hdr.msg_iovlen = 1;
            headers[i].msg_hdr.msg_name = &from[i];
            headers[i].msg_hdr.msg_control = control[i].data();
        }
    }
    // recvmmsg writes the lengths back: restore them before each read.
    void rearm() noexcept {
        for (auto& h : headers) {
            h.msg_hdr.msg_namelen = sizeof(sockaddr_storage);
            h.msg_hdr.msg_controllen = kControlBytes;
            h.msg_hdr.msg_flags = 0;
        }
    }
};

UdpLink::UdpLink(int fd, const SocketAddress& peer)
    : fd_(fd), peer_(peer), ahead_(std::make_unique<ReadAhead>()) {}

UdpLink::UdpLink(UdpLink&& other) noexcept
    : fd_(other.fd_),
      peer_(other.peer_),
      counters_(other.counters_),
      drops_(other.drops_),
      ahead_(std::move(other.ahead_)) {
    other.fd_ = -1;
}

UdpLink::~UdpLink() {
    if (fd_ >= 0) ::close(fd_);
}

bool UdpLink::send(std::span<const std::uint8_t> datagram) noexcept {
    const ssize_t n = ::sendto(fd_, datagram.data(), datagram.size(), MSG_DONTWAIT,
                               reinterpret_cast<const sockaddr*>(&peer_.storage), peer_.length);
    if (n != static_cast<ssize_t>(datagram.size())) {
        ++counters_.send_failures;
        return false;
    }
    ++counters_.sent;
    return true;
}

int UdpLink::receive(std::span<std::uint8_t> buffer) noexcept {
    if (!ahead_) return receiveOne(buffer);  // moved from: fd_ is -1, the read fails (0)
    // What was read ahead goes first, whatever the buffer, so the order holds.
    if (ahead_->head < ahead_->count) return handOut(buffer);
    if (buffer.size() > kSlotBytes) return receiveOne(buffer);
    ahead_->rearm();
    ahead_->head = ahead_->count = 0;
    // MSG_TRUNC: each msg_flags says whether its datagram was longer than
    // its slot, so an oversize one is recognised (and dropped).
    const int n =
        ::recvmmsg(fd_, ahead_->headers.data(), kReadAhead, MSG_DONTWAIT | MSG_TRUNC, nullptr);
    if (n <= 0) return 0;  // EAGAIN: nothing waiting (other errors: nothing usable either)
    ahead_->count = n;
    return handOut(buffer);
}

int UdpLink::handOut(std::span<std::uint8_t> buffer) noexcept {
    const int i = ahead_->head++;
    const msghdr& m = ahead_->headers[i].msg_hdr;
    const std::size_t n = ahead_->headers[i].msg_len;
    const int verdict =
        judge(m, ahead_->from[i], (m.msg_flags & MSG_TRUNC) != 0 || n > buffer.size());
    if (verdict != 0) return verdict;
    std::memcpy(buffer.data(), ahead_->slots[i].data(), n);
    return static_cast<int>(n);
}

int UdpLink::judge(const msghdr& message, const sockaddr_storage& from, bool too_long) noexcept {
    counters_.kernel_drops += drops_.note(message);
    // One datagram per call, a stranger's too, so the caller's bound on reads
    // per tick holds whoever floods the socket.
    if (!sameSocketAddress(from, peer_)) {
        ++counters_.foreign;
        return kDroppedForeign;
    }
    if (too_long) {
        ++counters_.oversize;
        return kDroppedOversize;
    }
    ++counters_.received;
    return 0;
}

int UdpLink::receiveOne(std::span<std::uint8_t> buffer) noexcept {
    sockaddr_storage from{};
    iovec data{buffer.data(), buffer.size()};
    alignas(cmsghdr) std::uint8_t control[CMSG_SPACE(sizeof(std::uint32_t))] = {};
    msghdr message{};
    message.msg_name = &from;
    message.msg_namelen = sizeof from;
    message.msg_iov = &data;
    message.msg_iovlen = 1;
    message.msg_control = control;
    message.msg_controllen = sizeof control;
    // MSG_TRUNC: the return value is the datagram's real size, so an
    // oversize one is recognised (and dropped) instead of read cut short.
    const ssize_t n = ::recvmsg(fd_, &message, MSG_DONTWAIT | MSG_TRUNC);
    if (n < 0) return 0;  // EAGAIN: nothing waiting (other errors: nothing usable either)
    const int verdict = judge(message, from, static_cast<std::size_t>(n) > buffer.size());
    return verdict != 0 ? verdict : static_cast<int>(n);
}

int UdpLink::localPort() const noexcept {
    sockaddr_storage s{};
    socklen_t len = sizeof s;
    if (::getsockname(fd_, reinterpret_cast<sockaddr*>(&s), &len) != 0) return -1;
    if (s.ss_family == AF_INET) return ntohs(reinterpret_cast<sockaddr_in&>(s).sin_port);
    return ntohs(reinterpret_cast<sockaddr_in6&>(s).sin6_port);
}

UdpLinkPair openUdpLinkPair(const std::string& host, std::string& error) {
    auto addr = [&](int port) { return host + ":" + std::to_string(port); };
    // Bind a to a free port (aimed anywhere), bind b to a free port aimed at
    // a, then re-open a on its port aimed at b. Another process may take a's
    // port in between: retry a few times.
    for (int attempt = 0; attempt < 8; ++attempt) {
        std::optional<UdpLink> probe = UdpLink::open(addr(0), addr(9), error);
        if (!probe) return {};
        const int port_a = probe->localPort();
        std::optional<UdpLink> b = UdpLink::open(addr(0), addr(port_a), error);
        if (!b) return {};
        const int port_b = b->localPort();
        probe.reset();
        std::optional<UdpLink> a = UdpLink::open(addr(port_a), addr(port_b), error);
        if (!a) continue;
        UdpLinkPair p;
        p.a.emplace(std::move(*a));
        p.b.emplace(std::move(*b));
        return p;
    }
    error += " (8 attempts)";
    return {};
}

}  // namespace rigidlift::hal::linux_board
