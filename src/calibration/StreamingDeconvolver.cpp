// Streaming sliding-kernel deconvolver.
#include "calibration/StreamingDeconvolver.hpp"

#include <algorithm>
#include <cmath>

#include "core/Error.hpp"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace staff::calibration {

using cd = std::complex<double>;

// Rows of a block's results: block_[row * rowStride(windows) + w] for window k0 + w. a: 3d rows (cq), p:
// 3d x 3 (cq, basis b), moments: 3 x 3 (component, b), Gram: the 6 entries of the upper triangle.
namespace {
constexpr int rowA(int cq) { return cq; }
constexpr int rowP(int d, int cq, int b) { return 3 * d + cq * 3 + b; }
constexpr int rowM(int d, int c, int b) { return 12 * d + c * 3 + b; }
constexpr int gramIndex(int r, int col) { return r == 0 ? col : (r == 1 ? 2 + col : 5); }
constexpr int rowG(int d, int r, int col) { return 12 * d + 9 + gramIndex(r, col); }
constexpr int blockRows(int d) { return 12 * d + 15; }
// Distance in doubles between two rows of an FFT block: at least `windows`, and 8 (one 64-byte line)
// past a multiple of 512 doubles (4 KiB). loadWindow reads one value of every row per window; rows a
// multiple of 4 KiB apart (plus a few octets, as 513 or 6145 windows gave) fall in one L1 set and
// evicted each other at every window (perf: 85 % of loadWindow on that load).
constexpr std::size_t rowStride(int windows) {
  const std::size_t w = static_cast<std::size_t>(windows);
  return w <= 8 ? 8 : (w - 8 + 511) / 512 * 512 + 8;
}
static_assert(rowStride(513) == 520 && rowStride(6145) == 6152 && rowStride(520) == 520 && rowStride(521) == 1032);
}  // namespace

// Sums and correlations of one window k, laid out as the rows of an FFT block (rowA ... rowG above)
// so that loadWindow gathers them in one strided loop: a(c D + q) = sum g_c^(q) v_c,
// p(c D + q, b) = sum g_c^(q) inseg b_b, then the window-weighted moments and Gram entries.
struct StreamingDeconvolver::WindowValues {
  WindowSums sums;
  std::vector<double> v;
  int d = 1;
  double& a(int cq) { return v[static_cast<std::size_t>(rowA(cq))]; }
  double a(int cq) const { return v[static_cast<std::size_t>(rowA(cq))]; }
  double& p(int cq, int b) { return v[static_cast<std::size_t>(rowP(d, cq, b))]; }
  double p(int cq, int b) const { return v[static_cast<std::size_t>(rowP(d, cq, b))]; }
};

#if defined(__SSE2__)
// The complex product x k of two interleaved (re, im) pairs, 16-byte aligned, as [ac - be, bc + ae]
// for x = a + ib, k = c + ie: the same roundings as the scalar expressions (a negated product added
// is the product subtracted), so both paths give the same bits.
inline __m128d complexProduct(const double* x, const double* k) {
  const __m128d xv = _mm_load_pd(x);
  const __m128d kv = _mm_load_pd(k);
  const __m128d t1 = _mm_mul_pd(xv, _mm_unpacklo_pd(kv, kv));                        // [ac, bc]
  const __m128d t2 = _mm_mul_pd(_mm_shuffle_pd(xv, xv, 1), _mm_unpackhi_pd(kv, kv));  // [be, ae]
  return _mm_add_pd(t1, _mm_xor_pd(t2, _mm_set_pd(0.0, -0.0)));
}
#endif

// Overlap-save machinery for blocks of `windows` consecutive windows.
struct StreamingDeconvolver::FftEngine {
  int m = 0;        // FFT size
  int md = 0;       // m / Nshift: size of the folded inverse
  int d = 1;        // Nshift (decimation of the correlation lags)
  int windows = 0;  // windows per block
  int taps = 0;     // 0: whole kernels; else their last `taps` taps (a prepared block's new part)
  RealFft full;
  RealFft folded;
  std::vector<AlignedBuffer<cd>> gSpec;  // conj FFT of g_c^(q), zero padded to m, index c * D + q
  AlignedBuffer<cd> wSpec;               // conj FFT of the fit weight u (KernelSet::fitWeight)
  std::vector<double> gSum;              // sum_j g_c^(q)_j (correlation with a constant 1)
  double wSum = 0.0;                     // sum_j u_j
  AlignedBuffer<double> time;            // one sequence in the time domain, m
  std::vector<AlignedBuffer<cd>> seq;    // spectrum of the sequence being correlated (one slot)
  AlignedBuffer<cd> fold;                // folded product spectrum, md/2 + 1
  AlignedBuffer<double> out;             // folded inverse, md

  FftEngine(int mIn, int dIn, FftEffort effort)
      : m(mIn), md(mIn / dIn), d(dIn), full(mIn, effort), folded(mIn / dIn, effort),
        wSpec(static_cast<std::size_t>(mIn / 2 + 1)), time(static_cast<std::size_t>(mIn)),
        fold(static_cast<std::size_t>(mIn / dIn / 2 + 1)), out(static_cast<std::size_t>(mIn / dIn)) {}

  void kernelSpectrum(const std::vector<double>& k, AlignedBuffer<cd>& spec) {
    std::fill(time.data(), time.data() + m, 0.0);
    std::copy(k.begin(), k.end(), time.data());
    spec = AlignedBuffer<cd>(static_cast<std::size_t>(m / 2 + 1));
    full.forward(time.data(), spec.data());
    // Conjugated and scaled by 1/m, the inverse's normalisation (exact for the power-of-two sizes
    // of Nshift 1 and 2), so that correlate() copies the inverse out as it is.
    const double scale = 1.0 / m;
    for (int i = 0; i <= m / 2; ++i) spec[i] = std::conj(spec[i]) * scale;
  }

