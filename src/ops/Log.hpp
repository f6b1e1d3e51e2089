// staffd's log: one line per event on stderr (journald and kubectl logs take it from there), text
// or JSON (logging.json), filtered by logging.level. Thread-safe. Repetitive warnings go through
// RateLimit so that a corrupted link cannot flood the log; the suppressed count is reported with
// the next line that gets through.
#pragma once

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <map>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "config/DaemonConfig.hpp"

namespace staff::transport {

class Logger {
 public:
  using Fields = std::vector<std::pair<std::string, std::string>>;

  explicit Logger(LogLevel minLevel = LogLevel::kInfo, bool json = false, std::FILE* out = stderr);

  bool enabled(LogLevel level) const { return level >= min_; }
  // `event` is a short snake_case name ("gap", "packet_rejected"); fields are key=value pairs.
  void log(LogLevel level, const std::string& event, const Fields& fields = {});

  // The line as it would be written (no newline); for tests.
  std::string format(LogLevel level, const std::string& event, const Fields& fields) const;

  // At most one pass per `key` per `interval`; returns true when the caller may log, with the number
  // of calls suppressed since the last pass in `suppressed`.
  bool rateLimit(const std::string& key, std::chrono::steady_clock::duration interval, std::uint64_t& suppressed);

 private:
  LogLevel min_;
  bool json_;
  std::FILE* out_;
  std::mutex mu_;
  struct Slot {
    std::chrono::steady_clock::time_point last{};
    bool used = false;
    std::uint64_t suppressed = 0;
  };
  std::map<std::string, Slot> slots_;
};

const char* logLevelName(LogLevel level);

}  // namespace staff::transport
