// Replay options and their parsing.
#include "config/ReplayOptions.hpp"

#include <charconv>
#include <cmath>
#include <string>

#include "core/Error.hpp"

namespace staff::transport {

void ReplayOptions::validate() const {
  if (!(speed > 0.0))
    throw core::ConfigError("--speed", "must be positive",
                            "give a factor such as 1, 10, 0.5, or max");
  if (start && stop && *stop <= *start)
    throw core::ConfigError("--stop", "is not after --start", "give a --stop later than --start");
  if (!(maxGapS >= 0.0) || !std::isfinite(maxGapS))
    throw core::ConfigError("--max-gap", "must be a non-negative number of seconds",
                            "use 0 to keep gaps");
  if (progressInterval.count() < 0)
    throw core::ConfigError("progress interval", "must be >= 0", "use 0 for every packet");
}

double parseReplaySpeed(std::string_view text) {
  if (text == "max") return kMaxSpeed;
  const std::string s(text);
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || *end != '\0' || !(v > 0.0) || !std::isfinite(v))
    throw core::ConfigError("--speed", "'" + s + "' is not a positive number or max",
                            "give a factor such as 1, 10, 0.5, or max");
  return v;
}

core::Tt2000Ns parseTimeBound(std::string_view text, std::string_view field) {
  core::Tt2000Ns ns = 0;
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (!text.empty()) {
    const auto [ptr, ec] = std::from_chars(first, last, ns);
    if (ec == std::errc() && ptr == last) return ns;
  }
  if (auto t = core::parseUtcIso(text)) return *t;
  throw core::ConfigError(std::string(field), "'" + std::string(text) + "' is not a time",
                          "give TT2000 nanoseconds (an integer) or UTC as 2025-10-01T12:00:00Z");
}

}  // namespace staff::transport
