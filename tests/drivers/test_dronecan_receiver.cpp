// The DroneCAN receive side (protocols.md A2 receiver rules): a multi-frame
// esc.Status reassembled; corrupted CRC, wrong toggle, missing frames,
// repeated transfer ids and short frames dropped and counted (a restarted
// counter heard at once); the
// transfer-id wrap 31 -> 0 accepted; the 2 s transfer-id timeout.
#include "drivers/dronecan/messages.hpp"
#include "drivers/dronecan/transport.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift::drivers::dronecan;
using rigidlift::hal::CanFrame;
using rigidlift::hal::Nanoseconds;

namespace {

constexpr Nanoseconds kMs = 1'000'000;
const DataTypeInfo kTypes[] = {{kEscStatusId, kEscStatusSignature},
                               {kNodeStatusId, kNodeStatusSignature}};

struct StatusFrames {
    CanFrame f[3];
};

StatusFrames status(int node, int tid, std::uint32_t errors = 7) {
    EscStatus s;
    s.error_count = errors;
    s.voltage = 15.5f;
    s.rpm = 1234;
    s.esc_index = 1;
    std::uint8_t payload[14];
    encodeEscStatus(s, payload);
    StatusFrames out;
    encodeTransfer(composeMessageId(24, kEscStatusId, node), kEscStatusSignature, payload, 14, tid,
                   out.f, 3);
    return out;
}

}  // namespace

TEST_GROUP(DroneCanReceiver) {
    Receiver rx{kTypes, 2};
    Transfer t;
    Nanoseconds now = 0;

    // Feeds frames; returns how many completed a transfer.
    int feed(std::initializer_list<CanFrame> frames) {
        int done = 0;
        for (const CanFrame& f : frames) {
            now += kMs;
            if (rx.accept(f, now, t)) ++done;
        }
        return done;
    }
    int feedAll(const StatusFrames& s) {
        return feed({s.f[0], s.f[1], s.f[2]});
    }
};

TEST(DroneCanReceiver, ReassemblesAStatus) {
    const StatusFrames s = status(10, 4);
    CHECK_EQUAL(1, feedAll(s));
    CHECK_EQUAL(kEscStatusId, t.data_type_id);
    CHECK_EQUAL(10, t.source_node);
    CHECK_EQUAL(4, t.transfer_id);
    CHECK_EQUAL(14u, t.size);
    EscStatus d;
    CHECK(decodeEscStatus(t.payload.data(), t.size, d));
    CHECK_EQUAL(7u, d.error_count);
    CHECK_EQUAL(1234, d.rpm);
    CHECK_EQUAL(1u, rx.counters().transfers);
}

TEST(DroneCanReceiver, CorruptedCrcIsDroppedAndCounted) {
    StatusFrames s = status(10, 0);
    s.f[1].data[3] ^= 0x01;  // one payload bit flipped on the wire
    CHECK_EQUAL(0, feedAll(s));
    CHECK_EQUAL(1u, rx.counters().bad_crc);
    // A corrupted CRC field itself, next transfer.
    s = status(10, 1);
    s.f[0].data[0] ^= 0x80;
    CHECK_EQUAL(0, feedAll(s));
    CHECK_EQUAL(2u, rx.counters().bad_crc);
    // The one after is fine.
    CHECK_EQUAL(1, feedAll(status(10, 2)));
}

TEST(DroneCanReceiver, WrongToggleIsDroppedAndCounted) {
    StatusFrames s = status(10, 3);
    s.f[1].data[7] ^= 0x20;  // middle frame with toggle 0 instead of 1
    // Frame 1 is out of order (expected toggle 1); frame 2 (toggle 0) too,
    // since the receiver still waits for toggle 1: two drops, no transfer.
    CHECK_EQUAL(0, feedAll(s));
    CHECK_EQUAL(2u, rx.counters().wrong_toggle);
    CHECK_EQUAL(0u, rx.counters().transfers);
    // A first frame must have toggle 0.
    s = status(10, 4);
    s.f[0].data[7] |= 0x20;
    CHECK_EQUAL(0, feed({s.f[0]}));
    CHECK_EQUAL(3u, rx.counters().wrong_toggle);
}

