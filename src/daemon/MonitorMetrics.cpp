// The science monitors' Prometheus series.
#include "daemon/MonitorMetrics.hpp"

#include <prometheus/counter.h>
#include <prometheus/family.h>
#include <prometheus/gauge.h>
#include <prometheus/registry.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace staff::transport {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The mean when there is one, else NaN (a window with nothing selected says "not known").
double meanOr(const monitors::WindowSummary& s) {
  return s.count > 0 ? s.mean : kNaN;
}
double sigmaOr(const monitors::WindowSummary& s) {
  return s.count > 1 ? s.sigma : kNaN;
}

}  // namespace

std::string windowLabel(double seconds) {
  char buf[32];
  const auto whole = [&](double unit) {
    return std::abs(seconds / unit - std::round(seconds / unit)) < 1e-9 && seconds >= unit;
  };
  if (whole(3600.0))
    std::snprintf(buf, sizeof buf, "%.0fh", seconds / 3600.0);
  else if (whole(60.0))
    std::snprintf(buf, sizeof buf, "%.0fm", seconds / 60.0);
  else
    std::snprintf(buf, sizeof buf, "%gs", seconds);
  return buf;
}

std::string bandLabel(double lowHz, double highHz) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%g-%g", lowHz, highHz);
  return buf;
}

// Long: one registration per metric family and its series per configured spacecraft, made from
// start (NaN until known); a list, not logic (docs/science-monitors.md, metrics).
MonitorMetrics::MonitorMetrics(Metrics& metrics, const std::vector<int>& spacecraft,
                               const monitors::MonitorStageConfig& config) {
  prometheus::Registry& reg = metrics.registry();
  auto& ratio = prometheus::BuildGauge()
                    .Name("staff_xcal_bperp_ratio")
                    .Help(
                        "STAFF / FGM spin-plane DC field magnitude B_perp, mean over the window of "
                        "the selected estimates (paper 9.3.2)")
                    .Register(reg);
  auto& ratioSigma = prometheus::BuildGauge()
                         .Name("staff_xcal_bperp_ratio_sigma")
                         .Help("Sample standard deviation of the B_perp ratio over the window")
                         .Register(reg);
  auto& phase = prometheus::BuildGauge()
                    .Name("staff_xcal_phase_deviation_degrees")
                    .Help("STAFF - FGM spin-plane DC field phase, mean over the window (degrees)")
                    .Register(reg);
  auto& phaseSigma = prometheus::BuildGauge()
                         .Name("staff_xcal_phase_deviation_sigma_degrees")
                         .Help("Sample standard deviation of the phase difference over the window")
                         .Register(reg);
  auto& count = prometheus::BuildGauge()
                    .Name("staff_xcal_selected_estimates")
                    .Help("Selected DC estimates in the window (what the mean is over)")
                    .Register(reg);
  auto& verdicts = prometheus::BuildCounter()
                       .Name("staff_xcal_dc_estimates_total")
                       .Help("STAFF DC estimates compared with FGM, by selection verdict")
                       .Register(reg);
  auto& bandRatio = prometheus::BuildGauge()
                        .Name("staff_xcal_band_amplitude_ratio")
                        .Help(
                            "STAFF / FGM waveform amplitude ratio in a band, mean over the window "
                            "(paper 9.3.3-9.3.4)")
                        .Register(reg);
  auto& bandPhase =
      prometheus::BuildGauge()
          .Name("staff_xcal_band_phase_degrees")
          .Help("STAFF - FGM waveform phase in a band, mean over the window (degrees)")
          .Register(reg);
  auto& cells = prometheus::BuildCounter()
                    .Name("staff_waves_cells_total")
                    .Help("Time-frequency cells analysed by SVD polarisation (waves topic)")
                    .Register(reg);
  auto& bins = prometheus::BuildCounter()
                   .Name("staff_waves_bins_analysed_total")
                   .Help("Frequency bins above the PSD threshold analysed by SVD")
                   .Register(reg);
  auto& noB0 = prometheus::BuildCounter()
                   .Name("staff_waves_cells_without_b0_total")
                   .Help("Cells analysed without an FGM field (sense, theta_kB, phi undetermined)")
                   .Register(reg);
  auto& excess =
      prometheus::BuildGauge()
          .Name("staff_noise_excess_ratio")
          .Help(
              "Noise floor: median PSD / sensitivity curve in a band, the largest of the "
              "three SR2 components, last interval judged (paper Sect. 4)")
          .Register(reg);
  auto& intervals = prometheus::BuildCounter()
                        .Name("staff_noise_intervals_total")
                        .Help("Noise intervals judged")
                        .Register(reg);
  auto& flagged = prometheus::BuildCounter()
                      .Name("staff_noise_flagged_intervals_total")
                      .Help("Noise intervals with a band in excess or increased, or a line")
                      .Register(reg);
  auto& lines = prometheus::BuildCounter()
                    .Name("staff_noise_lines_detected_total")
                    .Help("Narrow spectral lines detected by the noise monitor")
                    .Register(reg);
  for (const int sc : spacecraft) {
    const std::string s = std::to_string(sc);
    Series& x = series_[sc];
    for (const double w : config.xcal.windowsS) {
      const prometheus::Labels l{{"sc", s}, {"window", windowLabel(w)}};
      x.windows.push_back(
          {&ratio.Add(l), &ratioSigma.Add(l), &phase.Add(l), &phaseSigma.Add(l), &count.Add(l)});
    }
    for (const auto& b : config.xcal.waveform.bands) {
      x.bands.emplace_back();
      for (const double w : config.xcal.windowsS) {
        const prometheus::Labels l{
            {"sc", s}, {"band", bandLabel(b.lowHz, b.highHz)}, {"window", windowLabel(w)}};
        x.bands.back().push_back({&bandRatio.Add(l), &bandPhase.Add(l)});
      }
    }
    for (std::size_t v = 0; v < monitors::kDcVerdictCount; ++v)
      x.verdicts[v] = &verdicts.Add(
          {{"sc", s}, {"verdict", monitors::dcVerdictName(static_cast<monitors::DcVerdict>(v))}});
    x.cells = &cells.Add({{"sc", s}});
    x.binsAnalysed = &bins.Add({{"sc", s}});
    x.cellsWithoutB0 = &noB0.Add({{"sc", s}});
    x.noiseIntervals = &intervals.Add({{"sc", s}});
    x.noiseFlagged = &flagged.Add({{"sc", s}});
    x.noiseLines = &lines.Add({{"sc", s}});
    for (const auto* n : {&config.noiseNbr, &config.noiseHbr}) {
      const std::string rate(core::bitRateName(n->rate));
      const auto bands = n->bands.empty() ? monitors::defaultNoiseBands(n->rate) : n->bands;
      for (const auto& b : bands) {
        const std::string label = bandLabel(b.lowHz, b.highHz);
        x.noiseExcess[rate + "/" + label] =
            &excess.Add({{"sc", s}, {"rate", rate}, {"band", label}});
      }
    }
    for (auto& w : x.windows)
      for (auto* g : {w.ratio, w.ratioSigma, w.phase, w.phaseSigma}) g->Set(kNaN);
    for (auto& bw : x.bands)
      for (auto& b : bw) {
        b.ratio->Set(kNaN);
        b.phase->Set(kNaN);
      }
    for (auto& [k, g] : x.noiseExcess) g->Set(kNaN);
  }
}

