// Progress lines on stderr for long commands, at most one a second.
#pragma once

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>

namespace staff::cli {

class Progress {
 public:
  Progress(std::string what, bool enabled)
      : what_(std::move(what)), enabled_(enabled), start_(Clock::now()), last_(start_) {}

  // fraction: 0..1 of the input done; items: output rows (or samples) so far.
  void update(double fraction, std::uint64_t items) {
    if (!enabled_) return;
    const auto now = Clock::now();
    if (now - last_ < std::chrono::seconds(1)) return;
    last_ = now;
    const double s = std::chrono::duration<double>(now - start_).count();
    const double eta = fraction > 0.0 ? s * (1.0 - fraction) / fraction : 0.0;
    std::fprintf(stderr, "%s: %5.1f%%  %llu rows  %.0f rows/s  eta %.0f s\n", what_.c_str(),
                 100.0 * fraction, static_cast<unsigned long long>(items),
                 static_cast<double>(items) / std::max(s, 1e-9), eta);
  }
  void done(std::uint64_t items) {
    if (!enabled_) return;
    const double s = std::chrono::duration<double>(Clock::now() - start_).count();
    std::fprintf(stderr, "%s: done, %llu rows in %.1f s\n", what_.c_str(),
                 static_cast<unsigned long long>(items), s);
  }

 private:
  using Clock = std::chrono::steady_clock;
  std::string what_;
  bool enabled_;
  Clock::time_point start_, last_;  // command start, last line printed
};

}  // namespace staff::cli
