#include "hal/host/candump_log.hpp"

#include <cstring>

namespace rigidlift::hal::host {

namespace {

constexpr char kHex[] = "0123456789ABCDEF";

// Unsigned decimal of exactly `digits` digits (zero padded) when digits > 0,
// else as many as needed; returns the characters written.
std::size_t putDecimal(char* out, std::uint64_t value, int digits) {
    char tmp[24];
    int n = 0;
    do {
        tmp[n++] = static_cast<char>('0' + value % 10);
        value /= 10;
    } while (value != 0 && n < 24);
    while (n < digits) tmp[n++] = '0';
    for (int k = 0; k < n; ++k) out[k] = tmp[n - 1 - k];
    return static_cast<std::size_t>(n);
}

}  // namespace

std::size_t formatCandumpLine(char* out, std::size_t capacity, Nanoseconds time,
                              const char* interface_name, const CanFrame& frame) noexcept {
    char line[96];
    std::size_t n = 0;
    if (time < 0) time = 0;
    const std::uint64_t micros = static_cast<std::uint64_t>(time / 1000);
    line[n++] = '(';
    n += putDecimal(line + n, micros / 1000000, 0);
    line[n++] = '.';
    n += putDecimal(line + n, micros % 1000000, 6);
    line[n++] = ')';
    line[n++] = ' ';
    for (std::size_t k = 0; interface_name[k] != '\0' && k < 15; ++k) line[n++] = interface_name[k];
    line[n++] = ' ';
    const std::uint32_t id = frame.id & kCanExtendedIdMask;
    for (int shift = 28; shift >= 0; shift -= 4) line[n++] = kHex[(id >> shift) & 0xF];
    line[n++] = '#';
    const int size = frame.size > 8 ? 8 : frame.size;
    for (int k = 0; k < size; ++k) {
        line[n++] = kHex[frame.data[k] >> 4];
        line[n++] = kHex[frame.data[k] & 0xF];
    }
    line[n++] = '\n';
    if (n > capacity) return 0;
    std::memcpy(out, line, n);
    return n;
}

CandumpLog::CandumpLog(std::FILE* out, const char* interface_name, Nanoseconds epoch) noexcept
    : out_(out), epoch_(epoch) {
    std::strncpy(interface_.data(), interface_name, interface_.size() - 1);
}

CandumpLog::~CandumpLog() {
    flush();
}

void CandumpLog::write(Nanoseconds time, const CanFrame& frame) noexcept {
    if (kBufferSize - used_ < 96) flush();
    const std::size_t n = formatCandumpLine(buffer_.data() + used_, kBufferSize - used_,
                                            time + epoch_, interface_.data(), frame);
    used_ += n;
    if (n > 0) ++lines_;
}

bool CandumpLog::flush() noexcept {
    if (used_ > 0 && out_ != nullptr) {
        if (std::fwrite(buffer_.data(), 1, used_, out_) != used_) failed_ = true;
        std::fflush(out_);
    }
    used_ = 0;
    return !failed_;
}

}  // namespace rigidlift::hal::host
