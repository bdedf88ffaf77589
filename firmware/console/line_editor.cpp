#include "firmware/console/line_editor.hpp"

#include <algorithm>

namespace rigidlift::firmware::console {

namespace {

constexpr std::uint8_t kBackspace = 0x08;
constexpr std::uint8_t kTab = 0x09;
constexpr std::uint8_t kLf = 0x0A;
constexpr std::uint8_t kCr = 0x0D;
constexpr std::uint8_t kCtrlC = 0x03;
constexpr std::uint8_t kCtrlU = 0x15;
constexpr std::uint8_t kDel = 0x7F;

constexpr std::string_view kNewLine = "\r\n";
constexpr std::string_view kCancelEcho = "^C\r\n";
constexpr std::string_view kEraseOne = "\b \b";

bool printable(std::uint8_t byte) {
    return byte >= 0x20 && byte <= 0x7E;
}

}  // namespace

LineEditor::Step LineEditor::feed(std::uint8_t byte) noexcept {
    // The second byte of a CR LF (or LF CR) pair: the line already ended.
    const std::uint8_t pair = pair_;
    pair_ = 0;
    if (pair != 0 && byte == pair) return {};

    if (byte == kCr || byte == kLf) {
        pair_ = byte == kCr ? kLf : kCr;
        return endLine();
    }
    if (byte == kCtrlC) {
        length_ = 0;
        mark_ = Mark::kClean;
        ++counters_.cancelled;
        return {kCancelEcho, LineEvent::kCancelled, {}};
    }
    if (byte == kCtrlU) {
        // Erases what the terminal shows, which for a marked line is the text
        // typed before the mark; the line starts clean.
        mark_ = Mark::kClean;
        return erase(length_);
    }
    if (mark_ != Mark::kClean) return {};  // discarded until the line's end

    if (byte == kBackspace || byte == kDel) return erase(length_ > 0 ? 1 : 0);
    if (byte == kTab) byte = ' ';
    if (!printable(byte)) {
        mark_ = Mark::kBinary;
        return {};
    }
    if (length_ == kMaxLine) {
        mark_ = Mark::kTooLong;
        return {};
    }
    line_[length_++] = static_cast<char>(byte);
    return {std::string_view(&line_[length_ - 1], 1), LineEvent::kNone, {}};
}

void LineEditor::reset() noexcept {
    length_ = 0;
    mark_ = Mark::kClean;
    pair_ = 0;
}

LineEditor::Step LineEditor::endLine() noexcept {
    Step step{kNewLine, LineEvent::kNone, {}};
    if (mark_ == Mark::kBinary) {
        step.event = LineEvent::kBinary;
        ++counters_.binary;
    } else if (mark_ == Mark::kTooLong) {
        step.event = LineEvent::kTooLong;
        ++counters_.too_long;
    } else if (length_ == 0) {
        step.event = LineEvent::kEmpty;
    } else {
        // The view stays valid: the next feed() writes line_[0] only after
        // the caller is done with this step.
        step.event = LineEvent::kLine;
        step.line = std::string_view(line_, length_);
        ++counters_.lines;
    }
    length_ = 0;
    mark_ = Mark::kClean;
    return step;
}

LineEditor::Step LineEditor::erase(std::size_t count) noexcept {
    count = std::min(count, length_);
    length_ -= count;
    for (std::size_t k = 0; k < count; ++k)
        std::copy(kEraseOne.begin(), kEraseOne.end(), &echo_[k * kEraseOne.size()]);
    return {std::string_view(echo_, count * kEraseOne.size()), LineEvent::kNone, {}};
}

}  // namespace rigidlift::firmware::console
