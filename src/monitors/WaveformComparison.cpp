// WaveformComparison: band-limited STAFF/FGM amplitude ratio and phase difference in SR2.
#include "monitors/WaveformComparison.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/Error.hpp"

namespace staff::monitors {

namespace {
constexpr double kTwoPi = 2.0 * std::numbers::pi;

// The modified Bessel function I0 by its power series (x <= 10 here: 30 terms are exact to
// double precision); std::cyl_bessel_i is many times slower.
double besselI0(double x) {
  double term = 1.0, sum = 1.0;
  for (int k = 1; k < 40; ++k) {
    term *= (0.5 * x / k) * (0.5 * x / k);
    sum += term;
  }
  return sum;
}

std::int64_t floorDiv(std::int64_t a, std::int64_t b) {
  const std::int64_t q = a / b;
  return (a % b != 0 && (a < 0) != (b < 0)) ? q - 1 : q;
}
}  // namespace

const char* bandVerdictName(BandVerdict v) {
  switch (v) {
    case BandVerdict::kCompared:
      return "compared";
    case BandVerdict::kNoSignal:
      return "no_signal";
    case BandVerdict::kStaffCoverage:
      return "staff_coverage";
    case BandVerdict::kFgmCoverage:
      return "fgm_coverage";
  }
  return "unknown";
}

void WaveformComparisonConfig::validate(const std::string& prefix) const {
  if (!(intervalS >= 4.0 && intervalS <= 3600.0))
    throw core::ConfigError(prefix + ".interval_s", "must be in [4, 3600] s",
                            "use 60: 1/60 Hz bins, 61 of them in the 0.5-1.5 Hz band");
  if (bands.empty() || bands.size() > 8)
    throw core::ConfigError(prefix + ".bands", "must hold 1 to 8 bands",
                            "use the paper's two: 0.5-1.5 Hz and 4.5-7.5 Hz");
  for (std::size_t b = 0; b < bands.size(); ++b) {
    const std::string f = prefix + ".bands[" + std::to_string(b) + "]";
    if (!(bands[b].lowHz > 0.0 && bands[b].highHz > bands[b].lowHz &&
          std::isfinite(bands[b].highHz)))
      throw core::ConfigError(f, "needs 0 < low_hz < high_hz",
                              "for example low_hz 0.5, high_hz 1.5");
    if ((bands[b].highHz - bands[b].lowHz) * intervalS < 1.0)
      throw core::ConfigError(f, "holds no frequency bin of 1/interval_s",
                              "widen the band or lengthen interval_s");
    if (bands[b].highHz * intervalS > 1e5)
      throw core::ConfigError(f, "reaches more than 1e5 bins",
                              "lower high_hz or shorten interval_s");
  }
  if (!(minPsdNt2PerHz > 0.0 && std::isfinite(minPsdNt2PerHz)))
    throw core::ConfigError(prefix + ".min_psd_nt2_per_hz", "must be > 0",
                            "use 1e-3 (10 x a fluxgate noise floor of 10 pT/sqrt(Hz))");
  if (minBins < 1) throw core::ConfigError(prefix + ".min_bins", "must be >= 1", "use 3");
  if (!(minCoverage > 0.0 && minCoverage <= 1.0))
    throw core::ConfigError(prefix + ".min_coverage", "must be in (0, 1]", "use 0.95");
  if (maxPendingIntervals < 1 || maxPendingIntervals > 64)
    throw core::ConfigError(prefix + ".max_pending_intervals", "must be in [1, 64]", "use 4");
}

WaveformComparison::WaveformComparison(const WaveformComparisonConfig& config) : config_(config) {
  config_.validate();
  intervalS_ = config_.intervalS;
  intervalNs_ = static_cast<std::int64_t>(std::llround(intervalS_ * 1e9));
  for (const ComparisonBand& b : config_.bands) {
    const int first = static_cast<int>(std::ceil(b.lowHz * intervalS_ - 1e-9));
    const int last = static_cast<int>(std::floor(b.highHz * intervalS_ + 1e-9));
    bandFirstBin_.push_back(first);
    bandBins_.push_back(last - first + 1);
    bandOffset_.push_back(totalBins_);
    totalBins_ += last - first + 1;
  }
  unitGain_.assign(static_cast<std::size_t>(totalBins_), 1.0);
  binGain_ = unitGain_;
  initInstrument(staff_);
  initInstrument(fgm_);
  ready_.reserve(config_.bands.size() * static_cast<std::size_t>(config_.maxPendingIntervals + 1));
}

void WaveformComparison::initInstrument(Instrument& in) const {
  const std::size_t n = static_cast<std::size_t>(config_.maxPendingIntervals + 1);
  in.pool.assign(n, Sums{});
  for (Sums& s : in.pool) {
    s.a.assign(static_cast<std::size_t>(totalBins_) * 3, {});
    s.e.assign(static_cast<std::size_t>(totalBins_), {});
  }
  in.open = -1;
  in.done.clear();
  in.done.reserve(n);
  in.free.clear();
  in.free.reserve(n);
  for (std::size_t i = n; i-- > 0;) in.free.push_back(static_cast<int>(i));
}

void WaveformComparison::reset() {
  initInstrument(staff_);
  initInstrument(fgm_);
  ready_.clear();
  decimFill_ = decimPhase_ = 0;
}

void WaveformComparison::designDecimator(double sampleRateHz) {
  decimRateHz_ = sampleRateHz;
  decimFill_ = decimPhase_ = decimPos_ = 0;
  double fMax = 0.0;
  for (const ComparisonBand& b : config_.bands) fMax = std::max(fMax, b.highHz);
  decimFactor_ = std::max(1, static_cast<int>(std::floor(sampleRateHz / (4.0 * fMax))));
  if (decimFactor_ == 1) {
    binGain_ = unitGain_;
    return;
  }
  // Kaiser window method: 80 dB from rate / D - fMax (the lowest frequency that aliases into a
  // band), the cutoff halfway from fMax, so at rate / 2D.
  const double fOut = sampleRateHz / decimFactor_;
  constexpr double kAttenuationDb = 80.0;
  const double beta = 0.1102 * (kAttenuationDb - 8.7);
  const double width = (fOut - 2.0 * fMax) / sampleRateHz;  // >= 2 fMax / rate: fOut >= 4 fMax
  int length = static_cast<int>(std::ceil((kAttenuationDb - 8.0) / (2.285 * kTwoPi * width))) + 1;
  length |= 1;
  const int centre = length / 2;
  const double fc = 0.5 * fOut / sampleRateHz;  // cycles per sample
  taps_.assign(static_cast<std::size_t>(length), 0.0);
  double sum = 0.0;
  for (int k = 0; k < length; ++k) {
    const double m = k - centre;
    const double r = m / centre;
    const double sinc = m == 0 ? 2.0 * fc : std::sin(kTwoPi * fc * m) / (std::numbers::pi * m);
    const double win = besselI0(beta * std::sqrt(std::max(0.0, 1.0 - r * r))) / besselI0(beta);
    taps_[static_cast<std::size_t>(k)] = sinc * win;
    sum += sinc * win;
  }
  for (double& h : taps_) h /= sum;  // unit gain at 0 Hz: the mean passes unchanged
  // The response at each bin (real: symmetric taps, output stamped at the centre tap).
  for (std::size_t b = 0; b < bandBins_.size(); ++b)
    for (int n = 0; n < bandBins_[b]; ++n) {
      const double f = (bandFirstBin_[b] + n) / intervalS_;
      double h = 0.0;
      for (int k = 0; k < length; ++k)
        h +=
            taps_[static_cast<std::size_t>(k)] * std::cos(kTwoPi * f * (k - centre) / sampleRateHz);
      binGain_[static_cast<std::size_t>(bandOffset_[b] + n)] = 1.0 / h;
    }
  for (auto& h : histX_) h.assign(2 * static_cast<std::size_t>(length), 0.0);
  histT_.assign(2 * static_cast<std::size_t>(length), 0);
}

void WaveformComparison::addStaff(std::span<const Sr2Sample> in, double sampleRateHz) {
  if (sampleRateHz != decimRateHz_) designDecimator(sampleRateHz);
  for (const Sr2Sample& s : in) addStaffSample(s, sampleRateHz);
}

void WaveformComparison::addStaffSample(const Sr2Sample& s, double sampleRateHz) {
  const bool valid = (s.flags & config_.staffRejectFlags) == 0 && s.b.v.allFinite();
  if (decimFactor_ == 1 || !valid) {
    if (!valid) decimFill_ = 0;  // the filter restarts after it
    add(staff_, s.time, s.b.v, 1.0 / sampleRateHz, valid, unitGain_);
    return;
  }
  const double periodNs = 1e9 / sampleRateHz;
  if (decimFill_ > 0 &&
      std::abs(static_cast<double>(s.time - decimLastT_) - periodNs) > 0.5 * periodNs)
    decimFill_ = 0;  // a gap, or time going back: the filter restarts
  if (decimFill_ == 0) decimPhase_ = 0;
  decimLastT_ = s.time;
  const int length = static_cast<int>(taps_.size());
  for (int c = 0; c < 3; ++c) {
    std::vector<double>& h = histX_[static_cast<std::size_t>(c)];
    h[static_cast<std::size_t>(decimPos_)] = h[static_cast<std::size_t>(decimPos_ + length)] =
        s.b.v[c];
  }
  histT_[static_cast<std::size_t>(decimPos_)] =
      histT_[static_cast<std::size_t>(decimPos_ + length)] = s.time;
  decimPos_ = decimPos_ + 1 == length ? 0 : decimPos_ + 1;  // now the oldest input's position
  ++decimPhase_;
  if (decimFill_ < length) ++decimFill_;
  if (decimFill_ < length || decimPhase_ < decimFactor_) return;
  decimPhase_ = 0;
  const double* x0 = histX_[0].data() + decimPos_;
  const double* x1 = histX_[1].data() + decimPos_;
  const double* x2 = histX_[2].data() + decimPos_;
  double y0 = 0.0, y1 = 0.0, y2 = 0.0;
  for (int k = 0; k < length; ++k) {
    const double h = taps_[static_cast<std::size_t>(k)];
    y0 += h * x0[k];
    y1 += h * x1[k];
    y2 += h * x2[k];
  }
  add(staff_, histT_[static_cast<std::size_t>(decimPos_ + length / 2)], Eigen::Vector3d(y0, y1, y2),
      decimFactor_ / sampleRateHz, true, binGain_);
}

void WaveformComparison::addFgm(core::Tt2000Ns time, const core::Vec3<core::frame::Sr2>& b,
                                double periodS) {
  add(fgm_, time, b.v, periodS, b.v.allFinite() && periodS > 0.0, unitGain_);
}

void WaveformComparison::release(Instrument& in, std::size_t doneIndex) {
  in.free.push_back(in.done[doneIndex]);
  in.done.erase(in.done.begin() + static_cast<std::ptrdiff_t>(doneIndex));
}

void WaveformComparison::add(Instrument& in, core::Tt2000Ns t, const Eigen::Vector3d& x, double dtS,
                             bool valid, const std::vector<double>& gain) {
  const std::int64_t interval = floorDiv(t, intervalNs_);
  if (in.open >= 0) {
    const std::int64_t current = in.pool[static_cast<std::size_t>(in.open)].interval;
    if (interval < current) return;  // out of order: its interval is already being summed past
    if (interval > current) finishOpen(in);
  }
  if (in.open < 0) {
    if (in.free.empty()) {  // the other instrument is too far behind: drop the oldest finished one
      release(in, 0);
      ++unmatched_;
    }
    in.open = in.free.back();
    in.free.pop_back();
    Sums& s = in.pool[static_cast<std::size_t>(in.open)];
    s.interval = interval;
    s.covered = s.sumW = s.sumW2 = 0.0;
    s.sumWx = {};
    std::fill(s.a.begin(), s.a.end(), std::complex<double>{});
    std::fill(s.e.begin(), s.e.end(), std::complex<double>{});
  }
  if (!valid) return;
  Sums& s = in.pool[static_cast<std::size_t>(in.open)];
  const double tau = static_cast<double>(t - interval * intervalNs_) * 1e-9;
  const double w = 0.5 - 0.5 * std::cos(kTwoPi * tau / intervalS_);
  const double wd = w * dtS;
  s.covered += dtS;
  s.sumW += wd;
  s.sumW2 += w * wd;
  for (int c = 0; c < 3; ++c) s.sumWx[c] += wd * x[c];
  // The rotation by e^{-i 2 pi tau / T} from bin to bin in real arithmetic (std::complex's
  // multiplication checks for NaN and infinities at each step: several times slower here).
  const double sr = std::cos(kTwoPi * tau / intervalS_), si = -std::sin(kTwoPi * tau / intervalS_);
  const double x0 = x[0], x1 = x[1], x2 = x[2];
  for (std::size_t b = 0; b < bandBins_.size(); ++b) {
    const double arg = -kTwoPi * bandFirstBin_[b] * tau / intervalS_;
    double er = wd * std::cos(arg), ei = wd * std::sin(arg);
    const int off = bandOffset_[b];
    std::complex<double>* se = s.e.data() + off;
    std::complex<double>* sa = s.a.data() + 3 * static_cast<std::ptrdiff_t>(off);
    const double* g = gain.data() + off;
    for (int n = 0; n < bandBins_[b]; ++n) {
      const double gr = g[n] * er, gi = g[n] * ei;
      se[n] += std::complex<double>(gr, gi);
      sa[3 * n] += std::complex<double>(x0 * gr, x0 * gi);
      sa[3 * n + 1] += std::complex<double>(x1 * gr, x1 * gi);
      sa[3 * n + 2] += std::complex<double>(x2 * gr, x2 * gi);
      const double nr = er * sr - ei * si;
      ei = er * si + ei * sr;
      er = nr;
    }
  }
}

void WaveformComparison::finishOpen(Instrument& in) {
  if (static_cast<int>(in.done.size()) >= config_.maxPendingIntervals) {
    release(in, 0);
    ++unmatched_;
  }
  in.done.push_back(in.open);
  in.open = -1;
  match();
}

void WaveformComparison::match() {
  while (!staff_.done.empty() && !fgm_.done.empty()) {
    const Sums& s = staff_.pool[static_cast<std::size_t>(staff_.done.front())];
    const Sums& f = fgm_.pool[static_cast<std::size_t>(fgm_.done.front())];
    if (s.interval == f.interval) {
      compare(s, f);
      ++compared_;
      release(staff_, 0);
      release(fgm_, 0);
    } else if (s.interval < f.interval) {
      release(staff_, 0);
      ++unmatched_;
    } else {
      release(fgm_, 0);
      ++unmatched_;
    }
  }
}

void WaveformComparison::compare(const Sums& staff, const Sums& fgm) {
  const double need = config_.minCoverage * intervalS_;
  for (std::size_t b = 0; b < bandBins_.size(); ++b) {
    BandComparison r;
    r.intervalStart = staff.interval * intervalNs_;
    r.intervalEnd = r.intervalStart + intervalNs_;
    r.band = static_cast<int>(b);
    if (staff.covered < need || !(staff.sumW2 > 0.0)) {
      r.verdict = BandVerdict::kStaffCoverage;
    } else if (fgm.covered < need || !(fgm.sumW2 > 0.0)) {
      r.verdict = BandVerdict::kFgmCoverage;
    } else {
      std::array<double, 3> ms{}, mf{};
      for (int c = 0; c < 3; ++c) {
        ms[c] = staff.sumWx[c] / staff.sumW;
        mf[c] = fgm.sumWx[c] / fgm.sumW;
      }
      double xs2 = 0.0, xf2 = 0.0, ps = 0.0, pf = 0.0;
      std::complex<double> cross;
      int used = 0;
      for (int n = 0; n < bandBins_[b]; ++n) {
        const std::size_t j = static_cast<std::size_t>(bandOffset_[b] + n);
        std::array<std::complex<double>, 3> xs, xf;
        double ns = 0.0, nf = 0.0;
        for (int c = 0; c < 3; ++c) {
          // The window-weighted mean removed: sum w (x - m) e = sum w x e - m sum w e.
          xs[c] = staff.a[3 * j + c] - ms[c] * staff.e[j];
          xf[c] = fgm.a[3 * j + c] - mf[c] * fgm.e[j];
          ns += std::norm(xs[c]);
          nf += std::norm(xf[c]);
        }
        const double psdS = 2.0 * ns / staff.sumW2, psdF = 2.0 * nf / fgm.sumW2;
        if (psdS < config_.minPsdNt2PerHz || psdF < config_.minPsdNt2PerHz) continue;
        ++used;
        xs2 += ns;
        xf2 += nf;
        ps += psdS;
        pf += psdF;
        for (int c = 0; c < 3; ++c) cross += xs[c] * std::conj(xf[c]);
      }
      r.binsWithSignal = used;
      if (used >= config_.minBins) {
        r.verdict = BandVerdict::kCompared;
        r.amplitudeRatio = std::sqrt(ps / pf);
        r.phaseDeg = std::arg(cross) * 180.0 / std::numbers::pi;
        r.coherence = std::abs(cross) / std::sqrt(xs2 * xf2);
        r.staffPsdNt2PerHz = ps / used;
        r.fgmPsdNt2PerHz = pf / used;
      } else {
        r.verdict = BandVerdict::kNoSignal;
      }
    }
    if (ready_.size() == ready_.capacity()) {
      ready_.erase(ready_.begin());
      ++readyDropped_;
    }
    ready_.push_back(r);
  }
}

void WaveformComparison::flush() {
  if (staff_.open >= 0) finishOpen(staff_);
  if (fgm_.open >= 0) finishOpen(fgm_);
}

std::size_t WaveformComparison::take(std::span<BandComparison> out) {
  const std::size_t n = std::min(out.size(), ready_.size());
  std::copy_n(ready_.begin(), n, out.begin());
  ready_.erase(ready_.begin(), ready_.begin() + static_cast<std::ptrdiff_t>(n));
  return n;
}

}  // namespace staff::monitors
