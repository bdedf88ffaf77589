// The serial console's line discipline: bytes typed into a raw terminal
// (picocom, screen, minicom) in, the echo to send back and completed lines
// out. Pure: no I/O, no heap (one fixed line buffer), so every rule is
// unit-tested byte for byte (docs/console.md, "Transport").
//   0x20..0x7E      appended and echoed; Tab (0x09) counts as a space
//   BS 0x08, DEL    erase one character: echo "\b \b" (nothing when empty)
//   Ctrl-U 0x15     erase the whole line: one "\b \b" per character
//   Ctrl-C 0x03     discard the line: echo "^C\r\n", kCancelled
//   CR or LF        end the line: echo "\r\n"; a CR LF or LF CR pair is one end
//   anything else   (control codes, ESC sequences, bytes >= 0x80) marks the
//                   line binary: kBinary at its end, never handed on
//   byte 257        marks the line too long: kTooLong at its end
// A marked line (binary or too long) echoes nothing and discards every byte
// until its end, except Ctrl-C (cancels it) and Ctrl-U (erases what is shown
// and starts a clean line): the user can always get out of it. Marked bytes
// are never stored, so a kLine's text is printable ASCII only.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace rigidlift::firmware::console {

enum class LineEvent : std::uint8_t {
    kNone,       // the line goes on
    kLine,       // a complete line of printable ASCII, 1..kMaxLine characters
    kEmpty,      // Enter on an empty line: just a new prompt
    kCancelled,  // Ctrl-C
    kBinary,     // the line held a byte that is not printable ASCII
    kTooLong,    // the line was longer than kMaxLine
};

class LineEditor {
  public:
    static constexpr std::size_t kMaxLine = 256;

    struct Counters {
        std::uint64_t lines = 0;  // kLine events (empty lines are not counted)
        std::uint64_t too_long = 0;
        std::uint64_t binary = 0;
        std::uint64_t cancelled = 0;
    };

    // What one byte produced. Both views point into the editor and are valid
    // until the next feed() or reset().
    struct Step {
        std::string_view echo;  // bytes to write back to the terminal, often empty
        LineEvent event = LineEvent::kNone;
        std::string_view line;  // the text, for kLine only
    };

    Step feed(std::uint8_t byte) noexcept;
    // Forgets the line being typed (the client went away); keeps the counters.
    void reset() noexcept;
    const Counters& counters() const noexcept { return counters_; }

  private:
    enum class Mark : std::uint8_t { kClean, kBinary, kTooLong };

    Step endLine() noexcept;
    Step erase(std::size_t count) noexcept;

    char line_[kMaxLine]{};
    std::size_t length_ = 0;
    Mark mark_ = Mark::kClean;
    // The byte (CR or LF) that would complete the pair begun by the previous
    // byte, which ended a line; 0 when the previous byte was not a line end.
    std::uint8_t pair_ = 0;
    // Ctrl-U's echo: three bytes per erased character.
    char echo_[3 * kMaxLine]{};
    Counters counters_{};
};

}  // namespace rigidlift::firmware::console