  // out[t] = sum_j K_j X[t d + j] for t < count, from X's spectrum and K's conjugate spectrum / m.
  // Folding (decimation by d in time = aliasing the spectrum into md bins): fold[n] = sum_l
  // P[n + l md] with P = X K and P[m - i] = conj(P[i]) for the bins above m/2. The products are
  // written out in real arithmetic: the same operations as std::complex's operator* for finite
  // values (bit for bit), without its NaN recovery branch, which kept the loop scalar (perf:
  // 11 % of the CAA HBR deconvolver in this loop before).
  void correlate(const AlignedBuffer<cd>& x, const AlignedBuffer<cd>& k, int count, double* dst) {
    correlate(x, k, 0, count, dst);
  }
  // The same for t = first .. first + count - 1 (into dst[0 .. count)).
  void correlate(const AlignedBuffer<cd>& x, const AlignedBuffer<cd>& k, int first, int count, double* dst) {
    const int half = m / 2;
    const double* xr = reinterpret_cast<const double*>(x.data());
    const double* kr = reinterpret_cast<const double*>(k.data());
    double* fr = reinterpret_cast<double*>(fold.data());
    if (d == 1) {
#if defined(__SSE2__)
      for (int n = 0; n <= half; ++n) _mm_store_pd(fr + 2 * n, complexProduct(xr + 2 * n, kr + 2 * n));
#else
      for (int n = 0; n <= half; ++n) {
        const double a = xr[2 * n], b = xr[2 * n + 1], c = kr[2 * n], e = kr[2 * n + 1];
        fr[2 * n] = a * c - b * e;
        fr[2 * n + 1] = a * e + b * c;
      }
#endif
    } else if (d == 2) {
      // md = m/2: fold[n] = P[n] + P[n + m/2], the second above m/2 for n > 0 (conj(P[m/2 - n])).
      auto prod = [&](int i, double& pr, double& pi) {
        const double a = xr[2 * i], b = xr[2 * i + 1], c = kr[2 * i], e = kr[2 * i + 1];
        pr = a * c - b * e;
        pi = a * e + b * c;
      };
      double pr0, pi0, pr1, pi1;
      prod(0, pr0, pi0);
      prod(half, pr1, pi1);
      fr[0] = pr0 + pr1;
      fr[1] = pi0 + pi1;
#if defined(__SSE2__)
      const __m128d conjugate = _mm_set_pd(-0.0, 0.0);  // flips the sign of the imaginary lane
      for (int n = 1; n <= md / 2; ++n) {
        const int j = half - n;
        const __m128d pn = complexProduct(xr + 2 * n, kr + 2 * n);
        const __m128d pj = complexProduct(xr + 2 * j, kr + 2 * j);
        _mm_store_pd(fr + 2 * n, _mm_add_pd(pn, _mm_xor_pd(pj, conjugate)));
      }
#else
      for (int n = 1; n <= md / 2; ++n) {
        const int j = half - n;
        const double a = xr[2 * n], b = xr[2 * n + 1], c = kr[2 * n], e = kr[2 * n + 1];
        const double a1 = xr[2 * j], b1 = xr[2 * j + 1], c1 = kr[2 * j], e1 = kr[2 * j + 1];
        fr[2 * n] = (a * c - b * e) + (a1 * c1 - b1 * e1);
        fr[2 * n + 1] = (a * e + b * c) - (a1 * e1 + b1 * c1);
      }
#endif
    } else {
      for (int n = 0; n <= md / 2; ++n) {
        double zr = 0.0, zi = 0.0;
        for (int l = 0; l < d; ++l) {
          const int idx = n + l * md;
          const int src = idx <= half ? idx : m - idx;
          const double a = xr[2 * src], b = xr[2 * src + 1], c = kr[2 * src], e = kr[2 * src + 1];
          const double pr = a * c - b * e, pi = a * e + b * c;
          zr += pr;
          zi += idx <= half ? pi : -pi;
        }
        fr[2 * n] = zr;
        fr[2 * n + 1] = zi;
      }
    }
    folded.inverse(fold.data(), out.data());
    std::copy(out.data() + first, out.data() + first + count, dst);
  }
};

namespace {
bool fiveSmooth(int v) {
  for (int f : {2, 3, 5})
    while (v % f == 0) v /= f;
  return v == 1;
}
}  // namespace

std::unique_ptr<StreamingDeconvolver::FftEngine> StreamingDeconvolver::makeEngine(double factor, bool powerOfTwo,
                                                                                bool preparedTail) const {
  const CalibrationParams& p = calibration_->params();
  const int n = p.nkern, d = p.nshift;
  // m = d md >= factor n with md a power of two (the full blocks) or 2^a 3^b 5^c (small blocks:
  // FFTW is fast on those sizes too), so that the folded inverse has a size FFTW does well.
  const auto target = static_cast<std::int64_t>(std::ceil(factor * n));
  int md = 1;
  if (powerOfTwo) {
    while (static_cast<std::int64_t>(md) * d < target) md *= 2;
  } else {
    md = static_cast<int>((target + d - 1) / d);
    while (!fiveSmooth(md) || (md * d) % 2 != 0) ++md;
  }
  auto e = std::make_unique<FftEngine>(md * d, d, options_.effort);
  e->windows = std::min((e->m - n) / d + 1, e->md);
  if (preparedTail) {
    // W windows whose new samples reach only the kernels' last d (W + 1) taps, with room in m for
    // those taps and up to d W new samples (computePreparedBlock), and W within the small engine
    // that computes the prepared part.
    e->windows = std::min((e->md - 1) / 2, smallFft_->windows);
    e->taps = d * (e->windows + 1);
    STAFF_ASSERT(e->windows >= 1 && e->taps <= n, "a prepared engine smaller than the kernel");
  }
  const KernelSet& ks = calibration_->kernels();
  // The kernel, or its last taps (the part that the newest samples of a prepared block reach).
  auto cut = [&e](const std::vector<double>& k) {
    return e->taps == 0 ? k : std::vector<double>(k.end() - e->taps, k.end());
  };
  e->gSpec.resize(static_cast<std::size_t>(3 * d));
  e->gSum.assign(static_cast<std::size_t>(3 * d), 0.0);
  for (int c = 0; c < 3; ++c) {
    for (int q = 0; q < d; ++q) {
      const auto& g = ks.components[c].kernels[q];
      e->kernelSpectrum(cut(g), e->gSpec[c * d + q]);
      for (double v : g) e->gSum[c * d + q] += v;
    }
  }
  // The fit's weight u (the window w, or the fit window's own gaussian): the moments and Gram
  // entries are correlations with it.
  e->kernelSpectrum(cut(ks.fitWeight), e->wSpec);
  for (double v : ks.fitWeight) e->wSum += v;
  e->seq.emplace_back(static_cast<std::size_t>(e->m / 2 + 1));
  return e;
}

