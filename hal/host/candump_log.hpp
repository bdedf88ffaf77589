// Frames in `candump -l` format, one a line:
//   (seconds.microseconds) canN IDHEX#DATAHEX
// with 29-bit ids as eight upper-case hex digits (candump's extended-frame
// form), e.g. `(1700000000.123456) can1 1404067F#135B055FF3C75DD3`, so
// can-utils and python-can's CanutilsLogReader read it. The time is the bus
// clock plus `epoch` (so a simulated run looks like a dated capture).
// The per-frame path formats into a fixed buffer and allocates nothing; the
// buffer goes to the FILE* when it is nearly full and on flush() (the owner's
// call, and the destructor's).
#pragma once

#include <array>
#include <cstddef>
#include <cstdio>

#include "hal/can_bus.hpp"
#include "hal/clock.hpp"
#include "hal/host/sim_can_bus.hpp"

namespace rigidlift::hal::host {

// One line (with its '\n') into `out`; returns its length, 0 when `capacity`
// is too small (a line is at most 64 bytes).
std::size_t formatCandumpLine(char* out, std::size_t capacity, Nanoseconds time,
                              const char* interface_name, const CanFrame& frame) noexcept;

class CandumpLog final : public CanFrameObserver {
  public:
    static constexpr std::size_t kBufferSize = 16384;

    // `out` is not owned; `interface_name` (e.g. "can1") is copied (at most 15 chars).
    CandumpLog(std::FILE* out, const char* interface_name, Nanoseconds epoch = 0) noexcept;
    ~CandumpLog() override;
    CandumpLog(const CandumpLog&) = delete;
    CandumpLog& operator=(const CandumpLog&) = delete;

    void write(Nanoseconds time, const CanFrame& frame) noexcept;
    void onBusFrame(Nanoseconds now, const CanFrame& frame, bool) noexcept override {
        write(now, frame);
    }
    // Writes the buffer out; false when the FILE* reported an error.
    bool flush() noexcept;
    std::size_t lines() const noexcept { return lines_; }

  private:
    std::FILE* out_;
    std::array<char, 16> interface_{};
    Nanoseconds epoch_;
    std::array<char, kBufferSize> buffer_{};
    std::size_t used_ = 0;
    std::size_t lines_ = 0;
    bool failed_ = false;
};

}  // namespace rigidlift::hal::host
