#include "hal/linux/realtime.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace rigidlift::hal::linux_board {
namespace {

Nanoseconds monotonicNow() noexcept {
    timespec ts{};
    ::clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<Nanoseconds>(ts.tv_sec) * kNanosecondsPerSecond + ts.tv_nsec;
}

// Touches every page of a stack array so later calls never page-fault on it.
__attribute__((noinline)) void prefaultStack(std::size_t bytes) {
    constexpr std::size_t kChunk = 16 * 1024;
    [[maybe_unused]] volatile unsigned char chunk[kChunk];
    for (std::size_t k = 0; k < kChunk; k += 4096) chunk[k] = 0;
    if (bytes > kChunk) prefaultStack(bytes - kChunk);
}

}  // namespace

void LatenessHistogram::add(Nanoseconds lateness) noexcept {
    if (lateness < 0) lateness = 0;
    const Nanoseconds us = lateness / 1000;
    int bucket = 0;
    while (bucket < kBuckets - 1 && us >= (Nanoseconds{1} << bucket)) ++bucket;
    ++buckets_[bucket];
    min_ = count_ == 0 ? lateness : std::min(min_, lateness);
    max_ = std::max(max_, lateness);
    ++count_;
}

Nanoseconds LatenessHistogram::quantileUpperBound(double p) const noexcept {
    if (count_ == 0) return 0;
    const double target = std::clamp(p, 0.0, 1.0) * static_cast<double>(count_);
    std::uint64_t seen = 0;
    for (int k = 0; k < kBuckets; ++k) {
        seen += buckets_[k];
        if (static_cast<double>(seen) >= target && seen > 0) {
            return k == kBuckets - 1 ? max_ : std::min(max_, (Nanoseconds{1} << k) * 1000);
        }
    }
    return max_;
}

std::string prepareRealtimeThread(const RealtimeSettings& settings, std::size_t stack_bytes) {
    std::string warnings;
    if (settings.lock_memory && ::mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
        warnings += "mlockall: " + std::string(std::strerror(errno)) +
                    " (memory may page: no real-time guarantee); ";
    }
    prefaultStack(stack_bytes);
    sched_param param{};
    param.sched_priority = settings.priority;
    if (const int e = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &param); e != 0) {
        warnings +=
            "SCHED_FIFO priority " + std::to_string(settings.priority) + ": " + std::strerror(e) +
            " (running at normal priority; fine on a development machine, not on the board); ";
    }
    if (settings.cpu >= 0) {
        cpu_set_t set;
        CPU_ZERO(&set);
        CPU_SET(settings.cpu, &set);
        if (const int e = ::pthread_setaffinity_np(::pthread_self(), sizeof set, &set); e != 0) {
            warnings +=
                "pin to CPU " + std::to_string(settings.cpu) + ": " + std::strerror(e) + "; ";
        }
    }
    return warnings;
}

PeriodicTimer::PeriodicTimer(Nanoseconds period) noexcept : period_(period) {}

void PeriodicTimer::start() noexcept {
    next_ = monotonicNow() + period_;
}

Nanoseconds PeriodicTimer::wait() noexcept {
    timespec deadline{};
    deadline.tv_sec = static_cast<time_t>(next_ / kNanosecondsPerSecond);
    deadline.tv_nsec = static_cast<long>(next_ % kNanosecondsPerSecond);
    while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &deadline, nullptr) == EINTR) {
    }
    const Nanoseconds now = monotonicNow();
    const Nanoseconds late = now - next_;
    lateness_.add(late);
    if (late >= period_) {
        ++misses_;
        // Skip the deadlines already past instead of running them back to back.
        next_ += (late / period_) * period_;
    }
    next_ += period_;
    return late;
}

}  // namespace rigidlift::hal::linux_board
