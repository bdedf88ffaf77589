#include "hal/linux/socketcan.hpp"

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace rigidlift::hal::linux_board {

SocketCanFilter droneCanMessageFilter(int data_type_id) noexcept {
    SocketCanFilter f;
    f.id = CAN_EFF_FLAG | (static_cast<std::uint32_t>(data_type_id & 0xFFFF) << 8);
    f.mask = CAN_EFF_FLAG | CAN_RTR_FLAG | 0x00FFFF80u;  // type bits, service bit, no RTR
    return f;
}

std::uint32_t socketCanErrorMask() noexcept {
    return CAN_ERR_TX_TIMEOUT | CAN_ERR_CRTL | CAN_ERR_PROT | CAN_ERR_TRX | CAN_ERR_ACK |
           CAN_ERR_BUSOFF | CAN_ERR_BUSERROR | CAN_ERR_RESTARTED;
}

std::optional<int> openSocketCan(const std::string& interface_name,
                                 std::span<const SocketCanFilter> filters, std::string& error) {
    auto fail = [&](int fd, const char* what) -> std::optional<int> {
        const int code = errno;
        error =
            interface_name + ": " + (what[0] ? std::string(what) + ": " : "") + std::strerror(code);
        if (fd >= 0) ::close(fd);
        return std::nullopt;
    };
    if (interface_name.empty() || interface_name.size() >= IFNAMSIZ) {
        error = interface_name + ": not a valid interface name";
        return std::nullopt;
    }
    const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
    if (fd < 0) return fail(-1, "");
    ifreq ifr{};
    std::strncpy(ifr.ifr_name, interface_name.c_str(), IFNAMSIZ - 1);
    if (::ioctl(fd, SIOCGIFINDEX, &ifr) < 0) return fail(fd, "");
    can_filter kernel_filters[16];
    const std::size_t n = filters.size() < 16 ? filters.size() : 16;
    for (std::size_t k = 0; k < n; ++k) {
        kernel_filters[k].can_id = filters[k].id;
        kernel_filters[k].can_mask = filters[k].mask;
    }
    if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, n ? kernel_filters : nullptr,
                     static_cast<socklen_t>(n * sizeof(can_filter))) < 0)
        return fail(fd, "CAN_RAW_FILTER");
    const can_err_mask_t err_mask = socketCanErrorMask();
    if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) < 0)
        return fail(fd, "CAN_RAW_ERR_FILTER");
    const int one = 1;
    (void)::setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one);  // best effort
    sockaddr_can addr{};
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifr.ifr_ifindex;
    if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0) return fail(fd, "bind");
    const int flags = ::fcntl(fd, F_GETFL, 0);
    if (flags < 0 || ::fcntl(fd, F_SETFL, flags | O_NONBLOCK) < 0) return fail(fd, "O_NONBLOCK");
    return fd;
}

SocketCanBus::SocketCanBus(int fd) noexcept : fd_(fd) {}

SocketCanBus::~SocketCanBus() {
    if (fd_ >= 0) ::close(fd_);
}

bool SocketCanBus::send(const CanFrame& frame) noexcept {
    if (frame.size > 8 || frame.id > kCanExtendedIdMask) {
        ++status_.send_failures;
        return false;
    }
    can_frame out{};
    out.can_id = frame.id | CAN_EFF_FLAG;
    out.can_dlc = frame.size;
    std::memcpy(out.data, frame.data.data(), frame.size);
    const ssize_t n = ::send(fd_, &out, sizeof out, MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n != static_cast<ssize_t>(sizeof out)) {
        ++status_.send_failures;  // EAGAIN / ENOBUFS: the transmit queue is full
        return false;
    }
    ++counters_.sent;
    return true;
}

void SocketCanBus::onErrorFrame(const can_frame& frame) noexcept {
    ++status_.error_frames;
    const canid_t cls = frame.can_id & CAN_ERR_MASK;
    if (cls & CAN_ERR_BUSOFF) {
        if (!status_.bus_off) ++status_.bus_off_count;
        status_.bus_off = true;
    }
    if (cls & CAN_ERR_RESTARTED) {
        ++status_.restarts;
        status_.bus_off = false;
    }
}

bool SocketCanBus::receive(CanFrame& frame) noexcept {
    // Error, remote, standard and malformed frames are skipped here, but
    // each costs a recvmsg: a bus with no node to acknowledge reports error
    // frames by the thousand, so at most kMaxReadsPerReceive reads a call
    // (the caller's own bound, CanBus::kMaxFramesPerTick, counts frames
    // returned). The rest wait for the next tick.
    for (int reads = 0; reads < kMaxReadsPerReceive; ++reads) {
        can_frame in{};
        iovec iov{&in, sizeof in};
        alignas(cmsghdr) char control[CMSG_SPACE(sizeof(std::uint32_t))];
        msghdr msg{};
        msg.msg_iov = &iov;
        msg.msg_iovlen = 1;
        msg.msg_control = control;
        msg.msg_controllen = sizeof control;
        const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
        if (n < 0) {
            if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) ++counters_.read_errors;
            return false;
        }
        for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
            if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_RXQ_OVFL) {
                std::uint32_t drops;
                std::memcpy(&drops, CMSG_DATA(c), sizeof drops);
                status_.rx_overflows += drops - kernel_drops_;  // the kernel's running count
                kernel_drops_ = drops;
            }
        }
        if (n == 0) return false;  // peer closed (the test's socketpair)
        if (n != static_cast<ssize_t>(sizeof in) || in.can_dlc > 8) {
            ++counters_.malformed;
            ++status_.dropped_frames;
            continue;
        }
        if (in.can_id & CAN_ERR_FLAG) {
            onErrorFrame(in);
            continue;
        }
        if (in.can_id & CAN_RTR_FLAG) {
            ++counters_.remote_dropped;
            ++status_.dropped_frames;
            continue;
        }
        if (!(in.can_id & CAN_EFF_FLAG)) {
            ++counters_.standard_dropped;
            ++status_.dropped_frames;
            continue;
        }
        frame = CanFrame{};
        frame.id = in.can_id & CAN_EFF_MASK;
        frame.size = in.can_dlc;
        std::memcpy(frame.data.data(), in.data, in.can_dlc);
        ++counters_.received;
        return true;
    }
    ++counters_.read_bound_hits;
    return false;
}

}  // namespace rigidlift::hal::linux_board