StreamingDeconvolver::StreamingDeconvolver(std::shared_ptr<const Calibration> calibration,
                                           const DeconvolverOptions& options)
    : calibration_(std::move(calibration)), options_(options) {
  STAFF_ASSERT(calibration_ != nullptr, "a calibration");
  const CalibrationParams& p = calibration_->params();
  nb_ = p.fit == FitModel::kSpinTone ? 3 : (p.fit == FitModel::kMean ? 1 : 0);
  const int n = p.nkern, d = p.nshift;
  if (options_.method != DeconvolverMethod::kDirect) {
    STAFF_ASSERT(options_.fftSizeFactor >= 2 && options_.fftSizeFactor <= 16, "fftSizeFactor 2..16");
    STAFF_ASSERT(options_.smallBlockFftSizeFactor == 0.0 ||
                     (options_.smallBlockFftSizeFactor > 1.0 && options_.smallBlockFftSizeFactor <= 16.0),
                 "smallBlockFftSizeFactor 0 or in (1, 16]");
    STAFF_ASSERT(options_.preparedBlockFftSizeFactor >= 0.0 && options_.preparedBlockFftSizeFactor <= 1.0,
                 "preparedBlockFftSizeFactor 0 or in (0, 1]");
    fft_ = makeEngine(options_.fftSizeFactor, true);
    blockWindows_ = fft_->windows;
    // The small engine only where small blocks are made: kLow (a replay or batch deconvolver in
    // kThroughput computes full blocks, and planning a 5-smooth size with FFTW_MEASURE takes about a
    // second). setLatency(kLow) builds it later if needed.
    if (options_.latency == DeconvolverLatency::kLow) buildSmallEngine();
  } else {
    blockWindows_ = std::max(1, n / d);
  }
  if (p.toneTracking != ToneTracking::kOff || p.toneChangeFlagNt > 0.0)
    tracker_ = std::make_unique<SpinToneTracker>(*calibration_);
  values_ = std::make_unique<WindowValues>();
  values_->d = d;
  values_->v.assign(static_cast<std::size_t>(blockRows(d)), 0.0);
  if (options_.method == DeconvolverMethod::kAuto) {
    directThreshold_ = options_.directThreshold > 0 ? options_.directThreshold : costModelThreshold();
  }
  reset();
  reserveHistory();
}

StreamingDeconvolver::~StreamingDeconvolver() = default;

std::int64_t StreamingDeconvolver::pruneThreshold() const {
  // Prune once this many samples are no longer needed: each prune moves the kept history (at most
  // about one FFT size m), so a threshold of m/2 costs about two sample moves per sample and keeps
  // the history below 1.5 m + a packet (it was 65536 + m, 7 MiB at CAA HBR: docs/performance.md).
  return std::max<std::int64_t>(4096, fft_ ? fft_->m / 2 : 2 * calibration_->params().nkern);
}

void StreamingDeconvolver::reserveHistory() {
  // The largest history between prunes: the threshold, the kept part (Nkern plus at most a block
  // of pending windows: the FFT size) and the newest packet (at most 4096 samples, ICD 4).
  // Reserved once so that growth never doubles a vector past it.
  const std::int64_t span = fft_ ? fft_->m + calibration_->params().nshift : 2 * calibration_->params().nkern;
  const auto n = static_cast<std::size_t>(pruneThreshold() + span + 4096);
  for (auto& v : volts_) v.reserve(n);
  cos_.reserve(n);
  sin_.reserve(n);
  valid_.reserve(n);
  period_.reserve(n);
  phase_.reserve(n);
  flags_.reserve(n);
  validPrefix_.reserve(n + 1);
  phasedPrefix_.reserve(n + 1);
  badPrefix_.reserve(n + 1);
}

void StreamingDeconvolver::buildSmallEngine() {
  if (smallFft_ || !fft_ || !(options_.smallBlockFftSizeFactor > 0.0) ||
      options_.smallBlockFftSizeFactor >= options_.fftSizeFactor)
    return;
  smallFft_ = makeEngine(options_.smallBlockFftSizeFactor, false);
  if (smallFft_->m == fft_->m) {
    smallFft_.reset();
    return;
  }
  // The new-sample engines, largest first: one packet size costs about what its FFT size needs.
  const CalibrationParams& p = calibration_->params();
  // At most four (0.5 to 0.0625 Nkern by default: 1000- to 126-sample packets at CAA HBR).
  for (double f = options_.preparedBlockFftSizeFactor;
       f > 0.0 && f * p.nkern >= 16.0 * p.nshift && preparedFft_.size() < 4; f /= 2) {
    auto e = makeEngine(f, false, true);
    if (!preparedFft_.empty() && e->m >= preparedFft_.back()->m) break;
    preparedFft_.push_back(std::move(e));
  }
}

