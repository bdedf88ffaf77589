// systemd's service notifications (sd_notify(3)) for rigidlift.service
// (Type=notify, WatchdogSec): READY=1, WATCHDOG=1, STATUS=, STOPPING=1. The
// runtime's log thread is the only caller; the real-time thread never makes
// these system calls. libsystemd is linked into the board runtime alone,
// never into control/ or the flight core.
//
// Without NOTIFY_SOCKET in the environment (run by hand, in the SIL, in the
// tests) sd_notify sends nothing and every call here is a no-op.
#pragma once

#include <string>

#include "hal/clock.hpp"

namespace rigidlift::firmware::runtime {

class ServiceNotifier {
  public:
    // Reads WATCHDOG_USEC (and WATCHDOG_PID) through sd_watchdog_enabled(3);
    // the environment is left as it is.
    static ServiceNotifier fromEnvironment();

    // 0 when systemd asked for no watchdog.
    hal::Nanoseconds watchdogTimeout() const noexcept { return watchdog_timeout_; }
    bool watchdogEnabled() const noexcept { return watchdog_timeout_ > 0; }

    void ready(const std::string& status) const;
    void watchdog() const;
    void status(const std::string& status) const;
    void stopping() const;

  private:
    hal::Nanoseconds watchdog_timeout_ = 0;
};

}  // namespace rigidlift::firmware::runtime
