#include "firmware/console/console_server.hpp"

#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <exception>

namespace rigidlift::firmware::console {

ConsoleHandler::~ConsoleHandler() = default;

ConsoleServer::ConsoleServer(int fd, ConsoleHandler& handler, std::string_view banner)
    : fd_(fd), handler_(handler), banner_(banner) {}

ConsoleServer::~ConsoleServer() {
    stop();
    if (fd_ >= 0) ::close(fd_);
}

void ConsoleServer::start() {
    if (thread_.joinable()) return;
    stop_requested_.store(false);
    thread_ = std::thread([this] { run(); });
}

void ConsoleServer::stop() {
    stop_requested_.store(true);
    if (thread_.joinable()) thread_.join();
}

ConsoleServer::Counters ConsoleServer::counters() const noexcept {
    constexpr auto relaxed = std::memory_order_relaxed;
    Counters c;
    c.lines = counters_.lines.load(relaxed);
    c.too_long = counters_.too_long.load(relaxed);
    c.binary = counters_.binary.load(relaxed);
    c.cancelled = counters_.cancelled.load(relaxed);
    c.bytes_in = counters_.bytes_in.load(relaxed);
    c.bytes_dropped = counters_.bytes_dropped.load(relaxed);
    c.eio_waits = counters_.eio_waits.load(relaxed);
    return c;
}

void ConsoleServer::run() {
    // A thread inherits its creator's policy: started from the real-time
    // thread it would be SCHED_FIFO, and a console must never compete with
    // the flight loop. Lowering the policy needs no privilege.
    const sched_param normal{};
    (void)::pthread_setschedparam(::pthread_self(), SCHED_OTHER, &normal);

    hung_up_ = false;  // a restart greets once
    greet();
    while (!stop_requested_.load(std::memory_order_relaxed)) {
        pollfd p{fd_, POLLIN, 0};
        if (!output_.pending().empty()) p.events |= POLLOUT;
        const int ready = ::poll(&p, 1, kPollTimeoutMs);
        if (ready < 0) {
            if (errno != EINTR) waitForClient();  // never spin on a failing poll
            continue;
        }
        const bool hangup = (p.revents & (POLLHUP | POLLERR | POLLNVAL)) != 0;
        if (hung_up_ && !hangup) {  // a client opened the terminal again
            hung_up_ = false;
            greet();
        }
        if (p.revents & POLLIN) {
            // A leaving client's last bytes are still read (POLLIN with
            // POLLHUP); EIO or end of file comes after them.
            const ssize_t n = ::read(fd_, input_.data(), input_.size());
            if (n > 0) {
                onInput(static_cast<std::size_t>(n));
            } else if (n == 0 || (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)) {
                waitForClient();
                continue;
            }
        } else if (hangup) {
            waitForClient();
            continue;
        }
        if (!flush()) waitForClient();
    }
}

void ConsoleServer::greet() {
    queue(banner_);
    queue(kConsolePrompt);
}

void ConsoleServer::onInput(std::size_t count) {
    counters_.bytes_in.fetch_add(count, std::memory_order_relaxed);
    for (std::size_t k = 0; k < count; ++k) onStep(editor_.feed(input_[k]));
}

void ConsoleServer::onStep(const LineEditor::Step& step) {
    if (!step.echo.empty()) queue(step.echo);
    switch (step.event) {
        case LineEvent::kNone:
            return;
        case LineEvent::kLine: {
            counters_.lines.fetch_add(1, std::memory_order_relaxed);
            std::string answer;
            // An interpreter's exception must not end the console (an
            // exception leaving a std::thread ends the process).
            try {
                answer = handler_.handleLine(step.line);
            } catch (const std::exception& e) {
                answer = std::string("ERR ") + e.what();
            } catch (...) {
                answer = "ERR internal error";
            }
            queueAnswer(answer);
            break;
        }
        case LineEvent::kTooLong:
            counters_.too_long.fetch_add(1, std::memory_order_relaxed);
            queue(kConsoleTooLong);
            break;
        case LineEvent::kBinary:
            counters_.binary.fetch_add(1, std::memory_order_relaxed);
            queue(kConsoleBinary);
            break;
        case LineEvent::kCancelled:
            counters_.cancelled.fetch_add(1, std::memory_order_relaxed);
            break;
        case LineEvent::kEmpty:
            break;
    }
    queue(kConsolePrompt);
}

void ConsoleServer::queue(std::string_view bytes) noexcept {
    // Make room by writing first; only what still does not fit is dropped.
    if (output_.pending().size() + bytes.size() > output_.capacity()) (void)flush();
    const std::size_t dropped = output_.append(bytes);
    if (dropped) counters_.bytes_dropped.fetch_add(dropped, std::memory_order_relaxed);
}

void ConsoleServer::queueAnswer(std::string_view answer) noexcept {
    // Room for the answer and its added "\r"s, roughly: the same rule as queue().
    if (output_.pending().size() + answer.size() + 2 > output_.capacity()) (void)flush();
    const std::size_t dropped = output_.appendAnswer(answer);
    if (dropped) counters_.bytes_dropped.fetch_add(dropped, std::memory_order_relaxed);
}

bool ConsoleServer::flush() {
    while (!output_.pending().empty()) {
        const std::string_view pending = output_.pending();
        const ssize_t n = ::write(fd_, pending.data(), pending.size());
        if (n > 0) {
            output_.consume(static_cast<std::size_t>(n));
        } else if (n < 0 && errno == EINTR) {
            continue;
        } else if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
            return true;  // the client is not reading: keep what is queued
        } else {
            return false;  // EIO: the client went away
        }
    }
    return true;
}

void ConsoleServer::waitForClient() {
    // Nobody to talk to: what was queued and the half-typed line were the
    // last client's. POLLHUP stays set until a client opens the terminal,
    // so poll() cannot be the wait: sleep, or the thread would spin.
    counters_.eio_waits.fetch_add(1, std::memory_order_relaxed);
    output_.clear();
    editor_.reset();
    hung_up_ = true;
    std::this_thread::sleep_for(std::chrono::milliseconds(kHangupWaitMs));
}

}  // namespace rigidlift::firmware::console
