// WindowedStatistics: binned trailing-window mean and standard deviation.
#include "monitors/WindowedStatistics.hpp"

#include <cmath>

#include "core/Error.hpp"

namespace staff::monitors {

namespace {
std::int64_t floorDiv(std::int64_t a, std::int64_t b) {
  const std::int64_t q = a / b;
  return (a % b != 0 && (a < 0) != (b < 0)) ? q - 1 : q;
}
}  // namespace

WindowedStatistics::WindowedStatistics(double windowS, int bins, const std::string& field)
    : windowS_(windowS) {
  if (!(windowS >= 1.0 && windowS <= 366.0 * 86400.0))
    throw core::ConfigError(field, "must be in [1 s, 366 days]", "use 3600 (1 h) or 86400 (24 h)");
  if (bins < 1 || bins > 3600)
    throw core::ConfigError(field + "_bins", "must be in [1, 3600]",
                            "use 60 (the window in 60 steps)");
  binNs_ = static_cast<std::int64_t>(std::llround(windowS * 1e9 / bins));
  if (binNs_ < 1) binNs_ = 1;
  bins_.assign(static_cast<std::size_t>(bins), Bin{});
}

void WindowedStatistics::reset() {
  for (Bin& b : bins_) b = Bin{};
  latest_ = INT64_MIN;
}

void WindowedStatistics::add(core::Tt2000Ns t, double value) {
  if (!std::isfinite(value)) return;
  std::int64_t index = floorDiv(t, binNs_);
  if (latest_ != INT64_MIN && index < latest_) index = latest_;
  latest_ = index;
  const std::int64_t n = static_cast<std::int64_t>(bins_.size());
  Bin& b = bins_[static_cast<std::size_t>(((index % n) + n) % n)];
  if (b.index != index) b = Bin{index, 0, 0.0, 0.0};
  ++b.n;
  const double d = value - b.mean;
  b.mean += d / static_cast<double>(b.n);
  b.m2 += d * (value - b.mean);
}

WindowSummary WindowedStatistics::summary() const {
  return summary(INT64_MIN);
}

WindowSummary WindowedStatistics::summary(core::Tt2000Ns now) const {
  WindowSummary s;
  if (latest_ == INT64_MIN) return s;
  std::int64_t last = latest_;
  if (now != INT64_MIN) last = std::max(last, floorDiv(now, binNs_));
  const std::int64_t first = last - static_cast<std::int64_t>(bins_.size()) + 1;
  double mean = 0.0, m2 = 0.0;
  std::uint64_t count = 0;
  for (const Bin& b : bins_) {
    if (b.n == 0 || b.index < first || b.index > last) continue;
    // Chan, Golub and LeVeque: merge (count, mean, m2) with (b.n, b.mean, b.m2).
    const double na = static_cast<double>(count), nb = static_cast<double>(b.n), nt = na + nb;
    const double d = b.mean - mean;
    mean += d * nb / nt;
    m2 += b.m2 + d * d * na * nb / nt;
    count += b.n;
  }
  s.count = count;
  s.mean = mean;
  s.sigma = count > 1 ? std::sqrt(m2 / static_cast<double>(count - 1)) : 0.0;
  return s;
}

}  // namespace staff::monitors
