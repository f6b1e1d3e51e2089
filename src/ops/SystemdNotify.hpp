// systemd's service notification protocol (sd_notify(3), libsystemd) for staffd under a
// Type=notify unit: READY=1 once ready, STOPPING=1 when the stop begins, WATCHDOG=1 at half the
// unit's WatchdogSec=, and STATUS= lines for `systemctl status`. Started without NOTIFY_SOCKET
// (not by systemd, or a Type=simple unit), every call does nothing.
#pragma once

#include <chrono>
#include <mutex>
#include <string>

namespace staff::transport {

class SystemdNotifier {
 public:
  // Reads NOTIFY_SOCKET, and WATCHDOG_USEC / WATCHDOG_PID (sd_watchdog_enabled) for this process.
  SystemdNotifier();

  bool enabled() const { return enabled_; }
  // How often WATCHDOG=1 must be sent: half the watchdog period systemd set; zero without one.
  std::chrono::microseconds watchdogInterval() const { return watchdogInterval_; }

  // Each sends one notification (STATUS= added when `status` is not empty); true when it was
  // delivered, or when there is nothing to deliver to (no NOTIFY_SOCKET). `error()` says why not.
  // Thread-safe.
  bool ready(const std::string& status);
  bool stopping(const std::string& status);
  bool status(const std::string& status);
  bool watchdog();
  std::string error() const;

 private:
  bool send(std::string state, const std::string& status);

  bool enabled_ = false;
  std::chrono::microseconds watchdogInterval_{0};
  mutable std::mutex mu_;  // guards error_
  std::string error_;      // the last failed notification's reason
};

}  // namespace staff::transport
