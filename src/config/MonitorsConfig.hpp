// The science monitors' settings (staffd.monitors, docs/science-monitors.md "Configuration"): which
// monitors run, their windows, selection and FFT settings, mapped onto
// monitors::MonitorStageConfig.
#pragma once

#include <string>

#include "monitors/MonitorStage.hpp"

namespace staff::v1 {
class MonitorsConfig;
}

namespace staff::transport {

struct MonitorsConfig {
  monitors::MonitorStageConfig stage;
  std::string sensitivityFile;  // resolved path; empty: the built-in model

  bool anyEnabled() const { return stage.xcalEnabled || stage.wavesEnabled || stage.noiseEnabled; }
  // The sensitivity curve the noise monitor uses (the file, or the built-in model). Throws
  // core::ConfigError naming monitors.noise.sensitivity_file when the file cannot be used.
  monitors::SensitivityCurve curve() const;

  // From staffd.monitors; `dcCadenceS` and the spectra settings are the output's (the xcal DC
  // estimates are the dc topic's, the noise PSDs the spectra topic's); relative paths against
  // `baseDir`. Validates: throws core::ConfigError naming monitors.<monitor>.<field> and the fix.
  static MonitorsConfig fromProto(const v1::MonitorsConfig& proto, const std::string& baseDir,
                                  double dcCadenceS, const pipeline::SpectraConfig& spectra);
  // The effective settings, every default filled in.
  void toProto(v1::MonitorsConfig* out) const;
};

}  // namespace staff::transport
