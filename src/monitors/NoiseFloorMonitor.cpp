// NoiseFloorMonitor: excess noise per band against the sensitivity curve, and narrow lines.
#include "monitors/NoiseFloorMonitor.hpp"

#include <algorithm>
#include <cmath>

#include "core/Error.hpp"

namespace staff::monitors {

namespace {
std::int64_t floorDiv(std::int64_t a, std::int64_t b) {
  const std::int64_t q = a / b;
  return (a % b != 0 && (a < 0) != (b < 0)) ? q - 1 : q;
}
}  // namespace

std::vector<NoiseBand> defaultNoiseBands(core::BitRate rate) {
  if (rate == core::BitRate::kNbr)
    return {{0.5, 1.0}, {1.0, 2.0}, {2.0, 4.0}, {4.0, 8.0}, {8.0, 12.0}};
  return {{1.0, 4.0}, {4.0, 16.0}, {16.0, 64.0}, {64.0, 200.0}};
}

bool NoiseInterval::anyFlag() const {
  if (!lines.empty()) return true;
  for (const NoiseBandResult& b : bands)
    if (b.flags) return true;
  return false;
}

void NoiseFloorConfig::validate(const std::string& prefix) const {
  const double nyquist = 0.5 * static_cast<double>(core::sampleRateHz(rate));
  if (!(intervalS >= 10.0 && intervalS <= 86400.0))
    throw core::ConfigError(prefix + ".interval_s", "must be in [10, 86400] s",
                            "use 60: about 11 NBR / 50 HBR Welch segments per judgement");
  for (std::size_t b = 0; b < bands.size(); ++b)
    if (!(bands[b].lowHz > 0.0 && bands[b].highHz > bands[b].lowHz && bands[b].highHz <= nyquist))
      throw core::ConfigError(
          prefix + ".bands[" + std::to_string(b) + "]",
          "needs 0 < low_hz < high_hz <= Nyquist (" + std::to_string(nyquist) + " Hz)",
          "leave bands empty for the defaults, or for example low_hz 1, high_hz 2");
  if (!(excessThreshold > 1.0 && std::isfinite(excessThreshold)))
    throw core::ConfigError(prefix + ".excess_threshold", "must be > 1",
                            "use 2 (twice the curve's PSD)");
  if (!(increaseThreshold > 1.0 && std::isfinite(increaseThreshold)))
    throw core::ConfigError(prefix + ".increase_threshold", "must be > 1",
                            "use 2 (twice the baseline)");
  if (baselineIntervals < 1 || baselineIntervals > 10000)
    throw core::ConfigError(prefix + ".baseline_intervals", "must be in [1, 10000]",
                            "use 30 (30 min)");
  if (minBaselineIntervals < 1 || minBaselineIntervals > baselineIntervals)
    throw core::ConfigError(prefix + ".min_baseline_intervals",
                            "must be in [1, baseline_intervals]", "use 3");
  if (!(fCutHz >= 0.0 && fCutHz < nyquist))
    throw core::ConfigError(prefix + ".f_cut_hz", "must be in [0, Nyquist)",
                            "use the calibration's f_cut_hz (0.1)");
  if (!(lineThreshold > 1.0 && std::isfinite(lineThreshold)))
    throw core::ConfigError(prefix + ".line_threshold", "must be > 1",
                            "use 10 (10 dB above the running median)");
  if (lineMedianHalfWidth < 2 || lineMedianHalfWidth > 256)
    throw core::ConfigError(prefix + ".line_median_half_width", "must be in [2, 256] bins",
                            "use 8");
  if (maxLineWidthBins < 1 || maxLineWidthBins > lineMedianHalfWidth)
    throw core::ConfigError(prefix + ".max_line_width_bins",
                            "must be in [1, line_median_half_width]", "use 3");
  if (!(lineMinHz >= 0.0) || !(lineMaxHz >= 0.0) || (lineMaxHz > 0.0 && lineMaxHz <= lineMinHz))
    throw core::ConfigError(prefix + ".line_min_hz",
                            "needs 0 <= line_min_hz < line_max_hz (0: 0.95 Nyquist)",
                            "use line_min_hz 1 and line_max_hz 0");
  if (maxLines < 1 || maxLines > 1024)
    throw core::ConfigError(prefix + ".max_lines", "must be in [1, 1024]", "use 16");
}

NoiseFloorMonitor::NoiseFloorMonitor(const NoiseFloorConfig& config, SensitivityCurve curve)
    : config_(config), curve_(std::move(curve)), column_(sensitivityColumnFor(config.rate)) {
  config_.validate();
  if (config_.bands.empty()) config_.bands = defaultNoiseBands(config_.rate);
  intervalNs_ = static_cast<std::int64_t>(std::llround(config_.intervalS * 1e9));
  const std::size_t nb = config_.bands.size();
  baseline_.assign(nb * 3,
                   std::vector<double>(static_cast<std::size_t>(config_.baselineIntervals), 0.0));
  baselineFill_.assign(nb * 3, 0);
  baselineHead_.assign(nb * 3, 0);
  bandResults_.assign(nb, NoiseBandResult{});
  scratch2_.assign(static_cast<std::size_t>(config_.baselineIntervals), 0.0);
}

void NoiseFloorMonitor::reset() {
  bins_ = 0;
  open_ = false;
  frames_ = segments_ = spinSegments_ = 0;
  spinHzSum_ = 0.0;
  std::fill(baselineFill_.begin(), baselineFill_.end(), 0);
  std::fill(baselineHead_.begin(), baselineHead_.end(), 0);
}

void NoiseFloorMonitor::size(std::size_t bins, double binHz) {
  bins_ = bins;
  binHz_ = binHz;
  for (int c = 0; c < 3; ++c) {
    sum_[c].assign(bins, 0.0);
    mean_[c].assign(bins, 0.0);
    background_[c].assign(bins, 0.0);
    curveAt_[c].assign(bins, 0.0);
  }
  scratch_.assign(
      std::max<std::size_t>(bins, static_cast<std::size_t>(2 * config_.lineMedianHalfWidth + 1)),
      0.0);
  lines_.clear();
  lines_.reserve(3 * bins + 1);
}

double NoiseFloorMonitor::curveNt2PerHz(double f, int component, double spinHz) const {
  if (component == 2 || !config_.spinDoppler || !std::isfinite(spinHz))
    return curve_.psdNt2PerHz(f, column_);
  // Despinning a component of the spinning frame moves its content by +-f_spin (paper 9.4.5).
  const double a = std::abs(f - spinHz), b = f + spinHz;
  const double ca = a >= config_.fCutHz && a > 0.0 ? curve_.psdNt2PerHz(a, column_) : 0.0;
  return 0.5 * (ca + curve_.psdNt2PerHz(b, column_));
}

NoiseFloorMonitor::Result NoiseFloorMonitor::process(const PsdFrame& frame) {
  Result r;
  const std::size_t n = frame.psd[0].size();
  if (frame.segments <= 0 || n < 8 || frame.psd[1].size() != n || frame.psd[2].size() != n ||
      !(frame.binHz > 0.0)) {
    ++ignored_;
    return r;
  }
  if (bins_ == 0 || n != bins_ || std::abs(frame.binHz - binHz_) > 1e-9 * binHz_) {
    if (bins_ != 0) {  // another FFT length: baselines do not carry over
      ++ignored_;
      reset();
    }
    size(n, frame.binHz);
  }
  const std::int64_t index = floorDiv(frame.start, intervalNs_);
  if (open_ && index < intervalIndex_) {
    ++ignored_;
    return r;
  }
  if (open_ && index > intervalIndex_) {
    judge();
    r.intervalReady = true;
  }
  if (!open_) {
    open_ = true;
    intervalIndex_ = index;
    frames_ = segments_ = spinSegments_ = 0;
    spinHzSum_ = 0.0;
    for (auto& s : sum_) std::fill(s.begin(), s.end(), 0.0);
  }
  ++frames_;
  segments_ += frame.segments;
  if (std::isfinite(frame.spinPeriodS) && frame.spinPeriodS > 0.0) {
    spinHzSum_ += frame.segments / frame.spinPeriodS;
    spinSegments_ += frame.segments;
  }
  for (int c = 0; c < 3; ++c)
    for (std::size_t k = 0; k < n; ++k) sum_[c][k] += frame.psd[c][k] * frame.segments;
  return r;
}

NoiseFloorMonitor::Result NoiseFloorMonitor::flush() {
  Result r;
  if (open_) {
    judge();
    r.intervalReady = true;
  }
  return r;
}

double NoiseFloorMonitor::median(std::span<double> v) const {
  const std::size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(m), v.end());
  double hi = v[m];
  if (v.size() % 2 == 1) return hi;
  const double lo = *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(m));
  return 0.5 * (lo + hi);
}

