#include "firmware/runtime/service_notify.hpp"

#include <systemd/sd-daemon.h>

namespace rigidlift::firmware::runtime {

ServiceNotifier ServiceNotifier::fromEnvironment() {
    ServiceNotifier n;
    std::uint64_t usec = 0;
    // > 0: the watchdog is on for this process (WATCHDOG_PID, when set, is ours).
    if (::sd_watchdog_enabled(0, &usec) > 0)
        n.watchdog_timeout_ = static_cast<hal::Nanoseconds>(usec) * 1000;
    return n;
}

// sd_notify's result is not acted on: a service manager that cannot be told
// is not a reason to stop flying (without WatchdogSec nothing else depends on it).
void ServiceNotifier::ready(const std::string& status) const {
    (void)::sd_notify(0, ("READY=1\nSTATUS=" + status).c_str());
}

void ServiceNotifier::watchdog() const {
    (void)::sd_notify(0, "WATCHDOG=1");
}

void ServiceNotifier::status(const std::string& status) const {
    (void)::sd_notify(0, ("STATUS=" + status).c_str());
}

void ServiceNotifier::stopping() const {
    (void)::sd_notify(0, "STOPPING=1");
}

}  // namespace rigidlift::firmware::runtime
