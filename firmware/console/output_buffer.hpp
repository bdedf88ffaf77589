// The console's output queue: a fixed capacity, allocated once, filled by the
// server thread and drained by non-blocking write()s. When the terminal does
// not read, what does not fit is dropped and counted: the console never
// blocks on its client and never grows (docs/console.md, "Bounded output").
// Pure: the caller does the write().
#pragma once

#include <cstddef>
#include <memory>
#include <string_view>

namespace rigidlift::firmware::console {

class OutputBuffer {
  public:
    explicit OutputBuffer(std::size_t capacity);

    // Appends what fits of `bytes`; returns how many bytes were dropped.
    std::size_t append(std::string_view bytes) noexcept;
    // Appends an answer for a raw terminal: each "\n" not preceded by "\r"
    // becomes "\r\n", and "\r\n" is added when the answer does not end with
    // "\n" (an empty answer adds nothing). Returns the bytes dropped.
    std::size_t appendAnswer(std::string_view answer) noexcept;

    std::string_view pending() const noexcept { return {data_.get() + head_, tail_ - head_}; }
    void consume(std::size_t count) noexcept;  // after a write() took `count` bytes
    void clear() noexcept { head_ = tail_ = 0; }
    std::size_t capacity() const noexcept { return capacity_; }

  private:
    std::unique_ptr<char[]> data_;
    std::size_t capacity_;
    std::size_t head_ = 0;  // first pending byte
    std::size_t tail_ = 0;  // one past the last
};

}  // namespace rigidlift::firmware::console
