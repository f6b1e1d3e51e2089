#include "ops/SystemdNotify.hpp"

#include <systemd/sd-daemon.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>

namespace staff::transport {

SystemdNotifier::SystemdNotifier() {
  const char* socket = std::getenv("NOTIFY_SOCKET");
  enabled_ = socket != nullptr && *socket != '\0';
  std::uint64_t usec = 0;
  // > 0 when WATCHDOG_USEC is set and WATCHDOG_PID is unset or this process
  // (sd_watchdog_enabled(3)).
  if (enabled_ && sd_watchdog_enabled(0, &usec) > 0 && usec > 0)
    watchdogInterval_ = std::chrono::microseconds(usec / 2);
}

bool SystemdNotifier::ready(const std::string& status) {
  return send("READY=1", status);
}
bool SystemdNotifier::stopping(const std::string& status) {
  return send("STOPPING=1", status);
}
bool SystemdNotifier::status(const std::string& status) {
  return send("", status);
}
bool SystemdNotifier::watchdog() {
  return send("WATCHDOG=1", "");
}

std::string SystemdNotifier::error() const {
  std::lock_guard lock(mu_);
  return error_;
}

bool SystemdNotifier::send(std::string state, const std::string& status) {
  if (!enabled_) return true;
  if (!status.empty()) {
    if (!state.empty()) state += '\n';
    // One line: a newline would start another assignment.
    std::string line = status;
    for (char& c : line)
      if (c == '\n') c = ' ';
    state += "STATUS=" + line;
  }
  const int r = sd_notify(0, state.c_str());
  if (r > 0) return true;
  std::lock_guard lock(mu_);
  error_ = r == 0 ? "NOTIFY_SOCKET is not set" : std::string("sd_notify: ") + std::strerror(-r);
  return false;
}

}  // namespace staff::transport
