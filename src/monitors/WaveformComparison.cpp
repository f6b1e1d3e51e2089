// WaveformComparison: band-limited STAFF/FGM amplitude ratio and phase difference in SR2.
#include "monitors/WaveformComparison.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/Error.hpp"

namespace staff::monitors {

namespace {
constexpr double kTwoPi = 2.0 * std::numbers::pi;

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
}

void WaveformComparison::addStaff(std::span<const Sr2Sample> in, double sampleRateHz) {
  const double dt = 1.0 / sampleRateHz;
  for (const Sr2Sample& s : in) {
    const bool valid = (s.flags & config_.staffRejectFlags) == 0 && s.b.v.allFinite();
    add(staff_, s.time, s.b.v, dt, valid);
  }
}

void WaveformComparison::addFgm(core::Tt2000Ns time, const core::Vec3<core::frame::Sr2>& b,
                                double periodS) {
  add(fgm_, time, b.v, periodS, b.v.allFinite() && periodS > 0.0);
}

void WaveformComparison::release(Instrument& in, std::size_t doneIndex) {
  in.free.push_back(in.done[doneIndex]);
  in.done.erase(in.done.begin() + static_cast<std::ptrdiff_t>(doneIndex));
}

void WaveformComparison::add(Instrument& in, core::Tt2000Ns t, const Eigen::Vector3d& x, double dtS,
                             bool valid) {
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
  const std::complex<double> step = std::polar(1.0, -kTwoPi * tau / intervalS_);
  for (std::size_t b = 0; b < bandBins_.size(); ++b) {
    std::complex<double> e = std::polar(wd, -kTwoPi * bandFirstBin_[b] * tau / intervalS_);
    const int off = bandOffset_[b];
    for (int n = 0; n < bandBins_[b]; ++n) {
      const std::size_t j = static_cast<std::size_t>(off + n);
      s.e[j] += e;
      s.a[3 * j] += x[0] * e;
      s.a[3 * j + 1] += x[1] * e;
      s.a[3 * j + 2] += x[2] * e;
      e *= step;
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
