#include "firmware/sil/udp_flood.hpp"

#include <arpa/inet.h>
#include <netinet/ip.h>
#include <netinet/udp.h>
#include <sched.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <vector>

#include "firmware/link_auth.hpp"
#include "firmware/link_protocol.hpp"

namespace rigidlift::firmware::sil {
namespace {

constexpr int kBatchMax = 1024;  // datagrams per 1 ms batch: up to 1 024 000 a second

// A well-formed GroundToLeader of the team, signed with a key that is not
// the team's (all bytes 0x5A): header, team hash, length and CRC pass; the MAC does not.
std::vector<std::uint8_t> forgedDatagram(const FloodTarget& t) {
    link::MacKey wrong{};
    wrong.bytes.fill(0x5A);
    link::SendHeader h;
    h.sender_id = t.sender_id;
    h.sequence = 1;
    h.team_hash = t.team_hash;
    h.timestamp = 1;
    h.key = &wrong;
    h.auth.session = 0x0123456789ABCDEFull;
    link::GroundToLeader g;
    g.mocap_valid = true;
    std::vector<std::uint8_t> out(link::kMaxDatagramSize);
    out.resize(link::encode(g, h, out));
    return out;
}

// The raw IPv4 + UDP packet from 127.0.0.1:peer_port to 127.0.0.1:port
// (IP_HDRINCL: the kernel fills in the IP checksum and id; a UDP checksum of
// 0 means none, which IPv4 allows).
std::vector<std::uint8_t> spoofedPacket(const FloodTarget& t,
                                        const std::vector<std::uint8_t>& payload) {
    std::vector<std::uint8_t> p(sizeof(iphdr) + sizeof(udphdr) + payload.size());
    iphdr ip{};
    ip.ihl = 5;
    ip.version = 4;
    ip.ttl = 64;
    ip.protocol = IPPROTO_UDP;
    ip.tot_len = htons(static_cast<std::uint16_t>(p.size()));
    ip.saddr = htonl(INADDR_LOOPBACK);
    ip.daddr = htonl(INADDR_LOOPBACK);
    udphdr udp{};
    udp.source = htons(t.peer_port);
    udp.dest = htons(t.port);
    udp.len = htons(static_cast<std::uint16_t>(sizeof(udphdr) + payload.size()));
    std::memcpy(p.data(), &ip, sizeof ip);
    std::memcpy(p.data() + sizeof ip, &udp, sizeof udp);
    std::memcpy(p.data() + sizeof ip + sizeof udp, payload.data(), payload.size());
    return p;
}

[[noreturn]] void floodLoop(int fd, const std::vector<std::uint8_t>& packet, const sockaddr_in& to,
                            int per_batch, std::uint64_t* sent) {
    std::array<iovec, kBatchMax> iov{};
    std::array<mmsghdr, kBatchMax> msgs{};
    for (int k = 0; k < per_batch; ++k) {
        iov[k].iov_base = const_cast<std::uint8_t*>(packet.data());
        iov[k].iov_len = packet.size();
        msgs[k].msg_hdr.msg_name = const_cast<sockaddr_in*>(&to);
        msgs[k].msg_hdr.msg_namelen = sizeof to;
        msgs[k].msg_hdr.msg_iov = &iov[k];
        msgs[k].msg_hdr.msg_iovlen = 1;
    }
    timespec next{};
    ::clock_gettime(CLOCK_MONOTONIC, &next);
    std::atomic_ref<std::uint64_t> count(*sent);
    for (;;) {
        next.tv_nsec += 1'000'000;
        if (next.tv_nsec >= 1'000'000'000) {
            next.tv_nsec -= 1'000'000'000;
            ++next.tv_sec;
        }
        ::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
        int done = 0;
        while (done < per_batch) {
            const int n = ::sendmmsg(fd, msgs.data() + done,
                                     static_cast<unsigned>(per_batch - done), MSG_DONTWAIT);
            if (n <= 0) break;  // a full queue: the rest of this batch is not sent
            done += n;
        }
        count.fetch_add(static_cast<std::uint64_t>(done), std::memory_order_relaxed);
    }
}

}  // namespace

bool UdpFlood::start(FloodKind kind, const FloodTarget& target, double rate_per_s, int cpu,
                     std::string& error) {
    const int per_batch = static_cast<int>(rate_per_s / 1000.0 + 0.5);
    if (per_batch < 1 || per_batch > kBatchMax) {
        error = "flood rate " + std::to_string(rate_per_s) + "/s: must be 1000..1024000";
        return false;
    }
    const int fd = kind == FloodKind::kSpoofed ? ::socket(AF_INET, SOCK_RAW, IPPROTO_RAW)
                                               : ::socket(AF_INET, SOCK_DGRAM, 0);
    if (fd < 0) {
        error = std::string(kind == FloodKind::kSpoofed ? "raw socket (needs CAP_NET_RAW)"
                                                        : "UDP socket") +
                ": " + std::strerror(errno);
        return false;
    }
    const std::vector<std::uint8_t> payload = forgedDatagram(target);
    const std::vector<std::uint8_t> packet =
        kind == FloodKind::kSpoofed ? spoofedPacket(target, payload) : payload;
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_port = kind == FloodKind::kSpoofed ? 0 : htons(target.port);  // raw: port unused
    to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    void* shared = ::mmap(nullptr, sizeof(std::uint64_t), PROT_READ | PROT_WRITE,
                          MAP_SHARED | MAP_ANONYMOUS, -1, 0);
    if (shared == MAP_FAILED) {
        error = std::string("mmap: ") + std::strerror(errno);
        ::close(fd);
        return false;
    }
    sent_ = static_cast<std::uint64_t*>(shared);
    *sent_ = 0;
    const pid_t parent = ::getpid();
    child_ = ::fork();
    if (child_ < 0) {
        error = std::string("fork: ") + std::strerror(errno);
        ::close(fd);
        return false;
    }
    if (child_ == 0) {
        ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // never outlives the benchmark
        if (::getppid() != parent) ::_exit(0);
        if (cpu >= 0) {
            cpu_set_t set;
            CPU_ZERO(&set);
            CPU_SET(cpu, &set);
            ::sched_setaffinity(0, sizeof set, &set);
        }
        floodLoop(fd, packet, to, per_batch, sent_);
    }
    ::close(fd);
    return true;
}

std::uint64_t UdpFlood::stop() noexcept {
    if (child_ > 0) {
        ::kill(child_, SIGKILL);
        int status = 0;
        ::waitpid(child_, &status, 0);
        child_ = -1;
    }
    if (sent_ == nullptr) return last_sent_;
    const std::uint64_t n = std::atomic_ref<std::uint64_t>(*sent_).load();
    ::munmap(sent_, sizeof(std::uint64_t));
    sent_ = nullptr;
    last_sent_ = n;
    return n;
}

}  // namespace rigidlift::firmware::sil
