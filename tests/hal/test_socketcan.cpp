// SocketCAN, in its two parts (hal/linux/socketcan.hpp).
// - Opening: this machine's kernel has no CAN (no PF_CAN, no vcan), so what
//   can be checked is the error path: the message names the interface and the
//   system's reason. Where socket(PF_CAN) works, a missing interface must be
//   reported the same way.
// - Frame I/O: over socketpair(AF_UNIX, SOCK_SEQPACKET). A SEQPACKET socket
//   keeps record boundaries: each write is one record and each read returns
//   exactly one, as a raw CAN socket returns exactly one struct can_frame per
//   read and takes one per write. So the test side writes struct can_frame
//   records (data, standard, RTR and error frames, as the kernel would hand
//   them over) and reads what the bus sends.
#include <linux/can.h>
#include <linux/can/error.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>

#include "hal/linux/socketcan.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift::hal;
using namespace rigidlift::hal::linux_board;

TEST_GROUP(SocketCanOpen){};

TEST(SocketCanOpen, ReportsTheInterfaceAndTheReason) {
    std::string error;
    const SocketCanFilter filters[] = {droneCanMessageFilter(1034)};
    const int probe = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (probe < 0 && errno == EAFNOSUPPORT) {
        std::printf("\n  SocketCanOpen: skipped: no PF_CAN in this kernel (checking the error)\n");
        CHECK_FALSE(openSocketCan("can0", filters, error).has_value());
        STRCMP_EQUAL("can0: Address family not supported by protocol", error.c_str());
        return;
    }
    if (probe >= 0) ::close(probe);
    // With PF_CAN: an interface that does not exist.
    CHECK_FALSE(openSocketCan("nocan7", filters, error).has_value());
    CHECK(error.rfind("nocan7: ", 0) == 0);
}

TEST(SocketCanOpen, FilterAndErrorMask) {
    // Status 1034 = 0x040A in bits 23..8, EFF flag, service bit 7 clear, not RTR.
    const SocketCanFilter f = droneCanMessageFilter(1034);
    CHECK_EQUAL(CAN_EFF_FLAG | 0x00040A00u, f.id);
    CHECK_EQUAL(CAN_EFF_FLAG | CAN_RTR_FLAG | 0x00FFFF80u, f.mask);
    // A Status from node 10 at priority 24 (0x18040A0A) passes, a RawCommand does not.
    CHECK_EQUAL(f.id & f.mask, (0x18040A0Au | CAN_EFF_FLAG) & f.mask);
    CHECK((f.id & f.mask) != ((0x1404067Fu | CAN_EFF_FLAG) & f.mask));
    const std::uint32_t m = socketCanErrorMask();
    CHECK(m & CAN_ERR_BUSOFF);
    CHECK(m & CAN_ERR_RESTARTED);
    CHECK(m & CAN_ERR_CRTL);
    CHECK(m & CAN_ERR_PROT);
}

TEST_GROUP(SocketCanBusIo) {
    int peer = -1;
    SocketCanBus* bus = nullptr;
    void setup() override {
        int fds[2];
        CHECK_EQUAL(0, ::socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK, 0, fds));
        bus = new SocketCanBus(fds[0]);
        peer = fds[1];
    }
    void teardown() override {
        delete bus;
        ::close(peer);
    }
    void put(canid_t id, std::initializer_list<std::uint8_t> bytes) {
        can_frame f{};
        f.can_id = id;
        f.can_dlc = static_cast<std::uint8_t>(bytes.size());
        std::copy(bytes.begin(), bytes.end(), f.data);
        CHECK_EQUAL(static_cast<ssize_t>(sizeof f), ::write(peer, &f, sizeof f));
    }
};

TEST(SocketCanBusIo, RoundTripsExtendedFrames) {
    CanFrame out;
    out.id = 0x1404067F;
    out.size = 8;
    const std::uint8_t bytes[] = {0x13, 0x5B, 0x05, 0x5F, 0xF3, 0xC7, 0x5D, 0xD3};
    std::memcpy(out.data.data(), bytes, 8);
    CHECK(bus->send(out));
    can_frame wire{};
    CHECK_EQUAL(static_cast<ssize_t>(sizeof wire), ::read(peer, &wire, sizeof wire));
    CHECK_EQUAL(0x1404067Fu | CAN_EFF_FLAG, wire.can_id);  // sent as an extended frame
    CHECK_EQUAL(8, wire.can_dlc);
    CHECK_EQUAL(0, std::memcmp(bytes, wire.data, 8));

    CanFrame in;
    CHECK_FALSE(bus->receive(in));  // nothing waiting: non-blocking
    put(0x18040A0Au | CAN_EFF_FLAG, {1, 2, 3});
    CHECK(bus->receive(in));
    CHECK_EQUAL(0x18040A0Au, in.id);
    CHECK_EQUAL(3, in.size);
    CHECK_EQUAL(3, in.data[2]);
    CHECK_EQUAL(0, in.data[3]);
    CHECK_FALSE(bus->receive(in));
    // An oversized frame is refused and counted.
    out.size = 9;
    CHECK_FALSE(bus->send(out));
    CHECK_EQUAL(1u, bus->status().send_failures);
}

