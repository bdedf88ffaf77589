#include "firmware/runtime/status_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace rigidlift::firmware::runtime {

std::string formatStatusFile(int vehicle, bool leader, const ServiceStatus& s,
                             std::int64_t realtime_ns) {
    return "vehicle " + std::to_string(vehicle) + "\nrole " + (leader ? "leader" : "follower") +
           "\nmode " + s.mode + "\narmed " + (s.armed ? "1" : "0") + "\nairborne " +
           (s.airborne ? "1" : "0") + "\ntime_ns " + std::to_string(realtime_ns) + "\n";
}

bool writeFileAtomically(const std::string& path, const std::string& text, std::string& error) {
    // Same directory, so rename(2) replaces the file in one step (same file system).
    const std::string tmp = path + ".tmp";
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) {
        error = tmp + ": " + std::strerror(errno);
        return false;
    }
    std::size_t done = 0;
    while (done < text.size()) {
        const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            error = tmp + ": " + std::strerror(errno);
            ::close(fd);
            ::unlink(tmp.c_str());
            return false;
        }
        done += static_cast<std::size_t>(n);
    }
    // No fsync: the file lives in /run (tmpfs) and says what is true now; a
    // power cut leaves no firmware running, which a missing file also says.
    if (::close(fd) != 0 || ::rename(tmp.c_str(), path.c_str()) != 0) {
        error = path + ": " + std::strerror(errno);
        ::unlink(tmp.c_str());
        return false;
    }
    return true;
}

}  // namespace rigidlift::firmware::runtime
