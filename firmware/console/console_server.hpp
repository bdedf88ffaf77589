// The serial console's server: one normal-priority thread that reads a
// terminal descriptor (hal/linux/serial_console: a serial device or a
// pseudo-terminal master), runs the bytes through the LineEditor, writes the
// echo, and hands each complete line to a ConsoleHandler, whose answer it
// writes followed by the prompt. It never blocks on its client: output goes
// through a bounded buffer and non-blocking writes, and what does not fit is
// dropped and counted. A client leaving (EIO/POLLHUP on a pty master) is
// waited out 50 ms at a time, and the next client gets the banner again
// (docs/console.md, "Transport").
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <thread>

#include "firmware/console/line_editor.hpp"
#include "firmware/console/output_buffer.hpp"

namespace rigidlift::firmware::console {

// The command interpreter. Called on the console thread, one line at a time,
// with printable ASCII of 1..256 characters; never on the real-time thread.
class ConsoleHandler {
  public:
    virtual ~ConsoleHandler();
    // The answer to one line ("\n" is enough between lines; the server sends
    // "\r\n" to the terminal). An empty answer prints just the prompt.
    virtual std::string handleLine(std::string_view line) = 0;
};

inline constexpr std::string_view kConsolePrompt = "rigidlift> ";
inline constexpr std::string_view kConsoleBanner = "rigidlift console: type help\r\n";
inline constexpr std::string_view kConsoleTooLong = "ERR line longer than 256 bytes\r\n";
inline constexpr std::string_view kConsoleBinary = "ERR binary input (only printable ASCII)\r\n";

class ConsoleServer {
  public:
    static constexpr std::size_t kOutputCapacity = 64 * 1024;
    static constexpr std::size_t kReadChunk = 4096;
    static constexpr int kPollTimeoutMs = 100;  // stop() is seen within this
    static constexpr int kHangupWaitMs = 50;    // between retries while no client is there

    // A snapshot of the counters (each read atomically, not all at one instant).
    struct Counters {
        std::uint64_t lines = 0;          // lines handed to the handler
        std::uint64_t too_long = 0;       // lines answered with kConsoleTooLong
        std::uint64_t binary = 0;         // lines answered with kConsoleBinary
        std::uint64_t cancelled = 0;      // Ctrl-C
        std::uint64_t bytes_in = 0;       // bytes read from the descriptor
        std::uint64_t bytes_dropped = 0;  // output that did not fit the buffer
        std::uint64_t eio_waits = 0;      // 50 ms waits for a client (EIO, POLLHUP, EOF)
    };

    // Takes ownership of `fd` (closed by the destructor); it must be
    // non-blocking. `handler` must outlive the server. The banner is written
    // at start() and to every client that comes back after a hangup, each
    // time followed by the prompt.
    ConsoleServer(int fd, ConsoleHandler& handler, std::string_view banner = kConsoleBanner);
    ~ConsoleServer();
    ConsoleServer(const ConsoleServer&) = delete;
    ConsoleServer& operator=(const ConsoleServer&) = delete;

    // Starts the thread when it is not running (again after a stop()).
    // Throws std::system_error when the thread cannot be created.
    void start();
    // Stops and joins the thread; idempotent, and the destructor calls it.
    void stop();
    Counters counters() const noexcept;

  private:
    void run();
    void greet();
    void onInput(std::size_t count);
    void onStep(const LineEditor::Step& step);
    void queue(std::string_view bytes) noexcept;
    void queueAnswer(std::string_view answer) noexcept;
    bool flush();  // false on a hangup
    void waitForClient();

    int fd_;
    ConsoleHandler& handler_;
    std::string banner_;
    std::thread thread_;
    std::atomic<bool> stop_requested_{false};

    // The server thread's own state.
    LineEditor editor_;
    OutputBuffer output_{kOutputCapacity};
    std::array<std::uint8_t, kReadChunk> input_{};
    bool hung_up_ = false;  // the last client left; greet the next

    struct AtomicCounters {
        std::atomic<std::uint64_t> lines{0};
        std::atomic<std::uint64_t> too_long{0};
        std::atomic<std::uint64_t> binary{0};
        std::atomic<std::uint64_t> cancelled{0};
        std::atomic<std::uint64_t> bytes_in{0};
        std::atomic<std::uint64_t> bytes_dropped{0};
        std::atomic<std::uint64_t> eio_waits{0};
    };
    AtomicCounters counters_;
};

}  // namespace rigidlift::firmware::console