TEST(SocketCanBusIo, DropsStandardAndRemoteFrames) {
    put(0x123, {1});                                     // standard 11-bit id
    put(0x18040A0Au | CAN_EFF_FLAG | CAN_RTR_FLAG, {});  // remote request
    put(0x18040A0Au | CAN_EFF_FLAG, {9});
    CanFrame in;
    CHECK(bus->receive(in));  // the two are skipped on the way to the data frame
    CHECK_EQUAL(9, in.data[0]);
    CHECK_EQUAL(2u, bus->status().dropped_frames);
    CHECK_EQUAL(1u, bus->counters().standard_dropped);
    CHECK_EQUAL(1u, bus->counters().remote_dropped);
}

TEST(SocketCanBusIo, DecodesBusOffAndRestartErrorFrames) {
    // linux/can/error.h: an error frame has CAN_ERR_FLAG and its class bits in the id, dlc 8.
    put(CAN_ERR_FLAG | CAN_ERR_BUSOFF, {0, 0, 0, 0, 0, 0, 0, 0});
    CanFrame in;
    CHECK_FALSE(bus->receive(in));  // error frames are not returned
    CHECK(bus->status().bus_off);
    CHECK_EQUAL(1u, bus->status().bus_off_count);
    CHECK_EQUAL(1u, bus->status().error_frames);
    put(CAN_ERR_FLAG | CAN_ERR_RESTARTED, {0, 0, 0, 0, 0, 0, 0, 0});
    CHECK_FALSE(bus->receive(in));
    CHECK_FALSE(bus->status().bus_off);
    CHECK_EQUAL(1u, bus->status().restarts);
    // A controller error (error-passive) counts as an error frame only.
    put(CAN_ERR_FLAG | CAN_ERR_CRTL, {0, CAN_ERR_CRTL_RX_PASSIVE, 0, 0, 0, 0, 0, 0});
    CHECK_FALSE(bus->receive(in));
    CHECK_EQUAL(3u, bus->status().error_frames);
    CHECK_EQUAL(1u, bus->status().bus_off_count);
}

TEST(SocketCanBusIo, FullTransmitQueueCountsSendFailures) {
    CanFrame out;
    out.id = 1;
    out.size = 1;
    int sent = 0;
    while (bus->send(out) && sent < 100000) ++sent;  // until the socket buffer is full (EAGAIN)
    CHECK(sent > 0);
    CHECK(bus->status().send_failures >= 1u);
}

TEST(SocketCanBusIo, AnErrorFrameFloodCostsABoundedNumberOfReadsACall) {
    // A bus with no node to acknowledge: the controller reports error frames
    // by the thousand. One receive() reads at most kMaxReadsPerReceive of them
    // and returns; the data frame behind them comes on a later call.
    constexpr int kFlood = 3 * SocketCanBus::kMaxReadsPerReceive;
    for (int k = 0; k < kFlood; ++k) put(CAN_ERR_FLAG | CAN_ERR_ACK, {0, 0, 0, 0, 0, 0, 0, 0});
    put(0x18040A0Au | CAN_EFF_FLAG, {7});
    CanFrame in;
    CHECK_FALSE(bus->receive(in));
    CHECK_EQUAL(static_cast<std::uint64_t>(SocketCanBus::kMaxReadsPerReceive),
                bus->status().error_frames);
    CHECK_FALSE(bus->receive(in));
    CHECK_FALSE(bus->receive(in));
    CHECK(bus->receive(in));  // the 49th record
    CHECK_EQUAL(7, in.data[0]);
    CHECK_EQUAL(static_cast<std::uint64_t>(kFlood), bus->status().error_frames);
    CHECK_EQUAL(3u, bus->counters().read_bound_hits);
}