TEST(DroneCanReceiver, MissingFramesAreDroppedAndCounted) {
    // Middle frame lost: the last (toggle 0) comes when toggle 1 is due.
    StatusFrames s = status(10, 5);
    CHECK_EQUAL(0, feed({s.f[0], s.f[2]}));
    CHECK_EQUAL(1u, rx.counters().wrong_toggle);
    // First frame lost (another ESC, so no transfer of its own is in
    // progress): both continuations have no transfer to belong to.
    s = status(11, 0);
    CHECK_EQUAL(0, feed({s.f[1], s.f[2]}));
    CHECK_EQUAL(2u, rx.counters().missed_start);
    // Last frame lost (a third ESC): the next start abandons it and that
    // transfer completes.
    s = status(12, 7);
    CHECK_EQUAL(0, feed({s.f[0], s.f[1]}));
    CHECK_EQUAL(1, feedAll(status(12, 8)));
    CHECK_EQUAL(1u, rx.counters().abandoned);
    CHECK_EQUAL(8, t.transfer_id);
}

TEST(DroneCanReceiver, TransferIdWrapIsAccepted) {
    CHECK_EQUAL(1, feedAll(status(10, 30)));
    CHECK_EQUAL(1, feedAll(status(10, 31)));
    CHECK_EQUAL(1, feedAll(status(10, 0)));  // (0 - 31) mod 32 = 1: forward
    CHECK_EQUAL(0, t.transfer_id);
    CHECK_EQUAL(1, feedAll(status(10, 1)));
    CHECK_EQUAL(4u, rx.counters().transfers);
    CHECK_EQUAL(0u, rx.counters().unexpected_tid);
}

TEST(DroneCanReceiver, ARepeatIsDroppedUntilTheTimeoutARestartedCounterIsHeardAtOnce) {
    const StatusFrames s5 = status(10, 5);
    CHECK_EQUAL(1, feedAll(s5));
    // The same transfer again (a duplicate, the previous id 5): dropped; its
    // continuations then have no transfer.
    CHECK_EQUAL(0, feedAll(s5));
    CHECK_EQUAL(1u, rx.counters().unexpected_tid);
    CHECK_EQUAL(2u, rx.counters().missed_start);
    // 1 s later it is still a repeat; more than 2 s after the last frame of
    // that state (the transfer-id timeout) it is a new transfer.
    now += 1000 * kMs;
    CHECK_EQUAL(0, feedAll(s5));
    CHECK_EQUAL(2u, rx.counters().unexpected_tid);
    now += 2001 * kMs;
    CHECK_EQUAL(1, feedAll(s5));
    // An ESC that rebooted starts its counter again at 0: "a start frame whose
    // transfer id is not the previous one" starts a new transfer (spec 4.1),
    // at once, not 2 s later.
    now += 20 * kMs;
    CHECK_EQUAL(1, feedAll(status(10, 0)));
    CHECK_EQUAL(0, t.transfer_id);
    CHECK_EQUAL(2u, rx.counters().unexpected_tid);
}

TEST(DroneCanReceiver, ContinuationWithAnotherTransferIdIsUnexpected) {
    const StatusFrames a = status(10, 4);
    const StatusFrames b = status(10, 5);
    CHECK_EQUAL(0, feed({a.f[0], b.f[1]}));
    CHECK_EQUAL(1u, rx.counters().unexpected_tid);
}

TEST(DroneCanReceiver, ShortFramesAreDroppedAndCounted) {
    CanFrame empty;
    empty.id = composeMessageId(24, kEscStatusId, 10);
    empty.size = 0;
    CHECK_EQUAL(0, feed({empty}));
    // A multi-frame start of 3 bytes (2 CRC bytes + tail, no payload).
    CanFrame tiny = empty;
    tiny.size = 3;
    tiny.data[2] = makeTail(true, false, false, 0);
    CHECK_EQUAL(0, feed({tiny}));
    CHECK_EQUAL(2u, rx.counters().short_frame);
}

TEST(DroneCanReceiver, SourcesAreSeparateAndOtherTypesIgnored) {
    const StatusFrames a = status(10, 0, 1);
    const StatusFrames b = status(11, 0, 2);
    CHECK_EQUAL(2, feed({a.f[0], b.f[0], a.f[1], b.f[1], a.f[2], b.f[2]}));
    CHECK_EQUAL(11, t.source_node);
    CanFrame raw;
    raw.id = composeMessageId(7, kRawCommandId, 1);
    raw.size = 1;
    raw.data[0] = 0xC0;
    CHECK_EQUAL(0, feed({raw}));
    CHECK_EQUAL(1u, rx.counters().ignored);
    // A single-frame NodeStatus is delivered as is.
    NodeStatus ns;
    ns.uptime_sec = 3;
    std::uint8_t payload[7];
    encodeNodeStatus(ns, payload);
    CanFrame f;
    encodeTransfer(composeMessageId(24, kNodeStatusId, 10), kNodeStatusSignature, payload, 7, 0, &f,
                   1);
    CHECK_EQUAL(1, feed({f}));
    CHECK_EQUAL(kNodeStatusId, t.data_type_id);
    CHECK_EQUAL(7u, t.size);
}