void MonitorMetrics::update(int sc, const monitors::MonitorStage& stage,
                            const monitors::MonitorStageOutput& result) {
  const auto it = series_.find(sc);
  if (it == series_.end() || result.empty()) return;
  Series& x = it->second;
  const monitors::CrossCalibration& xcal = stage.xcal();
  if (!result.dc.empty()) {
    for (const auto& d : result.dc) x.verdicts[static_cast<std::size_t>(d.verdict)]->Increment();
    for (std::size_t w = 0; w < x.windows.size() && w < xcal.windows(); ++w) {
      const monitors::XcalStatistics s = xcal.dcStatistics(w);
      x.windows[w].ratio->Set(meanOr(s.ratio));
      x.windows[w].ratioSigma->Set(sigmaOr(s.ratio));
      x.windows[w].phase->Set(meanOr(s.phaseDeg));
      x.windows[w].phaseSigma->Set(sigmaOr(s.phaseDeg));
      x.windows[w].count->Set(static_cast<double>(s.ratio.count));
    }
  }
  if (!result.bands.empty())
    for (std::size_t b = 0; b < x.bands.size(); ++b)
      for (std::size_t w = 0; w < x.bands[b].size() && w < xcal.windows(); ++w) {
        const monitors::XcalStatistics s = xcal.bandStatistics(b, w);
        x.bands[b][w].ratio->Set(meanOr(s.ratio));
        x.bands[b][w].phase->Set(meanOr(s.phaseDeg));
      }
  for (const auto& c : result.cells) {
    x.cells->Increment();
    if (!c.haveB0) x.cellsWithoutB0->Increment();
    double analysed = 0.0;
    for (const auto& p : c.bins) analysed += p.analysed ? 1.0 : 0.0;
    x.binsAnalysed->Increment(analysed);
  }
  for (const auto& n : result.noise) {
    x.noiseIntervals->Increment();
    if (n.anyFlag()) x.noiseFlagged->Increment();
    x.noiseLines->Increment(
        static_cast<double>(n.lines.size() + static_cast<std::size_t>(n.linesDropped)));
    const std::string rate(core::bitRateName(n.rate));
    for (const auto& b : n.bands) {
      if (b.band < 0 || static_cast<std::size_t>(b.band) >= n.bandLimits.size()) continue;
      const auto& lim = n.bandLimits[static_cast<std::size_t>(b.band)];
      const auto g = x.noiseExcess.find(rate + "/" + bandLabel(lim.lowHz, lim.highHz));
      if (g == x.noiseExcess.end()) continue;
      double worst = kNaN;
      for (const double r : b.ratio)
        if (std::isfinite(r)) worst = std::isfinite(worst) ? std::max(worst, r) : r;
      g->second->Set(worst);
    }
  }
}

}  // namespace staff::transport
