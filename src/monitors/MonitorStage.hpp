// MonitorStage: the science monitors on one spacecraft's pipeline, without the daemon (issue 18
// item 2). It takes what the pipeline takes (the telemetry front end's items: attitudes for its
// own attitude history, FGM vector packets, ICD 10) and what the pipeline gives (calibrated SR2
// samples with their spin-plane DC field), and produces the STAFF-FGM cross-calibration (DC field
// comparisons, waveform band comparisons, 1 h / 24 h statistics) and the SVD polarisation of the
// SR2 waveform per time-frequency cell with B0 from FGM, and the noise floor of the SR2 PSD against
// the sensitivity curve (paper Sect. 4). `staff monitors` runs it on a raw packet file, staffd per
// spacecraft on its worker thread (daemon/SpacecraftMonitors.hpp; docs/science-monitors.md).
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include "frames/AttitudeHistory.hpp"
#include "monitors/CrossCalibration.hpp"
#include "monitors/FgmToSr2.hpp"
#include "monitors/NoiseFloorMonitor.hpp"
#include "monitors/SensitivityCurve.hpp"
#include "monitors/SpectralMatrix.hpp"
#include "monitors/SvdPolarisation.hpp"
#include "pipeline/PipelineTypes.hpp"
#include "pipeline/SpacecraftPipeline.hpp"
#include "pipeline/SpectraAccumulator.hpp"
#include "telemetry/TelemetryFrontEnd.hpp"

namespace staff::monitors {

// The noise monitor's defaults for a rate.
inline NoiseFloorConfig noiseConfigFor(core::BitRate rate) {
  NoiseFloorConfig c;
  c.rate = rate;
  return c;
}

struct MonitorStageConfig {
  // Each monitor can be switched off (staffd: monitors.{xcal,waves,noise}.enabled); off, it takes
  // no input and produces nothing.
  bool xcalEnabled = true;
  bool wavesEnabled = true;
  bool noiseEnabled = true;
  CrossCalibrationConfig xcal;
  // The polarisation's waveform: samples at spectral.sampleRateHz (25: NBR; 450: HBR) only.
  SpectralMatrixConfig spectral;
  SvdPolarisationConfig polarisation;
  std::size_t fgmB0Capacity = 8192;  // FGM vectors (SR2) kept for the cells' B0 (6 min at 22.4 Hz)
  // The noise monitor's PSDs: Welch spectra of the SR2 waveform as the spectra topic makes them
  // (pipeline::SpectraAccumulator, intervals from the segment start), then averaged over
  // noise.intervalS per judgement. One monitor per rate; `rate` of each is set by the stage.
  pipeline::SpectraConfig noiseSpectra;
  NoiseFloorConfig noiseNbr = noiseConfigFor(core::BitRate::kNbr);
  NoiseFloorConfig noiseHbr = noiseConfigFor(core::BitRate::kHbr);

  void validate(const std::string& prefix = "monitors") const;  // core::ConfigError
};

// One analysed time-frequency cell (SpectralMatrix + SvdPolarisation): per bin its parameters.
struct PolarisationCell {
  core::Tt2000Ns start = 0, end = 0;
  double binHz = 0.0;
  bool haveB0 = false;  // FGM vectors in the cell: theta_kB and phi are defined
  Eigen::Vector3d b0Sr2 = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  std::vector<WaveParameters> bins;  // bin k at k binHz
};

// One judged noise interval (NoiseFloorMonitor), copied out of the monitor.
struct NoiseResult {
  core::BitRate rate = core::BitRate::kNbr;
  core::Tt2000Ns start = 0, end = 0;
  int frames = 0, segments = 0;
  std::vector<NoiseBand> bandLimits;  // the monitor's bands, as bands[i].band indexes them
  std::vector<NoiseBandResult> bands;
  std::vector<SpectralLine> lines;
  int linesDropped = 0;
  bool anyFlag() const;
};

struct MonitorStageOutput {
  std::vector<DcComparison> dc;
  std::vector<BandComparison> bands;
  std::vector<PolarisationCell> cells;
  std::vector<NoiseResult> noise;
  void clear() {
    dc.clear();
    bands.clear();
    cells.clear();
    noise.clear();
  }
  bool empty() const { return dc.empty() && bands.empty() && cells.empty() && noise.empty(); }
};

// Counts of what the stage did not use, by reason (nothing is dropped silently).
struct MonitorStageCounts {
  std::uint64_t fgmPackets = 0, fgmVectors = 0;
  std::uint64_t samplesOtherRate = 0;  // calibrated samples not at spectral.sampleRateHz
  std::uint64_t cellsInvalid = 0;      // cells with too few valid segments
  std::uint64_t cellsWithoutB0 = 0;    // analysed cells with no FGM vector for B0
  std::uint64_t b0Overflow = 0;        // FGM vectors pushed out of the B0 ring before use
  std::uint64_t noiseIntervals = 0;    // noise intervals judged
  std::uint64_t noiseFlagged = 0;      // of which with a band flagged or a line found
  std::uint64_t noiseLines = 0;        // spectral lines found (kept; beyond maxLines: dropped)
  std::uint64_t noiseLinesDropped = 0;
  std::uint64_t seeks = 0;  // replay seeks applied (seek())
};

// Use: for every front-end item, push(item, pipeline) BEFORE or AFTER the pipeline takes it (it
// reads only the pipeline's frames state); for every pipeline output, process(output, pipeline,
// result); at the end flush(result). Frames: the pipeline's own spin model and chain, and an
// attitude history fed from the same attitude packets. The DC estimates compared are one per
// xcal.cadenceS (the first sample at or after each multiple, with a DC field), as the dc topic
// picks them. Not thread-safe.
class MonitorStage {
 public:
  // `curve`: the sensitivity table for the noise monitor; without one, the built-in model
  // (deriveSensitivityTable(), what config/sensitivity/staff-sc-sensitivity.csv holds).
  explicit MonitorStage(const MonitorStageConfig& config,
                        std::optional<SensitivityCurve> curve = std::nullopt);

