// MonitorsConfig: the mapping from staffd.monitors and its checks.
#include "config/MonitorsConfig.hpp"

#include <algorithm>
#include <filesystem>

#include "core/Error.hpp"
#include "staff/v1/config.pb.h"

namespace staff::transport {

monitors::SensitivityCurve MonitorsConfig::curve() const {
  if (sensitivityFile.empty())
    return monitors::SensitivityCurve(monitors::deriveSensitivityTable(),
                                      "the built-in sensitivity model");
  try {
    return monitors::SensitivityCurve::load(sensitivityFile);
  } catch (const core::ConfigError& e) {
    throw core::ConfigError("monitors.noise.sensitivity_file",
                            "'" + sensitivityFile + "': " + e.problem(), e.fix());
  }
}

MonitorsConfig MonitorsConfig::fromProto(const v1::MonitorsConfig& p, const std::string& baseDir,
                                         double dcCadenceS,
                                         const pipeline::SpectraConfig& spectra) {
  MonitorsConfig c;
  monitors::MonitorStageConfig& s = c.stage;
  const auto& x = p.xcal();
  if (x.has_enabled()) s.xcalEnabled = x.enabled();
  s.xcal.cadenceS = dcCadenceS;
  if (x.windows_s_size() > 0) s.xcal.windowsS.assign(x.windows_s().begin(), x.windows_s().end());
  if (x.has_min_b_perp_nt()) s.xcal.minBPerpNt = x.min_b_perp_nt();
  if (x.has_max_spin_period_change()) s.xcal.maxSpinPeriodChange = x.max_spin_period_change();
  if (x.has_min_fgm_coverage()) s.xcal.minFgmCoverage = x.min_fgm_coverage();
  s.xcal.validate("monitors.xcal");

  const auto& w = p.waves();
  if (w.has_enabled()) s.wavesEnabled = w.enabled();
  if (w.has_nfft()) s.spectral.nfft = w.nfft();
  if (w.has_averages()) {
    s.spectral.averages = w.averages();
    // At least 3/4 of the segments valid, as the default 6 of 8.
    s.spectral.minAverages = std::max(1, (3 * w.averages() + 3) / 4);
  }
  if (w.has_min_psd_nt2_per_hz()) s.polarisation.minPsdNt2PerHz = w.min_psd_nt2_per_hz();
  s.spectral.validate("monitors.waves");
  s.polarisation.validate("monitors.waves");

  const auto& n = p.noise();
  if (n.has_enabled()) s.noiseEnabled = n.enabled();
  s.noiseSpectra = spectra;
  s.noiseSpectra.tiling = pipeline::SpectraTiling::kFromSegmentStart;
  for (auto* nc : {&s.noiseNbr, &s.noiseHbr}) {
    if (n.has_interval_s()) nc->intervalS = n.interval_s();
    if (n.has_excess_threshold()) nc->excessThreshold = n.excess_threshold();
    if (n.has_increase_threshold()) nc->increaseThreshold = n.increase_threshold();
    if (n.has_line_threshold()) nc->lineThreshold = n.line_threshold();
    nc->validate("monitors.noise");
  }
  if (s.noiseEnabled && !(s.noiseNbr.intervalS >= spectra.intervalS))
    throw core::ConfigError("monitors.noise.interval_s",
                            "must be at least output.spectra_interval_s (the PSDs it averages)",
                            "use 60 (s, the default)");
  if (!n.sensitivity_file().empty()) {
    std::filesystem::path f(n.sensitivity_file());
    if (!f.is_absolute()) f = std::filesystem::path(baseDir) / f;
    c.sensitivityFile = f.lexically_normal().string();
  }
  if (s.noiseEnabled) (void)c.curve();  // a file that cannot be read fails here, at start
  s.validate("monitors");
  return c;
}

void MonitorsConfig::toProto(v1::MonitorsConfig* out) const {
  const monitors::MonitorStageConfig& s = stage;
  auto* x = out->mutable_xcal();
  x->set_enabled(s.xcalEnabled);
  x->clear_windows_s();
  for (const double w : s.xcal.windowsS) x->add_windows_s(w);
  x->set_min_b_perp_nt(s.xcal.minBPerpNt);
  x->set_max_spin_period_change(s.xcal.maxSpinPeriodChange);
  x->set_min_fgm_coverage(s.xcal.minFgmCoverage);
  auto* w = out->mutable_waves();
  w->set_enabled(s.wavesEnabled);
  w->set_nfft(s.spectral.nfft);
  w->set_averages(s.spectral.averages);
  w->set_min_psd_nt2_per_hz(s.polarisation.minPsdNt2PerHz);
  auto* n = out->mutable_noise();
  n->set_enabled(s.noiseEnabled);
  n->set_sensitivity_file(sensitivityFile);
  n->set_interval_s(s.noiseNbr.intervalS);
  n->set_excess_threshold(s.noiseNbr.excessThreshold);
  n->set_increase_threshold(s.noiseNbr.increaseThreshold);
  n->set_line_threshold(s.noiseNbr.lineThreshold);
}

}  // namespace staff::transport
