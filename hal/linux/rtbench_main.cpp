// rigidlift-rtbench [--seconds S] [--priority P] [--cpu C]: runs the board's
// 1 kHz periodic wake-up (absolute CLOCK_MONOTONIC deadlines, SCHED_FIFO when
// permitted) for S seconds and prints the lateness histogram and deadline
// misses as JSON. A benchmark, not a test: run it idle and under load.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "hal/linux/realtime.hpp"

int main(int argc, char** argv) {
    using namespace rigidlift::hal::linux_board;
    double seconds = 10.0;
    RealtimeSettings settings;
    for (int k = 1; k + 1 < argc; k += 2) {
        const std::string flag = argv[k];
        char* end = nullptr;
        const double v = std::strtod(argv[k + 1], &end);
        if (*end != '\0') {
            std::fprintf(stderr, "rigidlift-rtbench: %s: \"%s\" is not a number\n", flag.c_str(),
                         argv[k + 1]);
            return 2;
        }
        if (flag == "--seconds" && v > 0) {
            seconds = v;
        } else if (flag == "--priority" && v >= 1 && v <= 99) {
            settings.priority = static_cast<int>(v);
        } else if (flag == "--cpu" && v >= -1) {
            settings.cpu = static_cast<int>(v);
        } else {
            std::fprintf(
                stderr,
                "rigidlift-rtbench: bad option %s %s (--seconds S>0, --priority 1..99, --cpu C)\n",
                flag.c_str(), argv[k + 1]);
            return 2;
        }
    }
    const std::string warnings = prepareRealtimeThread(settings);
    if (!warnings.empty())
        std::fprintf(stderr, "rigidlift-rtbench: warning: %s\n", warnings.c_str());
    PeriodicTimer timer(1'000'000);
    const long ticks = static_cast<long>(seconds * 1000.0);
    timer.start();
    for (long k = 0; k < ticks; ++k) timer.wait();
    const LatenessHistogram& h = timer.lateness();
    auto us = [](rigidlift::hal::Nanoseconds ns) { return static_cast<double>(ns) / 1e3; };
    std::printf(
        "{\"ticks\": %llu, \"deadline_misses\": %llu, \"realtime\": %s, \"lateness_us\": {\"min\": "
        "%.1f, "
        "\"p50_le\": %.0f, \"p99_le\": %.0f, \"p999_le\": %.0f, \"max\": %.1f}}\n",
        static_cast<unsigned long long>(h.count()),
        static_cast<unsigned long long>(timer.deadlineMisses()),
        warnings.empty() ? "true" : "false", us(h.min()), us(h.quantileUpperBound(0.5)),
        us(h.quantileUpperBound(0.99)), us(h.quantileUpperBound(0.999)), us(h.max()));
    return 0;
}
