// CSV logs (the simulator's log.csv, the board's flight.csv and attitude.csv),
// written with fixed buffers and std::to_chars: nothing allocates per row.
#pragma once

#include <array>
#include <cstdio>
#include <string>

namespace rigidlift::firmware {

class CsvWriter {
  public:
    // Opens `path` for writing; ok() tells whether it worked.
    explicit CsvWriter(const std::string& path);
    ~CsvWriter();
    CsvWriter(const CsvWriter&) = delete;
    CsvWriter& operator=(const CsvWriter&) = delete;

    bool ok() const noexcept { return file_ != nullptr; }
    void text(const char* s) noexcept;
    void number(double v) noexcept;  // shortest round-trip form, "nan" for NaN
    void integer(long long v) noexcept;
    void endRow() noexcept;
    // Hands the buffered rows to the kernel and fdatasync()s them: a run cut
    // short keeps every row up to here. False on any write error so far.
    bool flush() noexcept;
    // Flushes and fsyncs; returns false on any write error so far.
    bool close() noexcept;

  private:
    void separator() noexcept;
    void put(const char* s, std::size_t n) noexcept;

    std::FILE* file_ = nullptr;
    std::array<char, 1 << 16> buffer_{};  // stdio's buffer, given up front
    bool row_started_ = false;
    bool error_ = false;
};

}  // namespace rigidlift::firmware
