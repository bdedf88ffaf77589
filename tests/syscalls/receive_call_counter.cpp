// The interposers of receive_call_counter.hpp. The executable's own
// definitions come first in symbol lookup, so UdpLink's ::recvmmsg lands
// here; dlsym(RTLD_NEXT) finds the next definition (libasan's interceptor in
// the sanitized build, else libc's), so the call still happens for real.
#include "syscalls/receive_call_counter.hpp"

#include <dlfcn.h>
#include <sys/socket.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>

namespace {

std::atomic<long> g_recvmmsg{0};
std::atomic<long> g_recvmsg{0};
std::atomic<long> g_recvfrom{0};

// The next definition of `name`; a missing one (no dynamic linking) aborts
// with the reason instead of calling a null pointer.
template <typename F>
F next(const char* name) noexcept {
    void* f = ::dlsym(RTLD_NEXT, name);
    if (f == nullptr) {
        std::fprintf(stderr, "receive_call_counter: no next definition of %s\n", name);
        std::abort();
    }
    return reinterpret_cast<F>(f);
}

}  // namespace

namespace rigidlift::test {

ReceiveCalls receiveCalls() noexcept {
    return ReceiveCalls{g_recvmmsg.load(), g_recvmsg.load(), g_recvfrom.load()};
}

void resetReceiveCalls() noexcept {
    g_recvmmsg = 0;
    g_recvmsg = 0;
    g_recvfrom = 0;
}

}  // namespace rigidlift::test

extern "C" {

int recvmmsg(int fd, struct mmsghdr* vector, unsigned int length, int flags,
             struct timespec* timeout) {
    using Fn = int (*)(int, struct mmsghdr*, unsigned int, int, struct timespec*);
    static const Fn real = next<Fn>("recvmmsg");
    ++g_recvmmsg;
    return real(fd, vector, length, flags, timeout);
}

ssize_t recvmsg(int fd, struct msghdr* message, int flags) {
    using Fn = ssize_t (*)(int, struct msghdr*, int);
    static const Fn real = next<Fn>("recvmsg");
    ++g_recvmsg;
    return real(fd, message, flags);
}

ssize_t recvfrom(int fd, void* buffer, size_t length, int flags, struct sockaddr* from,
                 socklen_t* from_length) {
    using Fn = ssize_t (*)(int, void*, size_t, int, struct sockaddr*, socklen_t*);
    static const Fn real = next<Fn>("recvfrom");
    ++g_recvfrom;
    return real(fd, buffer, length, flags, from, from_length);
}

ssize_t recv(int fd, void* buffer, size_t length, int flags) {
    using Fn = ssize_t (*)(int, void*, size_t, int, struct sockaddr*, socklen_t*);
    static const Fn real = next<Fn>("recvfrom");
    ++g_recvfrom;
    return real(fd, buffer, length, flags, nullptr, nullptr);
}

}  // extern "C"