void StreamingDeconvolver::setLatency(DeconvolverLatency latency) {
  options_.latency = latency;
  if (latency == DeconvolverLatency::kLow) buildSmallEngine();
}

int StreamingDeconvolver::costModelThreshold() const {
  // Crossover of the kAuto choice from a cost model of the two primitives, in the time of one
  // multiply-add of a dot product ("tap"): a dot product of length Nkern costs Nkern taps, an FFT of
  // size m costs kFftTapsPerPointLog2 m log2 m. A pure function of the configuration, so that the
  // output bits never depend on machine load (issue 17; it was a wall-clock measurement, which
  // gave thresholds of 1 to 6 windows for the same configuration from run to run here).
  // kFftTapsPerPointLog2 was measured once on the development machine: an FFTW_MEASURE real
  // transform against the dot product loop, at m = 1280 and 5120 (0.24 and 0.19; the old code's
  // own measurement, docs/performance.md "Direct or FFT").
  constexpr double kFftTapsPerPointLog2 = 0.22;
  const CalibrationParams& p = calibration_->params();
  const FftEngine& small = smallFft_ ? *smallFft_ : *fft_;  // the engine of the blocks it decides on
  const double m = static_cast<double>(small.m);
  const double tDot = static_cast<double>(p.nkern);
  const double tFft = kFftTapsPerPointLog2 * m * std::log2(m);
  const int d = p.nshift;
  const bool windowWeights = p.fitWeights == FitWeights::kWindow;
  const double fitSeqs = windowWeights ? 3.0 * nb_ + nb_ * (nb_ + 1) / 2.0 : 0.0;
  const double dotsPerWindow = 3.0 * d * (1 + nb_) + fitSeqs;
  const double seqs = 3 + nb_ + fitSeqs;
  const double inverses = 3.0 * (1 + nb_) + fitSeqs / d;
  const double blockCost = (seqs + inverses) * tFft * 1.3;  // 1.3: products, folds and fills
  return std::max(1, static_cast<int>(std::ceil(blockCost / (dotsPerWindow * tDot))));
}

void StreamingDeconvolver::reset() {
  base_ = 0;
  length_ = 0;
  nextWindow_ = 0;
  for (auto& v : volts_) v.clear();
  cos_.clear();
  sin_.clear();
  valid_.clear();
  period_.clear();
  phase_.clear();
  flags_.clear();
  validPrefix_.assign(1, 0);
  phasedPrefix_.assign(1, 0);
  badPrefix_.assign(1, 0);
  slideK_ = kNoSlide;
  preparedValid_ = false;
  if (tracker_) tracker_->reset();
}

std::int64_t StreamingDeconvolver::countIn(const std::vector<std::int64_t>& prefix, std::int64_t a,
                                           std::int64_t b) const {
  a = std::clamp<std::int64_t>(a, 0, length_);
  b = std::clamp<std::int64_t>(b, 0, length_);
  if (b <= a) return 0;
  STAFF_ASSERT(a >= base_, "history pruned too early");
  return prefix[at(b)] - prefix[at(a)];
}

std::int64_t StreamingDeconvolver::completeWindows(bool final) const {
  const CalibrationParams& p = calibration_->params();
  if (final) return (length_ + p.nshift - 1) / p.nshift;
  const std::int64_t num = length_ - p.nkern + p.firstKept();
  return num < 0 ? 0 : num / p.nshift + 1;
}

std::int64_t StreamingDeconvolver::completeSamples(std::int64_t length) const {
  const CalibrationParams& p = calibration_->params();
  const std::int64_t num = length - p.nkern + p.firstKept();
  const std::int64_t windows = num < 0 ? 0 : num / p.nshift + 1;
  return std::min(length, windows * p.nshift);
}

DeconvolverStatus StreamingDeconvolver::process(std::span<const CalInputSample> in,
                                                std::vector<CalOutputSample>& out) {
  DeconvolverStatus st;
  for (const CalInputSample& s : in) {
    for (int c = 0; c < 3; ++c) volts_[c].push_back(s.volts[c]);
    const bool hasPhase = std::isfinite(s.fitPhaseRad);
    double sn = 0.0, cs = 0.0;
    if (hasPhase) {
      cs = std::cos(s.fitPhaseRad);  // one sincos call (GCC merges the pair)
      sn = std::sin(s.fitPhaseRad);
    }
    cos_.push_back(cs);
    sin_.push_back(sn);
    const bool bad = (s.flags & core::kBadInputMask) != 0;
    valid_.push_back(bad ? 0.0 : 1.0);
    period_.push_back(s.spinPeriodS);
    phase_.push_back(s.fitPhaseRad);
    flags_.push_back(s.flags);
    validPrefix_.push_back(validPrefix_.back() + (bad ? 0 : 1));
    phasedPrefix_.push_back(phasedPrefix_.back() + (!bad && hasPhase ? 1 : 0));
    badPrefix_.push_back(badPrefix_.back() + (bad ? 1 : 0));
  }
  length_ += static_cast<std::int64_t>(in.size());
  st.consumed = in.size();
  run(false, out, st);
  return st;
}

DeconvolverStatus StreamingDeconvolver::flush(std::vector<CalOutputSample>& out) {
  DeconvolverStatus st;
  run(true, out, st);
  reset();
  return st;
}

