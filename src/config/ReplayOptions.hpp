// Options of a paced file replay (`staff replay`, `staffd --replay`) and their command-line
// parsing.
#pragma once

#include <chrono>
#include <cstdint>
#include <limits>
#include <optional>
#include <string_view>

#include "core/Time.hpp"

namespace staff::transport {

enum class LoopMode : std::uint8_t { kOnce, kLoop };

inline constexpr double kMaxSpeed = std::numeric_limits<double>::infinity();

struct ReplayOptions {
  double speed = 1.0;                   // X times real time; kMaxSpeed = as fast as possible
  std::optional<core::Tt2000Ns> start;  // replay packets whose time is >= start
  std::optional<core::Tt2000Ns> stop;   // ... and < stop
  LoopMode loop = LoopMode::kOnce;      // kLoop: start again at the end of the file
  double maxGapS = 0.0;                 // stream-time jumps longer than this are shortened to
                                        // it (a recording with hours of silence); 0 = keep
  std::chrono::milliseconds progressInterval{
      1000};  // progress callback at most this often; 0 = every packet

  void validate() const;  // throws core::ConfigError
};

// "max" or a positive number (e.g. "1", "10", "0.5"). Throws core::ConfigError for "--speed".
double parseReplaySpeed(std::string_view text);
// A TT2000 nanosecond count (an integer, e.g. "810000000000000000") or UTC text
// ("2025-10-01T12:00:00Z", fraction optional). Throws core::ConfigError naming `field`.
core::Tt2000Ns parseTimeBound(std::string_view text, std::string_view field);

}  // namespace staff::transport
