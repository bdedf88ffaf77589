#include "hal/linux/udp_link.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <unistd.h>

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
    const int fd = ::socket(l->family, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd < 0) {
        error = "socket: " + std::string(std::strerror(errno));
        return std::nullopt;
    }
    if (::bind(fd, reinterpret_cast<const sockaddr*>(&l->storage), l->length) != 0) {
        error = "\"" + local + "\": bind: " + std::strerror(errno);
        ::close(fd);
        return std::nullopt;
    }
    return UdpLink(fd, *p);
}

UdpLink::UdpLink(UdpLink&& other) noexcept
    : fd_(other.fd_), peer_(other.peer_), counters_(other.counters_) {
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

bool UdpLink::fromPeer(const sockaddr_storage& from) const noexcept {
    if (from.ss_family != peer_.family) return false;
    if (from.ss_family == AF_INET) {
        const auto& a = reinterpret_cast<const sockaddr_in&>(from);
        const auto& b = reinterpret_cast<const sockaddr_in&>(peer_.storage);
        return a.sin_port == b.sin_port && a.sin_addr.s_addr == b.sin_addr.s_addr;
    }
    const auto& a = reinterpret_cast<const sockaddr_in6&>(from);
    const auto& b = reinterpret_cast<const sockaddr_in6&>(peer_.storage);
    return a.sin6_port == b.sin6_port &&
           std::memcmp(&a.sin6_addr, &b.sin6_addr, sizeof a.sin6_addr) == 0;
}

int UdpLink::receive(std::span<std::uint8_t> buffer) noexcept {
    for (;;) {
        sockaddr_storage from{};
        socklen_t from_length = sizeof from;
        // MSG_TRUNC: the return value is the datagram's real size, so an
        // oversize one is recognised (and dropped) instead of read cut short.
        const ssize_t n = ::recvfrom(fd_, buffer.data(), buffer.size(), MSG_DONTWAIT | MSG_TRUNC,
                                     reinterpret_cast<sockaddr*>(&from), &from_length);
        if (n < 0) return 0;  // EAGAIN: nothing waiting (other errors: nothing usable either)
        if (!fromPeer(from)) {
            ++counters_.foreign;
            continue;
        }
        if (static_cast<std::size_t>(n) > buffer.size()) {
            ++counters_.oversize;
            return -1;
        }
        ++counters_.received;
        return static_cast<int>(n);
    }
}

int UdpLink::localPort() const noexcept {
    sockaddr_storage s{};
    socklen_t len = sizeof s;
    if (::getsockname(fd_, reinterpret_cast<sockaddr*>(&s), &len) != 0) return -1;
    if (s.ss_family == AF_INET) return ntohs(reinterpret_cast<sockaddr_in&>(s).sin_port);
    return ntohs(reinterpret_cast<sockaddr_in6&>(s).sin6_port);
}

}  // namespace rigidlift::hal::linux_board