void StreamingDeconvolver::run(bool final, std::vector<CalOutputSample>& out, DeconvolverStatus& st) {
  std::size_t before = out.size();
  const std::int64_t end = completeWindows(final);
  WindowValues& wv = *values_;
  while (nextWindow_ < end) {
    const std::int64_t avail = end - nextWindow_;
    const bool useFft = fft_ && (options_.method == DeconvolverMethod::kFft ||
                                 (options_.method == DeconvolverMethod::kAuto && avail >= directThreshold_));
    if (!final && options_.latency == DeconvolverLatency::kThroughput && fft_ && avail < blockWindows_) break;
    if (useFft) {
      const int count = static_cast<int>(std::min<std::int64_t>(avail, blockWindows_));
      if (!computePreparedBlock(nextWindow_, count)) computeBlock(nextWindow_, count);
      for (int w = 0; w < count; ++w) {
        loadWindow(w, wv);
        emit(nextWindow_ + w, wv, final, out);
        if (sink_ && out.size() >= chunkSamples_) {
          st.produced += out.size() - before;
          sink_(out);
          STAFF_ASSERT(out.empty(), "the output sink consumes the samples");
          before = 0;
        }
      }
      nextWindow_ += count;
    } else {
      computeDirect(nextWindow_, wv);
      emit(nextWindow_, wv, final, out);
      ++nextWindow_;
    }
  }
  st.produced += out.size() - before;
  prune();
}

void StreamingDeconvolver::prune() {
  // Keep from one window before the next window's start (the sliding sums subtract it).
  const std::int64_t keep = std::max<std::int64_t>(0, calibration_->windowStart(nextWindow_) - calibration_->params().nshift);
  const std::int64_t drop = keep - base_;
  if (drop < pruneThreshold()) return;
  auto cut = [drop](auto& v) { v.erase(v.begin(), v.begin() + drop); };
  for (auto& v : volts_) cut(v);
  cut(cos_);
  cut(sin_);
  cut(valid_);
  cut(period_);
  cut(phase_);
  cut(flags_);
  cut(validPrefix_);
  cut(phasedPrefix_);
  cut(badPrefix_);
  base_ = keep;
}

void StreamingDeconvolver::computeDirect(std::int64_t k, WindowValues& wv) const {
  const CalibrationParams& p = calibration_->params();
  const KernelSet& ks = calibration_->kernels();
  const int n = p.nkern, d = p.nshift;
  const std::int64_t s = calibration_->windowStart(k);
  const int j0 = static_cast<int>(std::max<std::int64_t>(0, -s));
  const int j1 = static_cast<int>(std::min<std::int64_t>(n, length_ - s));
  std::fill(wv.v.begin(), wv.v.end(), 0.0);
  wv.sums = WindowSums{};
  const bool windowWeights = p.fitWeights == FitWeights::kWindow;
  for (int j = j0; j < j1; ++j) {
    const std::size_t i = at(s + j);
    const double cs = cos_[i], sn = sin_[i];
    for (int c = 0; c < 3; ++c) {
      const double v = volts_[c][i];
      for (int q = 0; q < d; ++q) {
        const double g = ks.components[c].kernels[q][j];
        const int cq = c * d + q;
        wv.a(cq) += g * v;
        if (nb_ >= 1) wv.p(cq, 0) += g;
        if (nb_ == 3) {
          wv.p(cq, 1) += g * cs;
          wv.p(cq, 2) += g * sn;
        }
      }
    }
    if (nb_ > 0 && valid_[i] != 0.0) {
      const double u = windowWeights ? ks.fitWeight[j] : 1.0;
      const Eigen::Vector3d b(1.0, cs, sn);
      if (nb_ == 3) {
        wv.sums.gram += u * b * b.transpose();
        for (int c = 0; c < 3; ++c) wv.sums.moments[c] += (u * volts_[c][i]) * b;
      } else {
        wv.sums.gram(0, 0) += u;
        for (int c = 0; c < 3; ++c) wv.sums.moments[c](0) += u * volts_[c][i];
      }
    }
  }
  wv.sums.validCount = countIn(validPrefix_, s, s + n);
  wv.sums.phaseCount = countIn(phasedPrefix_, s, s + n);
}

void StreamingDeconvolver::uniformSums(std::int64_t k, WindowValues& wv) {
  // Sliding sums of the uniform-weight fit, re-anchored (recomputed exactly) every Nkern/Nshift
  // windows so that rounding never accumulates over long segments.
  const CalibrationParams& p = calibration_->params();
  const int n = p.nkern, d = p.nshift;
  auto add = [&](std::int64_t i, double sign) {
    if (i < 0 || i >= length_) return;
    const std::size_t x = at(i);
    if (valid_[x] == 0.0) return;
    const Eigen::Vector3d b(1.0, cos_[x], sin_[x]);
    if (nb_ == 3) {
      slideGram_ += sign * (b * b.transpose());
      for (int c = 0; c < 3; ++c) slideMoments_[c] += (sign * volts_[c][x]) * b;
    } else {
      slideGram_(0, 0) += sign;
      for (int c = 0; c < 3; ++c) slideMoments_[c](0) += sign * volts_[c][x];
    }
  };
  const std::int64_t s = calibration_->windowStart(k);
  const std::int64_t reanchorEvery = std::max(1, n / d);
  if (slideK_ != k - 1 || k - slideAnchor_ >= reanchorEvery) {
    slideGram_.setZero();
    for (auto& m : slideMoments_) m.setZero();
    for (std::int64_t i = s; i < s + n; ++i) add(i, 1.0);
    slideAnchor_ = k;
  } else {
    const std::int64_t sp = calibration_->windowStart(k - 1);
    for (std::int64_t i = sp; i < s; ++i) add(i, -1.0);
    for (std::int64_t i = sp + n; i < s + n; ++i) add(i, 1.0);
  }
  slideK_ = k;
  wv.sums.gram = slideGram_;
  wv.sums.moments = slideMoments_;
  wv.sums.validCount = countIn(validPrefix_, s, s + n);
  wv.sums.phaseCount = countIn(phasedPrefix_, s, s + n);
}

