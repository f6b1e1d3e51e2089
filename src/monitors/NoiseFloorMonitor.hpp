// NoiseFloorMonitor: the live PSD of the SR2 waveform against the instrument's sensitivity curve
// (paper Sect. 4, 9.4.5): excess-noise ratio per band and narrow spectral lines (interference).
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "core/BitRate.hpp"
#include "core/Time.hpp"
#include "monitors/SensitivityCurve.hpp"

namespace staff::monitors {

struct NoiseBand {
  double lowHz = 1.0;
  double highHz = 2.0;
};

struct NoiseFloorConfig {
  core::BitRate rate = core::BitRate::kNbr;  // selects the table column and the default bands
  double intervalS = 60.0;  // PSDs averaged per judgement, intervals aligned to multiples in TT2000
  std::vector<NoiseBand> bands;  // empty: defaultNoiseBands(rate)
  // Excess: the band's ratio to the curve (median over its bins of PSD / curve) above this.
  double excessThreshold = 2.0;
  // Increase: the ratio above this times the band's baseline, the median of its ratio over the
  // previous baselineIntervals intervals (at least minBaselineIntervals of them).
  double increaseThreshold = 2.0;
  int baselineIntervals = 30;
  int minBaselineIntervals = 3;
  // The curve is in the spinning sensor frame; in SR2 the spin-plane components see it shifted by
  // +-f_spin (paper 9.4.5): C_xy(f) = (C'(|f - f_spin|) + C'(f + f_spin)) / 2, C' = 0 below the
  // calibration's cut fCutHz (removed there). Off: the curve as it is on every component.
  bool spinDoppler = true;
  double fCutHz = 0.1;
  // Lines: a bin whose PSD exceeds lineThreshold x the running median over +-lineMedianHalfWidth
  // bins (per component) and, with lineAboveCurve, lineThreshold x the sensitivity curve there
  // too, a local maximum, with at most maxLineWidthBins contiguous bins above, between lineMinHz
  // and lineMaxHz (0: 0.95 x Nyquist). The curve's part: a peak below it is within the noise the
  // instrument is specified for, and on a floor below the curve the weak products of strong
  // natural waves (the 16-bit ADC's quantisation is not dithered by a quiet floor) stand 10x
  // above their neighbours (docs/science-monitors.md 4); off: against the median alone.
  double lineThreshold = 10.0;
  bool lineAboveCurve = true;
  int lineMedianHalfWidth = 8;
  int maxLineWidthBins = 3;
  double lineMinHz = 1.0;
  double lineMaxHz = 0.0;
  int maxLines = 16;  // per interval (the strongest kept, the rest counted)

  void validate(const std::string& prefix = "monitors.noise") const;  // core::ConfigError
};

// NBR: 0.5-1.5, 1.5-3, 3-6, 6-9, 9-12 Hz (at least 10 bins of the 256-point spectra each; the
// 10 Hz filter's cut-off in the last); HBR: 1-4, 4-16, 16-64, 64-200 Hz (the 180 Hz one's).
std::vector<NoiseBand> defaultNoiseBands(core::BitRate rate);

// One PSD of the three SR2 components at bins k * binHz, k = 0..n-1 (the spectra topic, WelchPsd).
struct PsdFrame {
  core::Tt2000Ns start = 0, end = 0;  // the time averaged
  double binHz = 0.0;
  std::span<const double> psd[3];  // nT^2/Hz
  int segments = 0;                // Welch segments averaged (weight; 0: ignored)
  double spinPeriodS = std::numeric_limits<double>::quiet_NaN();  // NaN: no Doppler mapping
};

// Bits of NoiseBandResult::flags and SpectralLine::components, per SR2 component.
enum NoiseFlag : std::uint8_t {
  kExcessX = 1u << 0,
  kExcessY = 1u << 1,
  kExcessZ = 1u << 2,
  kIncreaseX = 1u << 3,
  kIncreaseY = 1u << 4,
  kIncreaseZ = 1u << 5,
};

struct NoiseBandResult {
  int band = 0;
  std::array<double, 3> ratio{};     // median PSD / curve over the band's bins, per component
  std::array<double, 3> baseline{};  // the band's baseline ratio (NaN: too few intervals yet)
  std::uint8_t flags = 0;            // NoiseFlag
};

struct SpectralLine {
  double frequencyHz = 0.0;     // power-weighted centre of its bins above the threshold
  double peakRatio = 0.0;       // peak PSD / running median (the strongest component)
  double curveRatio = 0.0;      // peak PSD / the sensitivity curve there (0: no curve there)
  double excessPowerNt2 = 0.0;  // sum over its bins of (PSD - median) binHz, strongest component
  int widthBins = 0;
  std::uint8_t components = 0;  // kExcessX/Y/Z bits: where it was seen
};

// One judged interval.
struct NoiseInterval {
  core::Tt2000Ns start = 0, end = 0;  // the interval [start, end)
  int frames = 0, segments = 0;       // PSD frames and Welch segments averaged
  std::span<const NoiseBandResult> bands;
  std::span<const SpectralLine> lines;
  int linesDropped = 0;  // beyond maxLines
  bool anyFlag() const;  // a band flagged or a line found
};

// Stores: the interval's summed PSDs (3 x bins), the curve at the bins, the baselines (bands x 3 x
// baselineIntervals), the judged interval's results and scratch for the medians; sized at the first
// frame (the number of bins is then fixed: a frame with another size or bin width resets the
// monitor, counted). A frame belongs to the interval holding its start; the interval is judged when
// a frame of a later one arrives (or at flush()). Not thread-safe.
class NoiseFloorMonitor {
 public:
  NoiseFloorMonitor(const NoiseFloorConfig& config, SensitivityCurve curve);

  struct Result {
    bool intervalReady = false;  // read interval()
  };
  Result process(const PsdFrame& frame);
  Result flush();
  const NoiseInterval& interval() const { return interval_; }

  void reset();  // forgets the interval and the baselines
  const NoiseFloorConfig& config() const { return config_; }
  std::uint64_t intervalsJudged() const { return judged_; }
  std::uint64_t framesIgnored() const { return ignored_; }  // no segments, or sizes changed
  // The curve at a frequency for a component (0 = X, 1 = Y, 2 = Z) at the spin frequency given.
  double curveNt2PerHz(double frequencyHz, int component, double spinHz) const;

 private:
  void size(std::size_t bins, double binHz);
  void judge();
  double median(std::span<double> v) const;

  NoiseFloorConfig config_;  // validated settings (bands filled in)
  SensitivityCurve curve_;
  SensitivityColumn column_;
  std::int64_t intervalNs_ = 0;
  std::size_t bins_ = 0;  // bins per frame, 0 = not sized yet
  double binHz_ = 0.0;
  std::array<std::vector<double>, 3> sum_;  // sum of psd x segments per bin
  int frames_ = 0, segments_ = 0;
  double spinHzSum_ = 0.0;  // sum of spin frequency x segments (frames that had one)
  int spinSegments_ = 0;
  bool open_ = false;
  std::int64_t intervalIndex_ = 0;
  std::vector<std::vector<double>> baseline_;  // per band x component: ring of past ratios
  std::vector<int> baselineFill_, baselineHead_;
  std::vector<NoiseBandResult> bandResults_;
  std::vector<SpectralLine> lines_;         // capacity 3 x bins (candidates), maxLines kept
  std::vector<double> scratch_, scratch2_;  // medians
  std::vector<double> mean_[3], background_[3], curveAt_[3];  // per bin
  NoiseInterval interval_;
  std::uint64_t judged_ = 0, ignored_ = 0;
};

}  // namespace staff::monitors
