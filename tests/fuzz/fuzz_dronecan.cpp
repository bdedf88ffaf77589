// DroneCAN frames and multi-frame transfers (drivers/dronecan): what any node
// on the vehicle's CAN bus can send. The input is a sequence of frames, each
//   u32 id (little-endian; the 29-bit identifier, upper bits masked as
//   SocketCAN does), u8 size (low 4 bits: 0..15, so the receiver's guard for
//   a size over 8 is reached too), size bytes of data (at most 8 stored),
//   u8 time step (x 10 ms, so the 2 s transfer-id timeout is reached),
// fed to a Receiver of the ESC driver's four data types; every delivered
// transfer goes to its message decoder. The whole input is also decoded as
// each message's payload. Invariants: a transfer is of an accepted type from
// a node 1..127 with a payload of at most kMaxTransferPayload; a decoded
// message's fields are in their DSDL ranges and survive encode -> decode.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "drivers/dronecan/messages.hpp"
#include "drivers/dronecan/transport.hpp"
#include "fuzz_check.hpp"
#include "hal/can_bus.hpp"

namespace can = rigidlift::drivers::dronecan;

namespace {

bool sameFloat(float a, float b) {
    return (std::isnan(a) && std::isnan(b)) || a == b;
}

void decodePayload(int data_type_id, const std::uint8_t* payload, std::size_t size) {
    std::array<std::uint8_t, 64> again{};
    if (data_type_id == can::kRawCommandId) {
        can::RawCommand m;
        if (!can::decodeRawCommand(payload, size, m)) return;
        RIGIDLIFT_FUZZ_CHECK(m.count >= 0 && m.count <= can::kRawCommandMaxChannels,
                             "RawCommand channel count out of range");
        std::array<int, can::kRawCommandMaxChannels> values{};
        for (int k = 0; k < m.count; ++k) {
            RIGIDLIFT_FUZZ_CHECK(m.cmd[k] >= can::kRawCommandMin && m.cmd[k] <= can::kRawCommandMax,
                                 "RawCommand value outside int14");
            values[k] = m.cmd[k];
        }
        const std::size_t n = can::encodeRawCommand(values.data(), m.count, again.data());
        RIGIDLIFT_FUZZ_CHECK(n == size, "RawCommand re-encodes to another size");
        can::RawCommand back;
        RIGIDLIFT_FUZZ_CHECK(can::decodeRawCommand(again.data(), n, back) &&
                                 back.count == m.count && back.cmd == m.cmd,
                             "RawCommand does not survive encode -> decode");
    } else if (data_type_id == can::kEscStatusId) {
        can::EscStatus m;
        if (!can::decodeEscStatus(payload, size, m)) return;
        RIGIDLIFT_FUZZ_CHECK(m.rpm >= -(1 << 17) && m.rpm < (1 << 17),
                             "esc.Status rpm outside int18");
        RIGIDLIFT_FUZZ_CHECK(m.power_rating_pct <= 127 && m.esc_index <= 31,
                             "esc.Status field outside its bits");
        const std::size_t n = can::encodeEscStatus(m, again.data());
        can::EscStatus back;
        RIGIDLIFT_FUZZ_CHECK(
            n == can::kEscStatusSize && can::decodeEscStatus(again.data(), n, back),
            "esc.Status does not re-encode");
        RIGIDLIFT_FUZZ_CHECK(
            back.error_count == m.error_count && back.rpm == m.rpm &&
                back.power_rating_pct == m.power_rating_pct && back.esc_index == m.esc_index &&
                sameFloat(back.voltage, m.voltage) && sameFloat(back.current, m.current) &&
                sameFloat(back.temperature, m.temperature),
            "esc.Status does not survive encode -> decode");
    } else if (data_type_id == can::kNodeStatusId) {
        can::NodeStatus m;
        if (!can::decodeNodeStatus(payload, size, m)) return;
        RIGIDLIFT_FUZZ_CHECK(m.health <= 3 && m.mode <= 7 && m.sub_mode <= 7,
                             "NodeStatus field outside its bits");
        const std::size_t n = can::encodeNodeStatus(m, again.data());
        can::NodeStatus back;
        RIGIDLIFT_FUZZ_CHECK(n == can::kNodeStatusSize &&
                                 can::decodeNodeStatus(again.data(), n, back) &&
                                 back.uptime_sec == m.uptime_sec && back.health == m.health &&
                                 back.mode == m.mode && back.sub_mode == m.sub_mode &&
                                 back.vendor_specific_status_code == m.vendor_specific_status_code,
                             "NodeStatus does not survive encode -> decode");
    } else if (data_type_id == can::kArmingStatusId) {
        std::uint8_t status = 0;
        if (!can::decodeArmingStatus(payload, size, status)) return;
        const std::size_t n = can::encodeArmingStatus(status, again.data());
        std::uint8_t back = 0;
        RIGIDLIFT_FUZZ_CHECK(
            n == 1 && can::decodeArmingStatus(again.data(), n, back) && back == status,
            "ArmingStatus does not survive encode -> decode");
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const can::DataTypeInfo kTypes[] = {
        {can::kRawCommandId, can::kRawCommandSignature},
        {can::kEscStatusId, can::kEscStatusSignature},
        {can::kNodeStatusId, can::kNodeStatusSignature},
        {can::kArmingStatusId, can::kArmingStatusSignature},
    };
    can::Receiver receiver(kTypes, 4);
    rigidlift::hal::Nanoseconds now = 0;
    std::size_t pos = 0;
    while (pos + 5 <= size) {
        rigidlift::hal::CanFrame frame;
        std::uint32_t id = 0;
        std::memcpy(&id, data + pos, 4);  // the machine is little-endian (x86-64, aarch64)
        frame.id = id & rigidlift::hal::kCanExtendedIdMask;
        const std::uint8_t declared = data[pos + 4] & 0x0F;
        pos += 5;
        const std::size_t stored = declared < 8 ? declared : 8;
        const std::size_t available = size - pos < stored ? size - pos : stored;
        std::memcpy(frame.data.data(), data + pos, available);
        pos += available;
        frame.size = declared;
        if (pos < size) now += static_cast<rigidlift::hal::Nanoseconds>(data[pos++]) * 10'000'000;

        can::MessageId mid;
        if (can::parseMessageId(frame.id, mid)) {
            RIGIDLIFT_FUZZ_CHECK(can::composeMessageId(mid.priority, mid.data_type_id,
                                                       mid.source_node) == frame.id ||
                                     mid.source_node == 0,
                                 "a message id does not survive parse -> compose");
        }
        can::Transfer t;
        if (receiver.accept(frame, now, t)) {
            RIGIDLIFT_FUZZ_CHECK(t.size <= can::kMaxTransferPayload, "a transfer over the maximum");
            RIGIDLIFT_FUZZ_CHECK(t.source_node >= 1 && t.source_node <= 127,
                                 "a transfer from an invalid node");
            RIGIDLIFT_FUZZ_CHECK(t.transfer_id >= 0 && t.transfer_id < can::kTransferIdCount,
                                 "a transfer id out of range");
            bool known = false;
            for (const auto& ty : kTypes) known = known || ty.data_type_id == t.data_type_id;
            RIGIDLIFT_FUZZ_CHECK(known, "a transfer of a type not asked for");
            decodePayload(t.data_type_id, t.payload.data(), t.size);
        }
    }
    for (const auto& ty : kTypes) decodePayload(ty.data_type_id, data, size);
    return 0;
}
