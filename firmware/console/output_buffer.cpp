#include "firmware/console/output_buffer.hpp"

#include <algorithm>
#include <cstring>

namespace rigidlift::firmware::console {

OutputBuffer::OutputBuffer(std::size_t capacity)
    : data_(std::make_unique<char[]>(capacity)), capacity_(capacity) {}

std::size_t OutputBuffer::append(std::string_view bytes) noexcept {
    if (capacity_ - tail_ < bytes.size() && head_ > 0) {
        // Move the pending bytes to the front: a plain array, no ring, since
        // write() wants one contiguous span.
        std::memmove(data_.get(), data_.get() + head_, tail_ - head_);
        tail_ -= head_;
        head_ = 0;
    }
    const std::size_t fits = std::min(bytes.size(), capacity_ - tail_);
    std::memcpy(data_.get() + tail_, bytes.data(), fits);
    tail_ += fits;
    return bytes.size() - fits;
}

std::size_t OutputBuffer::appendAnswer(std::string_view answer) noexcept {
    std::size_t dropped = 0;
    std::size_t begin = 0;
    for (std::size_t k = 0; k < answer.size(); ++k) {
        if (answer[k] != '\n' || (k > 0 && answer[k - 1] == '\r')) continue;
        dropped += append(answer.substr(begin, k - begin));
        dropped += append("\r\n");
        begin = k + 1;
    }
    dropped += append(answer.substr(begin));
    if (!answer.empty() && answer.back() != '\n') dropped += append("\r\n");
    return dropped;
}

void OutputBuffer::consume(std::size_t count) noexcept {
    head_ += std::min(count, tail_ - head_);
    if (head_ == tail_) head_ = tail_ = 0;
}

}  // namespace rigidlift::firmware::console
