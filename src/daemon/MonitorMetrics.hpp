// The science monitors' Prometheus series (docs/science-monitors.md, "Metrics"), in the daemon's
// registry beside ops::Metrics: the cross-calibration's running statistics per window, its verdict
// counts, the waveform bands, the polarisation and noise-floor counts and the noise excess ratio
// per band. Every series of a configured spacecraft exists from the start, NaN (counters 0) until
// known, like the other per-spacecraft gauges, so that an alert sees a monitor that never produced.
#pragma once

#include <array>
#include <map>
#include <string>
#include <vector>

#include "monitors/MonitorStage.hpp"
#include "ops/Metrics.hpp"

namespace prometheus {
class Counter;
class Gauge;
}  // namespace prometheus

namespace staff::transport {

// "1h", "24h", "90m", "45s": the window label of a window length.
std::string windowLabel(double seconds);
// "0.5-1.5": the band label of a frequency band in Hz.
std::string bandLabel(double lowHz, double highHz);

// Stores the series pointers per configured spacecraft (built at construction; read-only after).
// Thread-safety: update() for different spacecraft may run concurrently (each on its worker
// thread); the series are prometheus-cpp atomics, the map is not modified after construction.
class MonitorMetrics {
 public:
  // `config`: the monitors' settings (windows, bands) the series are made for.
  MonitorMetrics(Metrics& metrics, const std::vector<int>& spacecraft,
                 const monitors::MonitorStageConfig& config);

  // After a MonitorStage::process/flush of spacecraft `sc` that gave `result`.
  void update(int sc, const monitors::MonitorStage& stage,
              const monitors::MonitorStageOutput& result);

 private:
  struct WindowSeries {
    prometheus::Gauge *ratio, *ratioSigma, *phase, *phaseSigma, *count;
  };
  struct BandSeries {
    prometheus::Gauge *ratio, *phase;
  };
  struct Series {
    std::vector<WindowSeries> windows;           // per xcal window
    std::vector<std::vector<BandSeries>> bands;  // per xcal band x window
    std::array<prometheus::Counter*, monitors::kDcVerdictCount> verdicts{};
    prometheus::Counter *cells, *binsAnalysed, *cellsWithoutB0;
    prometheus::Counter *noiseIntervals, *noiseFlagged, *noiseLines;
    std::map<std::string, prometheus::Gauge*> noiseExcess;  // "rate/band label"
  };
  std::map<int, Series> series_;
};

}  // namespace staff::transport