// About 125 lines: one interval's verdict in its three steps, in the order of
// docs/science-monitors.md 4 (bands against the curve and their baseline; lines per component
// against the running median; the lines merged across components).
void NoiseFloorMonitor::judge() {
  open_ = false;
  ++judged_;
  interval_.start = intervalIndex_ * intervalNs_;
  interval_.end = interval_.start + intervalNs_;
  interval_.frames = frames_;
  interval_.segments = segments_;
  interval_.linesDropped = 0;
  const double spinHz =
      spinSegments_ > 0 ? spinHzSum_ / spinSegments_ : std::numeric_limits<double>::quiet_NaN();
  const std::size_t n = bins_;
  for (int c = 0; c < 3; ++c)
    for (std::size_t k = 0; k < n; ++k) {
      mean_[c][k] = sum_[c][k] / segments_;
      curveAt_[c][k] = k == 0 ? 0.0 : curveNt2PerHz(static_cast<double>(k) * binHz_, c, spinHz);
    }

  // Bands: median over the band's bins of PSD / curve (a line does not move a median).
  for (std::size_t b = 0; b < config_.bands.size(); ++b) {
    NoiseBandResult& res = bandResults_[b];
    res.band = static_cast<int>(b);
    res.flags = 0;
    const std::size_t k0 = std::max<std::size_t>(
        1, static_cast<std::size_t>(std::ceil(config_.bands[b].lowHz / binHz_)));
    const std::size_t k1 =
        std::min(n - 1, static_cast<std::size_t>(std::floor(config_.bands[b].highHz / binHz_)));
    for (int c = 0; c < 3; ++c) {
      std::size_t m = 0;
      for (std::size_t k = k0; k <= k1 && k0 <= k1; ++k)
        if (curveAt_[c][k] > 0.0) scratch_[m++] = mean_[c][k] / curveAt_[c][k];
      res.ratio[c] = m > 0 ? median(std::span<double>(scratch_.data(), m))
                           : std::numeric_limits<double>::quiet_NaN();
      const std::size_t slot = b * 3 + static_cast<std::size_t>(c);
      std::vector<double>& ring = baseline_[slot];
      const int fill = baselineFill_[slot];
      if (fill >= config_.minBaselineIntervals) {
        std::copy_n(ring.begin(), fill, scratch2_.begin());
        res.baseline[c] =
            median(std::span<double>(scratch2_.data(), static_cast<std::size_t>(fill)));
      } else {
        res.baseline[c] = std::numeric_limits<double>::quiet_NaN();
      }
      if (!std::isfinite(res.ratio[c])) continue;
      if (res.ratio[c] > config_.excessThreshold)
        res.flags |= static_cast<std::uint8_t>(kExcessX << c);
      if (std::isfinite(res.baseline[c]) &&
          res.ratio[c] > config_.increaseThreshold * res.baseline[c])
        res.flags |= static_cast<std::uint8_t>(kIncreaseX << c);
      ring[static_cast<std::size_t>(baselineHead_[slot])] = res.ratio[c];
      baselineHead_[slot] = (baselineHead_[slot] + 1) % config_.baselineIntervals;
      baselineFill_[slot] = std::min(fill + 1, config_.baselineIntervals);
    }
  }
  interval_.bands = std::span<const NoiseBandResult>(bandResults_.data(), bandResults_.size());

  // Lines: against the running median over frequency, per component.
  lines_.clear();
  const int h = config_.lineMedianHalfWidth;
  const double nyquist = static_cast<double>(n - 1) * binHz_;
  const double fMax = config_.lineMaxHz > 0.0 ? config_.lineMaxHz : 0.95 * nyquist;
  const std::size_t kMin =
      std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(config_.lineMinHz / binHz_)));
  const std::size_t kMax = std::min(n - 2, static_cast<std::size_t>(std::floor(fMax / binHz_)));
  const double thr = config_.lineThreshold;
  for (int c = 0; c < 3; ++c) {
    const std::vector<double>& p = mean_[c];
    std::vector<double>& bg = background_[c];
    const std::vector<double>& curve = curveAt_[c];
    for (std::size_t k = 1; k < n; ++k) {
      const std::size_t lo = k > static_cast<std::size_t>(h) ? k - h : 1;
      const std::size_t hi = std::min(n - 1, k + static_cast<std::size_t>(h));
      std::size_t m = 0;
      for (std::size_t j = lo; j <= hi; ++j) scratch_[m++] = p[j];
      bg[k] = median(std::span<double>(scratch_.data(), m));
    }
    for (std::size_t k = kMin; k <= kMax && kMin <= kMax; ++k) {
      if (!(bg[k] > 0.0) || !(p[k] > thr * bg[k]) || p[k] < p[k - 1] || !(p[k] > p[k + 1]))
        continue;
      // The peak above the curve too; the width (the shape) against the median alone.
      if (config_.lineAboveCurve && !(p[k] > thr * curve[k])) continue;
      std::size_t a = k, z = k;
      while (a > 1 && p[a - 1] > thr * bg[a - 1]) --a;
      while (z + 1 < n && p[z + 1] > thr * bg[z + 1]) ++z;
      const int width = static_cast<int>(z - a + 1);
      if (width > config_.maxLineWidthBins) continue;  // broadband: not a line
      SpectralLine line;
      double wsum = 0.0, fsum = 0.0;
      for (std::size_t j = a; j <= z; ++j) {
        const double e = p[j] - bg[j];
        wsum += e;
        fsum += e * static_cast<double>(j) * binHz_;
      }
      line.frequencyHz = fsum / wsum;
      line.peakRatio = p[k] / bg[k];
      line.curveRatio = curve[k] > 0.0 ? p[k] / curve[k] : 0.0;
      line.excessPowerNt2 = wsum * binHz_;
      line.widthBins = width;
      line.components = static_cast<std::uint8_t>(kExcessX << c);
      lines_.push_back(line);
    }
  }
  // One line seen on several components is one line: merge within 1.5 bins, keep the strongest.
  std::sort(lines_.begin(), lines_.end(), [](const SpectralLine& a, const SpectralLine& b) {
    return a.frequencyHz < b.frequencyHz;
  });
  std::size_t out = 0;
  for (std::size_t i = 0; i < lines_.size(); ++i) {
    if (out > 0 && lines_[i].frequencyHz - lines_[out - 1].frequencyHz <= 1.5 * binHz_) {
      SpectralLine& kept = lines_[out - 1];
      const std::uint8_t comps = kept.components | lines_[i].components;
      if (lines_[i].peakRatio > kept.peakRatio) kept = lines_[i];
      kept.components = comps;
      continue;
    }
    lines_[out++] = lines_[i];
  }
  lines_.resize(out);
  if (static_cast<int>(lines_.size()) > config_.maxLines) {
    std::sort(lines_.begin(), lines_.end(), [](const SpectralLine& a, const SpectralLine& b) {
      return a.peakRatio > b.peakRatio;
    });
    interval_.linesDropped = static_cast<int>(lines_.size()) - config_.maxLines;
    lines_.resize(static_cast<std::size_t>(config_.maxLines));
    std::sort(lines_.begin(), lines_.end(), [](const SpectralLine& a, const SpectralLine& b) {
      return a.frequencyHz < b.frequencyHz;
    });
  }
  interval_.lines = std::span<const SpectralLine>(lines_.data(), lines_.size());
}

}  // namespace staff::monitors
