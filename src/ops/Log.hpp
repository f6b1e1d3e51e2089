// staffd's log: one line per event on stderr (journald and kubectl logs take it from there), text
// or JSON (logging.json), filtered by logging.level. Thread-safe. Repetitive warnings go through
// RateLimit so that a corrupted link cannot flood the log; the suppressed count is reported with
// the next line that gets through.
#pragma once

#include <chrono>
#include <concepts>
#include <cstdint>
#include <cstdio>
#include <map>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "config/DaemonConfig.hpp"

namespace staff::transport {

// A field's value: text, or a number (written unquoted in JSON, so that a log collector gets a
// number, not a string). Built implicitly from strings and from integers and floating-point values.
struct LogValue {
  std::string text;
  bool number = false;
  LogValue(std::string s) : text(std::move(s)) {}  // NOLINT: implicit by design
  LogValue(const char* s) : text(s) {}             // NOLINT
  template <class T>
  requires(std::integral<T> && !std::same_as<T, bool> && !std::same_as<T, char>) LogValue(T v)
      : text(std::to_string(v)), number(true) {}  // NOLINT
  LogValue(double v);                             // NOLINT: finite: a number, else text
};

class Logger {
 public:
  using Fields = std::vector<std::pair<std::string, LogValue>>;

  explicit Logger(LogLevel minLevel = LogLevel::kInfo, bool json = false, std::FILE* out = stderr);

  bool enabled(LogLevel level) const { return level >= min_; }
  // `event` is a short snake_case name ("gap", "packet_rejected"); fields are key=value pairs.
  void log(LogLevel level, const std::string& event, const Fields& fields = {});

  // The line as it would be written (no newline); for tests.
  std::string format(LogLevel level, const std::string& event, const Fields& fields) const;

  // At most one pass per `key` per `interval`; returns true when the caller may log, with the
  // number of calls suppressed since the last pass in `suppressed`.
  bool rateLimit(const std::string& key, std::chrono::steady_clock::duration interval,
                 std::uint64_t& suppressed);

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