  void push(const telemetry::FrontEndItem& item, const pipeline::SpacecraftPipeline& pipeline);
  void process(const pipeline::PipelineOutput& out, const pipeline::SpacecraftPipeline& pipeline,
               MonitorStageOutput& result);
  void flush(MonitorStageOutput& result);
  // A replay seek, after the pipeline's seek output went through process(): what waits is
  // finished with the data before the jump (DC estimates, band and noise intervals; the open
  // polarisation cell is dropped), then every per-stream state starts afresh as the pipeline's
  // does (attitude, FGM, B0, the DC pick, the spectra), so that nothing after the jump is mixed
  // with data from before it. The running statistics: CrossCalibration::seek.
  void seek(MonitorStageOutput& result);

  const CrossCalibration& xcal() const { return xcal_; }
  const SvdPolarisation& polarisation() const { return svd_; }
  const MonitorStageCounts& counts() const { return counts_; }
  const frames::AttitudeHistory& attitude() const { return attitude_; }
  const MonitorStageConfig& config() const { return config_; }
  const NoiseFloorMonitor& noise(core::BitRate rate) const {
    return rate == core::BitRate::kNbr ? noiseNbr_ : noiseHbr_;
  }

 private:
  FrameInputs frames(const pipeline::SpacecraftPipeline& p) const {
    return {attitude_, p.spinModel(), p.chain()};
  }
  void takeXcal(std::size_t written, MonitorStageOutput& result);
  void cell(const SpectralMatrix::Cell& c, MonitorStageOutput& result);
  void noiseSample(const pipeline::CalibratedSample& s, MonitorStageOutput& result);
  void noiseSpectra(MonitorStageOutput& result);
  void takeNoise(NoiseFloorMonitor& m, core::BitRate rate, MonitorStageOutput& result);

  MonitorStageConfig config_;
  CrossCalibration xcal_;
  SpectralMatrix spectral_;
  SvdPolarisation svd_;
  frames::AttitudeHistory attitude_;
  std::int64_t cadenceNs_ = 0;
  core::Tt2000Ns nextDc_ = 0;
  bool haveDc_ = false;
  std::vector<FgmVector> fgm_;           // scratch: one packet's vectors
  std::vector<StaffDcEstimate> dc_;      // scratch: one output's estimates
  std::vector<Sr2Sample> wf_;            // scratch: one output's waveform
  std::vector<DcComparison> dcOut_;      // scratch for CrossCalibration::process
  std::vector<BandComparison> bandOut_;  // scratch for takeBands
  std::vector<std::pair<core::Tt2000Ns, Eigen::Vector3d>> b0Ring_;  // FGM in SR2 for B0
  std::size_t b0Head_ = 0, b0Size_ = 0;
  MonitorStageCounts counts_;
  pipeline::SpectraAccumulator noiseAccumulator_;
  NoiseFloorMonitor noiseNbr_, noiseHbr_;
  std::vector<pipeline::SpectrumResult> spectraDone_;  // scratch
  double lastSpinPeriodS_ = std::numeric_limits<double>::quiet_NaN();
  core::Tt2000Ns lastSampleTime_ = 0;
  bool haveSample_ = false;
};

}  // namespace staff::monitors
