// The trap must catch what it is there to catch: an allocation on a thread
// named "rl-rt" is counted, one on any other thread is not, and one before
// the thread took the name (its initialisation) is not.
#include <pthread.h>

#include <cstdio>
#include <memory>
#include <thread>

extern "C" unsigned long rigidlift_rt_allocations();
// Each allocation's pointer escapes here, so no optimiser may elide it (a
// new/delete pair whose pointer never escapes may be removed since C++14).
void* volatile g_escape = nullptr;
extern "C" void rigidlift_rt_allocations_reset();

int main() {
    int failures = 0;
    auto expect = [&](unsigned long want, const char* what) {
        const unsigned long got = rigidlift_rt_allocations();
        if (got != want) {
            std::fprintf(stderr, "FAIL: %s: counted %lu, expected %lu\n", what, got, want);
            ++failures;
        }
    };
    std::thread other([] {
        auto p = std::make_unique<int>(1);
        g_escape = p.get();
    });
    other.join();
    expect(0, "an allocation on an unnamed thread");
    std::thread realtime([] {
        auto before = std::make_unique<int>(2);  // initialisation: allowed
        g_escape = before.get();
        ::pthread_setname_np(::pthread_self(), "rl-rt");
        auto planted = std::make_unique<double>(3.0);  // in the loop: must be caught
        g_escape = planted.get();
    });
    realtime.join();
    expect(1, "one planted allocation after the thread was named rl-rt");
    rigidlift_rt_allocations_reset();
    std::puts(failures == 0 ? "rt-alloc-trap self-test: ok" : "rt-alloc-trap self-test: FAILED");
    return failures == 0 ? 0 : 1;
}