namespace {

// The per-sample sequences of the history that a block correlates (indices as StreamingDeconvolver::at).
struct BlockSequences {
  std::array<const double*, 3> volts;
  const double* cos;
  const double* sin;
  const double* valid;
};

BlockSequences blockSequences(const std::array<std::vector<double>, 3>& volts, const std::vector<double>& cs,
                              const std::vector<double>& sn, const std::vector<double>& valid) {
  return BlockSequences{{volts[0].data(), volts[1].data(), volts[2].data()}, cs.data(), sn.data(), valid.data()};
}

// Every correlation of an overlap-save block, in one order for full, prepared and new-sample blocks:
// transform(f) fills the engine's time buffer with f(i) over the block's samples and transforms it
// into the spectrum slot; corr(kernel spectrum, row) correlates the slot with a kernel into one
// result row. Each sequence is transformed once and all its correlations are taken before the
// next: one m/2+1 spectrum per engine instead of 21 (2.6 MiB less per CAA HBR deconvolver).
// interior: every sample the block reads is in the segment, valid and phased; then the masked
// sequences equal the plain ones and the correlations with a constant 1 are kernel sums (filled in
// by loadWindow).
template <class Engine, class Transform, class Corr>
void forEachBlockCorrelation(const Engine& e, const BlockSequences& s, int nb, int d, bool fitSums, bool interior,
                             Transform&& transform, Corr&& corr) {
  // Volts: the a correlations with the g kernels; interior, also the moments on b = 1 (fit weight
  // u).
  for (int c = 0; c < 3; ++c) {
    const double* v = s.volts[c];
    transform([v](std::size_t i) { return v[i]; });
    for (int q = 0; q < d; ++q) corr(e.gSpec[c * d + q], rowA(c * d + q));
    if (fitSums && interior) corr(e.wSpec, rowM(d, c, 0));
  }
  if (nb > 0) {
    // p: inseg (general) or the kernel sums (interior); inseg cos and inseg sin (or cos, sin),
    // which in the interior also give the Gram entries (0, 1) and (0, 2).
    if (!interior) {
      transform([](std::size_t) { return 1.0; });
      for (int cq = 0; cq < 3 * d; ++cq) corr(e.gSpec[cq], rowP(d, cq, 0));
    }
    if (nb == 3) {
      for (int b = 1; b <= 2; ++b) {
        const double* x = b == 1 ? s.cos : s.sin;
        transform([x](std::size_t i) { return x[i]; });
        for (int cq = 0; cq < 3 * d; ++cq) corr(e.gSpec[cq], rowP(d, cq, b));
        if (fitSums && interior) corr(e.wSpec, rowG(d, 0, b));
      }
    }
  }
  if (!fitSums) return;
  const double* m = s.valid;
  const double* cs = s.cos;
  const double* sn = s.sin;
  // Moments: valid * v_c * b_b (done above for b = 0 in the interior).
  for (int b = 0; b < nb; ++b) {
    for (int c = 0; c < 3; ++c) {
      if (interior && b == 0) continue;
      const double* v = s.volts[c];
      if (b == 0) {
        transform([m, v](std::size_t i) { return m[i] * v[i]; });
      } else if (b == 1) {
        transform([m, v, cs](std::size_t i) { return m[i] * v[i] * cs[i]; });
      } else {
        transform([m, v, sn](std::size_t i) { return m[i] * v[i] * sn[i]; });
      }
      corr(e.wSpec, rowM(d, c, b));
    }
  }
  // Gram: valid * {1, cos, sin, cc, cs, ss} (interior: (0, 0) is sum w, (0, 1) and (0, 2) above).
  struct Entry { int r, col; };
  const Entry entries[6] = {{0, 0}, {0, 1}, {0, 2}, {1, 1}, {1, 2}, {2, 2}};
  for (const Entry& en : entries) {
    if (en.r >= nb || en.col >= nb) continue;
    if (interior && en.r == 0) continue;
    // Interior: valid = 1 and cos^2 + sin^2 = 1, so (2, 2) is sum w - (1, 1) (one transform and
    // one inverse fewer; the two differ by rounding only).
    if (interior && en.r == 2 && en.col == 2) continue;
    transform([en, m, cs, sn](std::size_t i) {
      const double bb[3] = {1.0, cs[i], sn[i]};
      return m[i] * bb[en.r] * bb[en.col];
    });
    corr(e.wSpec, rowG(d, en.r, en.col));
  }
}

// Fills e.time[offset ..] with f(i) for history indices i in [from, to), zeros elsewhere, and
// transforms it into the engine's spectrum slot.
template <class Engine, class F>
void fillAndTransform(Engine& e, std::size_t from, std::size_t to, std::size_t offset, F&& f) {
  double* t = e.time.data();
  std::fill(t, t + offset, 0.0);
  double* dst = t + offset;
  for (std::size_t i = from; i < to; ++i) *dst++ = f(i);
  std::fill(dst, t + e.m, 0.0);
  e.full.forward(t, e.seq[0].data());
}

// The first row of a block's results in `buf`, grown (once) to hold every row `rowLength` apart.
double* blockRowsIn(std::vector<double>& buf, int d, std::size_t rowLength) {
  const std::size_t size = static_cast<std::size_t>(blockRows(d)) * rowLength;
  if (buf.size() < size) buf.assign(size, 0.0);
  return buf.data();
}

}  // namespace

