// RandomStream: reproducible random numbers (SplitMix64), the same on every platform and library,
// with independent streams per purpose and counter-based draws for values indexed by sample.
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>
#include <string_view>

namespace staff::simulation {

// One stream of 64-bit values: state advanced by the golden-ratio increment and mixed (SplitMix64,
// Steele et al. 2014). std::normal_distribution is left alone because its output differs between
// standard libraries; a scenario and seed give the same stream everywhere. Stores 8 octets; copy
// freely; not thread-safe (one per use).
class RandomStream {
 public:
  // A stream for one purpose: the seed mixed with a name, so that changing what one purpose draws
  // never changes what another one draws.
  RandomStream(std::uint64_t seed, std::string_view purpose) : state_(mix(seed ^ hash(purpose))) {}

  std::uint64_t nextU64() {
    state_ += kGolden;
    return mix(state_);
  }
  // Uniform in [0, 1), 53 bits.
  double uniform() { return static_cast<double>(nextU64() >> 11) * 0x1.0p-53; }
  bool bernoulli(double p) { return uniform() < p; }
  // Standard normal (Box-Muller, one of the pair).
  double normal() { return normalFrom(nextU64(), nextU64()); }

  // Counter-based standard normal for (key, index): the same value whoever asks and in whatever
  // order (used for per-sample noise that overlapping blocks must agree on).
  static double normalAt(std::uint64_t key, std::uint64_t index) {
    const std::uint64_t a = mix(key ^ mix(2 * index + 1));
    const std::uint64_t b = mix(a ^ kGolden);
    return normalFrom(a, b);
  }
  static std::uint64_t hash(std::string_view s) {
    std::uint64_t h = 1469598103934665603ull;  // FNV-1a
    for (char c : s) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ull;
    return h;
  }
  static std::uint64_t mix(std::uint64_t z) {
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }

 private:
  static double normalFrom(std::uint64_t a, std::uint64_t b) {
    const double u1 = (static_cast<double>(a >> 11) + 0.5) * 0x1.0p-53;  // (0, 1)
    const double u2 = static_cast<double>(b >> 11) * 0x1.0p-53;
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }
  static constexpr std::uint64_t kGolden = 0x9E3779B97F4A7C15ull;
  std::uint64_t state_;  // SplitMix64 state
};

}  // namespace staff::simulation
