// WindowedStatistics: mean, standard deviation and count of a quantity over a trailing time window
// (the cross-calibration's 1 h and 24 h statistics), in constant memory.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/Time.hpp"

namespace staff::monitors {

struct WindowSummary {
  double mean = 0.0;
  double sigma = 0.0;       // sample standard deviation (n - 1); 0 for n < 2
  std::uint64_t count = 0;  // values in the window
};

// The window [t - W, t] ending at the latest value is held as `bins` bins of W / bins aligned to
// multiples of W / bins in TT2000; a summary combines the last `bins` bins (the current, partial
// one included), so it spans between W - W/bins and W. Each bin keeps (n, mean, M2) (Welford) and
// bins are combined with Chan et al.'s pairwise formula, so no sum of squares loses precision over
// days. Values must come in time order (an older value than the latest goes into the latest bin).
// Stores `bins` bins (memory constant). Not thread-safe.
class WindowedStatistics {
 public:
  // windowS > 0; bins in [1, 3600]. Throws core::ConfigError naming `field`.
  WindowedStatistics(double windowS, int bins, const std::string& field = "window");

  void add(core::Tt2000Ns t, double value);
  // Over the window ending at the latest value (or at `now`, if later: older bins fall out).
  WindowSummary summary() const;
  WindowSummary summary(core::Tt2000Ns now) const;
  void reset();
  double windowS() const { return windowS_; }

 private:
  struct Bin {
    std::int64_t index = INT64_MIN;  // floor(t / binWidth); INT64_MIN = empty
    std::uint64_t n = 0;
    double mean = 0.0;
    double m2 = 0.0;  // sum of squared deviations from mean
  };
  double windowS_ = 0.0;
  std::int64_t binNs_ = 0;           // W / bins in ns
  std::vector<Bin> bins_;            // ring by index modulo size
  std::int64_t latest_ = INT64_MIN;  // bin index of the latest value
};

}  // namespace staff::monitors