void StreamingDeconvolver::computeBlock(std::int64_t k0, int count) {
  // The smaller engine when the windows fit in it (a live packet's few hundred), else the larger.
  blockEngine_ = smallFft_ && count <= smallFft_->windows ? smallFft_.get() : fft_.get();
  FftEngine& e = *blockEngine_;
  const CalibrationParams& p = calibration_->params();
  const int n = p.nkern, d = p.nshift;
  const std::int64_t sa = calibration_->windowStart(k0);
  const std::int64_t span = static_cast<std::int64_t>(count - 1) * d + n;  // samples the block reads
  const bool fitSums = nb_ > 0 && p.fitWeights == FitWeights::kWindow;
  const bool interior = sa >= 0 && sa + span <= length_ && countIn(badPrefix_, sa, sa + span) == 0 &&
                        (nb_ < 3 || countIn(phasedPrefix_, sa, sa + span) == span);
  blockK0_ = k0;
  blockInterior_ = interior;
  const std::size_t rowLength = rowStride(e.windows);
  double* rows = blockRowsIn(block_, d, rowLength);
  // The block's samples, 0 outside the segment and past the span.
  const std::int64_t lo = std::max<std::int64_t>(sa, 0), hi = std::min<std::int64_t>(sa + span, length_);
  forEachBlockCorrelation(
      e, blockSequences(volts_, cos_, sin_, valid_), nb_, d, fitSums, interior,
      [&](auto&& f) { fillAndTransform(e, at(lo), at(hi), static_cast<std::size_t>(lo - sa), f); },
      [&](const AlignedBuffer<cd>& kernel, int r) {
        // Contiguous rows per quantity: the per-window scatter they replace was a third of the time.
        e.correlate(e.seq[0], kernel, count, rows + static_cast<std::size_t>(r) * rowLength);
      });
}

bool StreamingDeconvolver::prepareNextBlock() {
  if (preparedFft_.empty() || options_.latency != DeconvolverLatency::kLow) return false;
  if (preparedValid_ && preparedK0_ == nextWindow_ && preparedLength_ == length_) return true;
  preparedValid_ = false;
  FftEngine& e = *smallFft_;
  const CalibrationParams& p = calibration_->params();
  const int n = p.nkern, d = p.nshift;
  const std::int64_t k0 = nextWindow_;
  const std::int64_t sa = calibration_->windowStart(k0);
  // The state after a kLow call: window k0 is the first incomplete one (its start is at most Nshift
  // samples short of a complete window), and every sample it has is valid and phased. Then the
  // next packet's samples reach only the kernels' last taps for the prepared windows.
  const std::int64_t have = length_ - sa;
  if (sa < 0 || have < n - d || have >= n || countIn(badPrefix_, sa, length_) != 0 ||
      (nb_ == 3 && countIn(phasedPrefix_, sa, length_) != have))
    return false;
  const int count = preparedFft_.front()->windows;
  const std::size_t rowLength = rowStride(e.windows);
  double* rows = blockRowsIn(prepared_, d, rowLength);
  const bool fitSums = nb_ > 0 && p.fitWeights == FitWeights::kWindow;
  // The rows of an interior block (the new samples must be valid and phased too for it to be used),
  // from the samples received so far: the block's later samples are zeros here.
  forEachBlockCorrelation(
      e, blockSequences(volts_, cos_, sin_, valid_), nb_, d, fitSums, true,
      [&](auto&& f) { fillAndTransform(e, at(sa), at(length_), 0, f); },
      [&](const AlignedBuffer<cd>& kernel, int r) {
        e.correlate(e.seq[0], kernel, count, rows + static_cast<std::size_t>(r) * rowLength);
      });
  preparedValid_ = true;
  preparedK0_ = k0;
  preparedLength_ = length_;
  return true;
}

bool StreamingDeconvolver::computePreparedBlock(std::int64_t k0, int count) {
  if (!preparedValid_ || preparedK0_ != k0 || count > preparedFft_.front()->windows) return false;
  const CalibrationParams& p = calibration_->params();
  const int n = p.nkern, d = p.nshift;
  const std::int64_t sa = calibration_->windowStart(k0);
  const std::int64_t end = sa + static_cast<std::int64_t>(count - 1) * d + n;  // past the block's samples
  const std::int64_t l0 = preparedLength_;
  // The new samples [l0, end) must be valid and phased (the prepared rows are interior ones).
  if (end > length_ || end <= l0 || countIn(badPrefix_, l0, end) != 0 ||
      (nb_ == 3 && countIn(phasedPrefix_, l0, end) != end - l0))
    return false;
  // Window k0 + w reads kernel tap j = i - sa - d w of new sample i, tap t0 - d w + (i - l0) of the
  // kept tail KT (the last e.taps taps). With the new samples placed at phi = t0 mod d in the time
  // buffer (zeros elsewhere), the engine's correlation of that buffer with KT at lag r is window
  // k0 + w's new part for r = md - (t0 - phi) / d + w: every lag the block needs is a multiple of d,
  // the taps before the tail are never reached (t0 >= d count), and nothing wraps around m.
  const std::int64_t fresh = end - l0;
  auto fits = [&](const FftEngine& c) {
    const std::int64_t t = (l0 - sa) - n + c.taps;
    return count <= c.windows && t >= static_cast<std::int64_t>(d) * count && t < c.taps && t + fresh <= c.m;
  };
  // The smallest engine that holds the block.
  auto it = std::find_if(preparedFft_.rbegin(), preparedFft_.rend(), [&](const auto& c) { return fits(*c); });
  if (it == preparedFft_.rend()) return false;
  FftEngine& e = **it;
  const std::int64_t t0 = (l0 - sa) - n + e.taps;
  const std::int64_t phi = t0 % d;
  const int first = e.md - static_cast<int>((t0 - phi) / d);
  const std::size_t rowLength = rowStride(smallFft_->windows);
  double* rows = blockRowsIn(block_, d, rowLength);
  const double* old = prepared_.data();
  const bool fitSums = nb_ > 0 && p.fitWeights == FitWeights::kWindow;
  forEachBlockCorrelation(
      e, blockSequences(volts_, cos_, sin_, valid_), nb_, d, fitSums, true,
      [&](auto&& f) { fillAndTransform(e, at(l0), at(end), static_cast<std::size_t>(phi), f); },
      [&](const AlignedBuffer<cd>& kernel, int r) {
        double* dst = rows + static_cast<std::size_t>(r) * rowLength;
        const double* prior = old + static_cast<std::size_t>(r) * rowLength;
        e.correlate(e.seq[0], kernel, first, count, dst);
        for (int w = 0; w < count; ++w) dst[w] += prior[w];
      });
  // loadWindow reads the rows with the small engine's stride and kernel sums.
  blockEngine_ = smallFft_.get();
  blockK0_ = k0;
  blockInterior_ = true;
  preparedValid_ = false;
  ++preparedBlocks_;
  return true;
}

