#include "drivers/dronecan/transport.hpp"

#include <algorithm>

#include "drivers/dronecan/crc16.hpp"

namespace rigidlift::drivers::dronecan {

std::uint32_t composeMessageId(int priority, int data_type_id, int source_node) noexcept {
    return (static_cast<std::uint32_t>(priority & 0x1F) << 24) |
           (static_cast<std::uint32_t>(data_type_id & 0xFFFF) << 8) |
           static_cast<std::uint32_t>(source_node & 0x7F);
}

bool parseMessageId(std::uint32_t id, MessageId& out) noexcept {
    id &= hal::kCanExtendedIdMask;
    if (id & 0x80u) return false;  // service frame
    out.priority = static_cast<int>((id >> 24) & 0x1F);
    out.source_node = static_cast<int>(id & 0x7F);
    out.data_type_id = static_cast<int>((id >> 8) & 0xFFFF);
    if (out.source_node == 0) out.data_type_id &= 0x3;  // anonymous: discriminator above
    return true;
}

std::uint8_t makeTail(bool start, bool end, bool toggle, int transfer_id) noexcept {
    return static_cast<std::uint8_t>((start ? 0x80 : 0) | (end ? 0x40 : 0) | (toggle ? 0x20 : 0) |
                                     (transfer_id & 0x1F));
}

Tail parseTail(std::uint8_t byte) noexcept {
    return {(byte & 0x80) != 0, (byte & 0x40) != 0, (byte & 0x20) != 0, byte & 0x1F};
}

int transferIdForwardDistance(int a, int b) noexcept {
    return ((b - a) % kTransferIdCount + kTransferIdCount) % kTransferIdCount;
}

int framesForPayload(std::size_t size) noexcept {
    if (size <= 7) return 1;
    return static_cast<int>((size + 2 + 6) / 7);
}

int encodeTransfer(std::uint32_t id, std::uint64_t signature, const std::uint8_t* payload,
                   std::size_t size, int transfer_id, hal::CanFrame* out, int max_frames) noexcept {
    const int frames = framesForPayload(size);
    if (frames > max_frames) return 0;
    if (frames == 1) {
        hal::CanFrame& f = out[0];
        f = hal::CanFrame{};
        f.id = id & hal::kCanExtendedIdMask;
        std::copy(payload, payload + size, f.data.begin());
        f.data[size] = makeTail(true, true, false, transfer_id);
        f.size = static_cast<std::uint8_t>(size + 1);
        return 1;
    }
    const std::uint16_t crc = crc16Add(crc16Signature(signature), payload, size);
    // The stream: CRC low byte, CRC high byte, payload.
    const std::size_t stream = size + 2;
    auto streamByte = [&](std::size_t k) -> std::uint8_t {
        if (k == 0) return static_cast<std::uint8_t>(crc & 0xFF);
        if (k == 1) return static_cast<std::uint8_t>(crc >> 8);
        return payload[k - 2];
    };
    std::size_t pos = 0;
    for (int n = 0; n < frames; ++n) {
        hal::CanFrame& f = out[n];
        f = hal::CanFrame{};
        f.id = id & hal::kCanExtendedIdMask;
        const std::size_t chunk = std::min<std::size_t>(7, stream - pos);
        for (std::size_t k = 0; k < chunk; ++k) f.data[k] = streamByte(pos + k);
        pos += chunk;
        f.data[chunk] = makeTail(n == 0, n == frames - 1, (n % 2) == 1, transfer_id);
        f.size = static_cast<std::uint8_t>(chunk + 1);
    }
    return frames;
}

Receiver::Receiver(const DataTypeInfo* types, int count) noexcept {
    type_count_ = std::clamp(count, 0, kMaxAcceptedTypes);
    for (int k = 0; k < type_count_; ++k) types_[k] = types[k];
}

Receiver::Slot* Receiver::findSlot(int source, int data_type_id, hal::Nanoseconds now) noexcept {
    Slot* free_slot = nullptr;
    Slot* stale = nullptr;
    for (Slot& s : slots_) {
        if (s.used && s.source == source && s.data_type_id == data_type_id) return &s;
        if (!s.used && free_slot == nullptr) free_slot = &s;
        if (s.used && now - s.last_frame > kTransferIdTimeout &&
            (stale == nullptr || s.last_frame < stale->last_frame))
            stale = &s;
    }
    Slot* slot = free_slot != nullptr ? free_slot : stale;
    if (slot == nullptr) return nullptr;
    *slot = Slot{};
    slot->source = source;
    slot->data_type_id = data_type_id;
    return slot;  // used stays false until a start frame takes it
}

bool Receiver::accept(const hal::CanFrame& frame, hal::Nanoseconds now, Transfer& out) noexcept {
    MessageId mid;
    if (!parseMessageId(frame.id, mid)) {
        ++counters_.ignored;
        return false;
    }
    const DataTypeInfo* type = nullptr;
    for (int k = 0; k < type_count_; ++k)
        if (types_[k].data_type_id == mid.data_type_id) type = &types_[k];
    if (type == nullptr || mid.source_node == 0) {
        ++counters_.ignored;
        return false;
    }
    if (frame.size == 0 || frame.size > 8) {
        ++counters_.short_frame;
        return false;
    }
    const Tail tail = parseTail(frame.data[frame.size - 1]);
    const std::size_t data_size = frame.size - 1u;

    Slot* slot = findSlot(mid.source_node, mid.data_type_id, now);
    if (slot == nullptr) {
        ++counters_.no_slot;
        return false;
    }
    const bool fresh = !slot->used;
    const bool timed_out = !fresh && now - slot->last_frame > kTransferIdTimeout;

    if (tail.start) {
        // The specification's reset rule (4.1): a start frame whose transfer
        // id is not the previous one begins a new transfer. Only a repeat of
        // the transfer just delivered is a duplicate; an older id is a sender
        // that restarted its counter (an ESC that rebooted starts at 0) and
        // must be heard at once, not after the 2 s timeout.
        const std::uint8_t previous = static_cast<std::uint8_t>(
            (slot->expected_tid + kTransferIdCount - 1) % kTransferIdCount);
        const bool repeat = !slot->in_progress && tail.transfer_id == previous;
        if (!fresh && !timed_out && repeat) {
            ++counters_.unexpected_tid;
            return false;
        }
        if (slot->in_progress) ++counters_.abandoned;
        if (tail.toggle) {  // a first frame's toggle is 0
            ++counters_.wrong_toggle;
            slot->in_progress = false;
            return false;
        }
        if (!tail.end && frame.size <= 3) {
            ++counters_.short_frame;
            slot->in_progress = false;
            return false;
        }
        slot->used = true;
        slot->signature = type->signature;
        slot->last_frame = now;
        slot->expected_tid = tail.transfer_id;
        if (tail.end) {  // single frame: no CRC
            slot->in_progress = false;
            slot->expected_tid = (tail.transfer_id + 1) % kTransferIdCount;
            out.data_type_id = mid.data_type_id;
            out.source_node = mid.source_node;
            out.priority = mid.priority;
            out.transfer_id = tail.transfer_id;
            out.size = data_size;
            std::copy(frame.data.begin(), frame.data.begin() + data_size, out.payload.begin());
            ++counters_.transfers;
            return true;
        }
        slot->in_progress = true;
        slot->next_toggle = true;
        slot->crc_expected = static_cast<std::uint16_t>(frame.data[0] | (frame.data[1] << 8));
        slot->crc = crc16Signature(type->signature);
        slot->size = data_size - 2;
        std::copy(frame.data.begin() + 2, frame.data.begin() + data_size, slot->buffer.begin());
        slot->crc = crc16Add(slot->crc, frame.data.data() + 2, data_size - 2);
        return false;
    }

    // A continuation frame.
    if (fresh || !slot->in_progress || timed_out) {
        if (!fresh && slot->in_progress) ++counters_.abandoned;
        slot->in_progress = false;
        ++counters_.missed_start;
        return false;
    }
    if (tail.transfer_id != slot->expected_tid) {
        ++counters_.unexpected_tid;
        return false;
    }
    if (tail.toggle != slot->next_toggle) {
        ++counters_.wrong_toggle;
        return false;
    }
    if (slot->size + data_size > kMaxTransferPayload) {
        ++counters_.overflow;
        slot->in_progress = false;
        return false;
    }
    std::copy(frame.data.begin(), frame.data.begin() + data_size,
              slot->buffer.begin() + slot->size);
    slot->size += data_size;
    slot->crc = crc16Add(slot->crc, frame.data.data(), data_size);
    slot->last_frame = now;
    slot->next_toggle = !slot->next_toggle;
    if (!tail.end) return false;

    slot->in_progress = false;
    slot->expected_tid = (tail.transfer_id + 1) % kTransferIdCount;
    if (slot->crc != slot->crc_expected) {
        ++counters_.bad_crc;
        return false;
    }
    out.data_type_id = mid.data_type_id;
    out.source_node = mid.source_node;
    out.priority = mid.priority;
    out.transfer_id = tail.transfer_id;
    out.size = slot->size;
    std::copy(slot->buffer.begin(), slot->buffer.begin() + slot->size, out.payload.begin());
    ++counters_.transfers;
    return true;
}

}  // namespace rigidlift::drivers::dronecan
