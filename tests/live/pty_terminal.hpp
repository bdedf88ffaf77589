// A terminal on a console's pseudo-terminal, set up as picocom does (raw
// mode on the slave), for the live tests of rigidlift-fw --console.
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <string>

#include "live_team.hpp"

namespace rigidlift::test {

inline constexpr const char* kPrompt = "rigidlift> ";

// A terminal on the console's pty, as picocom sets it up.
class Terminal {
  public:
    explicit Terminal(const std::string& path) {
        fd_ = ::open(path.c_str(), O_RDWR | O_NOCTTY);
        if (fd_ >= 0) {
            termios t{};
            ::tcgetattr(fd_, &t);
            ::cfmakeraw(&t);
            ::tcsetattr(fd_, TCSANOW, &t);
        }
    }
    ~Terminal() {
        if (fd_ >= 0) ::close(fd_);
    }
    bool ok() const { return fd_ >= 0; }
    void send(const std::string& bytes) {
        std::size_t done = 0;
        while (done < bytes.size()) {
            const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
            if (n > 0)
                done += static_cast<std::size_t>(n);
            else if (n < 0 && errno != EINTR && errno != EAGAIN)
                return;
            if (done < bytes.size())
                early_ += drain(0);  // keep its output moving while we flood it
        }
    }
    // Everything that arrives within `seconds`, or until `until` appears.
    std::string read(double seconds, const std::string& until = "") {
        std::string got;
        got.swap(early_);
        const long long end = test::monotonicNs() + static_cast<long long>(seconds * 1e9);
        while (test::monotonicNs() < end) {
            if (!until.empty() && got.find(until) != std::string::npos) break;
            got += drain(20);
            if (!until.empty() && got.find(until) != std::string::npos) break;
        }
        return got;
    }
    // Until the console answers an empty line with its prompt: a greeting
    // sent before this terminal opened is lost (the server drops output
    // nobody reads) and may be repeated when it notices the client.
    bool sync() {
        const long long end = test::monotonicNs() + 10'000'000'000LL;
        while (test::monotonicNs() < end) {
            send("\r");
            if (read(0.3, kPrompt).find(kPrompt) != std::string::npos) {
                read(0.3);  // a late greeting, if any
                return true;
            }
        }
        return false;
    }
    // One line typed and its answer (what comes before the next prompt).
    std::string ask(const std::string& line) {
        read(0.05);  // anything left over
        send(line + "\r");
        const std::string got = read(10.0, std::string("\r\n") + kPrompt);
        // The echo of the line, "\r\n", then the answer, then the prompt.
        const std::size_t start = got.find("\r\n");
        const std::size_t end = got.rfind(kPrompt);
        if (start == std::string::npos || end == std::string::npos || end < start + 2) return got;
        return got.substr(start + 2, end - start - 4);
    }

  private:
    std::string drain(int timeout_ms) {
        std::string got;
        pollfd p{fd_, POLLIN, 0};
        while (::poll(&p, 1, got.empty() ? timeout_ms : 0) > 0 && (p.revents & POLLIN)) {
            char buffer[4096];
            const ssize_t n = ::read(fd_, buffer, sizeof buffer);
            if (n <= 0) break;
            got.append(buffer, static_cast<std::size_t>(n));
        }
        return got;
    }
    int fd_ = -1;
    std::string early_;  // output read while sending, for the next read()
};

}  // namespace rigidlift::test