void StreamingDeconvolver::loadWindow(int w, WindowValues& wv) {
  const FftEngine& e = *blockEngine_;
  const CalibrationParams& p = calibration_->params();
  const int n = p.nkern, d = p.nshift;
  const bool windowSums = nb_ > 0 && p.fitWeights == FitWeights::kWindow;
  // One strided gather of the a and p rows, which emit reads from wv (rows the block did not write
  // are overwritten below or not read); the fit sums are read from their rows directly: read back
  // from wv right after the gather's 8-byte stores, they stalled on store forwarding (perf).
  const int rows = nb_ == 0 ? 3 * d : 12 * d;
  const std::size_t stride = rowStride(e.windows);
  const double* src = block_.data() + w;
  auto row = [src, stride](int r) { return src[static_cast<std::size_t>(r) * stride]; };
  double* dst = wv.v.data();
  for (int r = 0; r < rows; ++r) dst[r] = row(r);
  if (nb_ >= 1 && blockInterior_)
    for (int cq = 0; cq < 3 * d; ++cq) wv.p(cq, 0) = e.gSum[cq];
  const std::int64_t k = blockK0_ + w;
  if (windowSums) {
    auto& g = wv.sums.gram;
    const double g00 = blockInterior_ ? e.wSum : row(rowG(d, 0, 0));
    if (nb_ == 3) {
      for (int c = 0; c < 3; ++c)
        wv.sums.moments[c] = Eigen::Vector3d(row(rowM(d, c, 0)), row(rowM(d, c, 1)), row(rowM(d, c, 2)));
      const double g01 = row(rowG(d, 0, 1)), g02 = row(rowG(d, 0, 2)), g11 = row(rowG(d, 1, 1)),
                   g12 = row(rowG(d, 1, 2)), g22 = blockInterior_ ? e.wSum - g11 : row(rowG(d, 2, 2));
      g << g00, g01, g02, g01, g11, g12, g02, g12, g22;
    } else {  // the mean alone
      for (int c = 0; c < 3; ++c) wv.sums.moments[c] = Eigen::Vector3d(row(rowM(d, c, 0)), 0.0, 0.0);
      g.setZero();
      g(0, 0) = g00;
    }
    if (blockInterior_) {  // every sample of the block is valid and phased
      wv.sums.validCount = n;
      wv.sums.phaseCount = n;
    } else {
      const std::int64_t s = calibration_->windowStart(k);
      wv.sums.validCount = countIn(validPrefix_, s, s + n);
      wv.sums.phaseCount = countIn(phasedPrefix_, s, s + n);
    }
  } else if (nb_ > 0) {
    uniformSums(k, wv);
  } else {
    wv.sums = WindowSums{};
  }
}

void StreamingDeconvolver::emit(std::int64_t k, const WindowValues& wv, bool final,
                                std::vector<CalOutputSample>& out) {
  (void)final;
  const CalibrationParams& p = calibration_->params();
  const int n = p.nkern, d = p.nshift;
  const std::int64_t s = calibration_->windowStart(k);
  const std::int64_t centre = std::clamp<std::int64_t>(s + n / 2, 0, length_ - 1);
  const double period = period_[at(centre)];
  const WindowFit fit = solveWindowFit(wv.sums, p.fit, period, calibration_->sampleRateHz());
  if (fit.spinFitted && !(period == alphaPeriod_)) {  // alpha at the spin frequency, per period value
    for (int c = 0; c < 3; ++c) alphaAtSpin_[c] = calibration_->alpha(c, 1.0 / period);
    alphaPeriod_ = period;
  }
  SpinToneTracker::Window tracked;
  if (tracker_) tracked = tracker_->push(k, fit, period);
  const bool tracking = p.toneTracking != ToneTracking::kOff;
  const auto tone =
      tracking ? tracker_->toneNt(fit, tracked, period) : Calibration::spinTone(fit, alphaAtSpin_);
  const bool toneTerms = tracking && tracked.known;
  if (toneTerms) tracker_->outputTerms(tracked, period, toneTerms_);
  const bool edge = s < 0 || s + n > length_;
  const bool flagged = countIn(badPrefix_, s, s + n) > 0;
  const core::QualityFlags windowFlags = fit.flags | (edge ? core::kEdge : 0u) |
                                         (flagged ? core::kFlaggedInWindow : 0u) |
                                         (tracked.changing ? core::kSpinToneChanging : 0u);
  for (int q = 0; q < d; ++q) {
    const std::int64_t i = k * d + q;
    if (i >= length_) break;
    CalOutputSample& o = out.emplace_back();  // filled in place (a copy from the stack was 10 %)
    o.index = i;
    for (int c = 0; c < 3; ++c) {
      const int cq = c * d + q;
      double y = wv.a(cq);
      for (int b = 0; b < nb_; ++b) y -= fit.theta[c](b) * wv.p(cq, b);
      // The fit phase's cos and sin as the fit has them (where the phase is unknown no spin fit
      // is made and the terms are zero).
      if (toneTerms)
        y -= SpinToneTracker::outputTerm(toneTerms_[static_cast<std::size_t>(cq)], cos_[at(i)],
                                         sin_[at(i)]);
      o.bNt[c] = y;
    }
    o.toneNt = tone;
    o.fitPhaseRad = phase_[at(i)];
    o.flags = flags_[at(i)] | windowFlags;
  }
}

}  // namespace staff::calibration
