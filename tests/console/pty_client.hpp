// The test's side of a console terminal, as picocom opens one: the slave path
// (or a master descriptor) raw, non-blocking; writes and reads with generous
// deadlines, never fixed sleeps (a loaded 2-core machine must not flake them).
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstddef>
#include <functional>
#include <mutex>
#include <stdexcept>
#include <string>
#include <string_view>
#include <thread>

#include "firmware/console/console_server.hpp"

namespace console_test {

using Clock = std::chrono::steady_clock;
inline constexpr std::chrono::seconds kDeadline{5};

// Polls `condition` every millisecond until it holds or `deadline` passes.
inline bool waitFor(const std::function<bool()>& condition,
                    std::chrono::milliseconds deadline = kDeadline) {
    const auto end = Clock::now() + deadline;
    while (!condition()) {
        if (Clock::now() > end) return false;
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return true;
}

class Terminal {
  public:
    Terminal() = default;
    explicit Terminal(int fd) : fd_(fd) {}
    ~Terminal() { close(); }
    Terminal(const Terminal&) = delete;
    Terminal& operator=(const Terminal&) = delete;

    // Opens a pty slave the way picocom does: non-blocking, no controlling
    // terminal, raw mode (TCSANOW: what the server already wrote stays).
    bool open(const std::string& path) {
        close();
        fd_ = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
        if (fd_ < 0) return false;
        termios tio{};
        if (::tcgetattr(fd_, &tio) < 0) return false;
        ::cfmakeraw(&tio);
        return ::tcsetattr(fd_, TCSANOW, &tio) == 0;
    }
    void close() {
        if (fd_ >= 0) ::close(fd_);
        fd_ = -1;
    }
    int fd() const { return fd_; }

    // Writes all of `bytes`, reading (into received()) whenever the write
    // would block, so a server echoing into a full terminal cannot deadlock
    // the test unless `read_while_waiting` is false.
    bool send(std::string_view bytes, bool read_while_waiting = true) {
        const auto end = Clock::now() + kDeadline * 2;
        while (!bytes.empty()) {
            const ssize_t n = ::write(fd_, bytes.data(), bytes.size());
            if (n > 0) {
                bytes.remove_prefix(static_cast<std::size_t>(n));
                continue;
            }
            if (n < 0 && errno != EAGAIN && errno != EINTR) return false;
            if (Clock::now() > end) return false;
            pollfd p{fd_, static_cast<short>(POLLOUT | (read_while_waiting ? POLLIN : 0)), 0};
            ::poll(&p, 1, 10);
            if (read_while_waiting && (p.revents & POLLIN)) readAvailable();
        }
        return true;
    }
    // Appends what can be read now to received().
    void readAvailable() {
        char chunk[4096];
        for (;;) {
            const ssize_t n = ::read(fd_, chunk, sizeof chunk);
            if (n <= 0) return;
            received_.append(chunk, static_cast<std::size_t>(n));
        }
    }
    // Reads until received() holds `needle` after `from`; its end offset, or npos.
    std::size_t readUntil(std::string_view needle, std::size_t from = 0,
                          std::chrono::milliseconds deadline = kDeadline) {
        const auto end = Clock::now() + deadline;
        for (;;) {
            const std::size_t at = received_.find(needle, from);
            if (at != std::string::npos) return at + needle.size();
            if (Clock::now() > end) return std::string::npos;
            pollfd p{fd_, POLLIN, 0};
            ::poll(&p, 1, 10);
            readAvailable();
        }
    }
    std::string& received() { return received_; }

  private:
    int fd_ = -1;
    std::string received_;
};

// Answers "got: <line>" (plus `padding` bytes of 'x' when set), and remembers
// what it was given: the count, the longest line, whether any byte was not
// printable ASCII, and the last line.
class RecordingHandler : public rigidlift::firmware::console::ConsoleHandler {
  public:
    std::string handleLine(std::string_view line) override {
        std::lock_guard<std::mutex> lock(mutex_);
        ++calls_;
        if (line.size() > longest_) longest_ = line.size();
        for (char c : line)
            if (c < 0x20 || c > 0x7E) non_printable_ = true;
        last_ = std::string(line);
        if (throw_on_ == last_) throw std::runtime_error("handler failed");
        return "got: " + last_ + std::string(padding_, 'x');
    }
    std::size_t calls() const {
        std::lock_guard<std::mutex> lock(mutex_);
        return calls_;
    }
    std::size_t longest() const {
        std::lock_guard<std::mutex> lock(mutex_);
        return longest_;
    }
    bool sawNonPrintable() const {
        std::lock_guard<std::mutex> lock(mutex_);
        return non_printable_;
    }
    std::string last() const {
        std::lock_guard<std::mutex> lock(mutex_);
        return last_;
    }
    void setPadding(std::size_t padding) {
        std::lock_guard<std::mutex> lock(mutex_);
        padding_ = padding;
    }
    void throwOn(std::string line) {
        std::lock_guard<std::mutex> lock(mutex_);
        throw_on_ = std::move(line);
    }

  private:
    mutable std::mutex mutex_;
    std::size_t calls_ = 0;
    std::size_t longest_ = 0;
    bool non_printable_ = false;
    std::string last_;
    std::size_t padding_ = 0;
    std::string throw_on_ = "\x01";  // never a line
};

}  // namespace console_test
