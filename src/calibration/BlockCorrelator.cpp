// The streaming deconvolver's FFT path: blocks of consecutive windows by overlap-save correlation.
#include "calibration/BlockCorrelator.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "calibration/Calibration.hpp"
#include "calibration/OverlapSaveCorrelator.hpp"
#include "calibration/SampleHistory.hpp"
#include "core/Error.hpp"

namespace staff::calibration {

using cd = std::complex<double>;

// One correlator with the conjugate spectra of every kernel at its size, and the block geometry.
struct BlockCorrelator::Engine {
  OverlapSaveCorrelator corr;
  int m = 0;        // FFT size
  int md = 0;       // m / Nshift
  int windows = 0;  // windows per block
  int taps = 0;     // 0: whole kernels; else their last `taps` taps (a prepared block's new part)
  std::vector<AlignedBuffer<cd>> gSpec;  // conj FFT of g_c^(q) / m, index c * D + q
  AlignedBuffer<cd> wSpec;               // conj FFT of the fit weight u (KernelSet::fitWeight) / m
  std::vector<double> gSum;              // sum_j g_c^(q)_j (correlation with a constant 1)
  double wSum = 0.0;                     // sum_j u_j

  Engine(int mIn, int d, FftEffort effort) : corr(mIn, d, effort), m(mIn), md(mIn / d) {}
};

namespace {
bool fiveSmooth(int v) {
  for (int f : {2, 3, 5})
    while (v % f == 0) v /= f;
  return v == 1;
}
}  // namespace

std::unique_ptr<BlockCorrelator::Engine> BlockCorrelator::makeEngine(double factor, bool powerOfTwo,
                                                                     bool preparedTail) const {
  const CalibrationParams& p = calibration_.params();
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
  auto e = std::make_unique<Engine>(md * d, d, options_.effort);
  e->windows = std::min((e->m - n) / d + 1, e->md);
  if (preparedTail) {
    // W windows whose new samples reach only the kernels' last d (W + 1) taps, with room in m for
    // those taps and up to d W new samples (computePrepared), and W within the small engine
    // that computes the prepared part.
    e->windows = std::min((e->md - 1) / 2, smallFft_->windows);
    e->taps = d * (e->windows + 1);
    STAFF_ASSERT(e->windows >= 1 && e->taps <= n, "a prepared engine smaller than the kernel");
  }
  const KernelSet& ks = calibration_.kernels();
  // The kernel, or its last taps (the part that the newest samples of a prepared block reach).
  auto cut = [&e](const std::vector<double>& k) {
    return e->taps == 0 ? k : std::vector<double>(k.end() - e->taps, k.end());
  };
  e->gSpec.resize(static_cast<std::size_t>(3 * d));
  e->gSum.assign(static_cast<std::size_t>(3 * d), 0.0);
  for (int c = 0; c < 3; ++c) {
    for (int q = 0; q < d; ++q) {
      const auto& g = ks.components[c].kernels[q];
      e->gSpec[static_cast<std::size_t>(c * d + q)] = e->corr.kernelSpectrum(cut(g));
      for (double v : g) e->gSum[static_cast<std::size_t>(c * d + q)] += v;
    }
  }
  // The fit's weight u (the window w, or the fit window's own gaussian): the moments and Gram
  // entries are correlations with it.
  e->wSpec = e->corr.kernelSpectrum(cut(ks.fitWeight));
  for (double v : ks.fitWeight) e->wSum += v;
  return e;
}

BlockCorrelator::BlockCorrelator(const Calibration& calibration, const DeconvolverOptions& options,
                                 int nb, bool withSmall)
    : calibration_(calibration),
      options_(options),
      nb_(nb),
      fitSums_(nb > 0 && calibration.params().fitWeights == FitWeights::kWindow) {
  STAFF_ASSERT(options_.method != DeconvolverMethod::kDirect, "an FFT method");
  fft_ = makeEngine(options_.fftSizeFactor, true);
  // The small engine only where small blocks are made: kLow (a replay or batch deconvolver in
  // kThroughput computes full blocks, and planning a 5-smooth size with FFTW_MEASURE takes about a
  // second). buildSmallEngines() builds it later if needed.
  if (withSmall) buildSmallEngines();
}

BlockCorrelator::~BlockCorrelator() = default;

int BlockCorrelator::blockWindows() const {
  return fft_->windows;
}
int BlockCorrelator::fftSize() const {
  return fft_->m;
}

void BlockCorrelator::buildSmallEngines() {
  if (smallFft_ || !(options_.smallBlockFftSizeFactor > 0.0) ||
      options_.smallBlockFftSizeFactor >= options_.fftSizeFactor)
    return;
  smallFft_ = makeEngine(options_.smallBlockFftSizeFactor, false);
  if (smallFft_->m == fft_->m) {
    smallFft_.reset();
    return;
  }
  // The new-sample engines, largest first: one packet size costs about what its FFT size needs.
  const CalibrationParams& p = calibration_.params();
  // At most four (0.5 to 0.0625 Nkern by default: 1000- to 126-sample packets at CAA HBR).
  for (double f = options_.preparedBlockFftSizeFactor;
       f > 0.0 && f * p.nkern >= 16.0 * p.nshift && preparedFft_.size() < 4; f /= 2) {
    auto e = makeEngine(f, false, true);
    if (!preparedFft_.empty() && e->m >= preparedFft_.back()->m) break;
    preparedFft_.push_back(std::move(e));
  }
}

int BlockCorrelator::costModelThreshold() const {
  // Crossover of the kAuto choice from a cost model of the two primitives, in the time of one
  // multiply-add of a dot product ("tap"): a dot product of length Nkern costs Nkern taps, an FFT
  // of size m costs kFftTapsPerPointLog2 m log2 m. A pure function of the configuration, so that
  // the output bits never depend on machine load (issue 17; it was a wall-clock measurement, which
  // gave thresholds of 1 to 6 windows for the same configuration from run to run here).
  // kFftTapsPerPointLog2 was measured once on the development machine: an FFTW_MEASURE real
  // transform against the dot product loop, at m = 1280 and 5120 (0.24 and 0.19; the old code's
  // own measurement, docs/performance.md "Direct or FFT").
  constexpr double kFftTapsPerPointLog2 = 0.22;
  const CalibrationParams& p = calibration_.params();
  const Engine& small = smallFft_ ? *smallFft_ : *fft_;  // the engine of the blocks it decides on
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

namespace {

// The per-sample sequences of the history that a block correlates (indices as SampleHistory::at).
struct BlockSequences {
  std::array<const double*, 3> volts;
  const double* cos;
  const double* sin;
  const double* valid;
};

BlockSequences blockSequences(const SampleHistory& h) {
  return BlockSequences{{h.volts(0).data(), h.volts(1).data(), h.volts(2).data()},
                        h.cosines().data(),
                        h.sines().data(),
                        h.valid().data()};
}

// Every correlation of an overlap-save block, in one order for full, prepared and new-sample
// blocks: transform(f) fills the engine's time buffer with f(i) over the block's samples and
// transforms it into the spectrum slot; corr(kernel spectrum, row) correlates the slot with a
// kernel into one result row. Each sequence is transformed once and all its correlations are taken
// before the next: one m/2+1 spectrum per engine instead of 21 (2.6 MiB less per CAA HBR
// deconvolver). interior: every sample the block reads is in the segment, valid and phased; then
// the masked sequences equal the plain ones and the correlations with a constant 1 are kernel sums
// (filled in by load). One list of every sequence and kernel pair, shared by the three block kinds
// so that they cannot disagree on the order (which fixes the output bits).
template <class Engine, class Transform, class Corr>
void forEachBlockCorrelation(const Engine& e, const BlockSequences& s, int nb, int d, bool fitSums,
                             bool interior, Transform&& transform, Corr&& corr) {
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
  struct Entry {
    int r, col;
  };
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

// Fills the correlator's time buffer from `offset` with f(i) for history indices i in [from, to),
// zeros elsewhere, and transforms it into the spectrum slot.
template <class F>
void fillAndTransform(OverlapSaveCorrelator& c, std::size_t from, std::size_t to,
                      std::size_t offset, F&& f) {
  double* t = c.time();
  std::fill(t, t + offset, 0.0);
  double* dst = t + offset;
  for (std::size_t i = from; i < to; ++i) *dst++ = f(i);
  std::fill(dst, t + c.size(), 0.0);
  c.transform();
}

// The first row of a block's results in `buf`, grown (once) to hold every row `rowLength` apart.
double* blockRowsIn(std::vector<double>& buf, int d, std::size_t rowLength) {
  const std::size_t size = static_cast<std::size_t>(blockRows(d)) * rowLength;
  if (buf.size() < size) buf.assign(size, 0.0);
  return buf.data();
}

}  // namespace

void BlockCorrelator::compute(const SampleHistory& h, std::int64_t k0, int count) {
  // The smaller engine when the windows fit in it (a live packet's few hundred), else the larger.
  Engine& e = smallFft_ && count <= smallFft_->windows ? *smallFft_ : *fft_;
  blockEngine_ = &e;
  const CalibrationParams& p = calibration_.params();
  const int n = p.nkern, d = p.nshift;
  const std::int64_t length = h.length();
  const std::int64_t sa = calibration_.windowStart(k0);
  const std::int64_t span =
      static_cast<std::int64_t>(count - 1) * d + n;  // samples the block reads
  const bool interior = sa >= 0 && sa + span <= length && h.badIn(sa, sa + span) == 0 &&
                        (nb_ < 3 || h.phasedIn(sa, sa + span) == span);
  blockK0_ = k0;
  blockInterior_ = interior;
  const std::size_t rowLength = rowStride(e.windows);
  double* rows = blockRowsIn(block_, d, rowLength);
  // The block's samples, 0 outside the segment and past the span.
  const std::int64_t lo = std::max<std::int64_t>(sa, 0),
                     hi = std::min<std::int64_t>(sa + span, length);
  forEachBlockCorrelation(
      e, blockSequences(h), nb_, d, fitSums_, interior,
      [&](auto&& f) {
        fillAndTransform(e.corr, h.at(lo), h.at(hi), static_cast<std::size_t>(lo - sa), f);
      },
      [&](const AlignedBuffer<cd>& kernel, int r) {
        // Contiguous rows per quantity: the per-window scatter they replace was a third of the
        // time.
        e.corr.correlate(e.corr.spectrum(), kernel, 0, count,
                         rows + static_cast<std::size_t>(r) * rowLength);
      });
}

bool BlockCorrelator::prepare(const SampleHistory& h, std::int64_t k0) {
  if (preparedFft_.empty()) return false;
  const std::int64_t length = h.length();
  if (preparedValid_ && preparedK0_ == k0 && preparedLength_ == length) return true;
  preparedValid_ = false;
  Engine& e = *smallFft_;
  const CalibrationParams& p = calibration_.params();
  const int n = p.nkern, d = p.nshift;
  const std::int64_t sa = calibration_.windowStart(k0);
  // The state after a kLow call: window k0 is the first incomplete one (its start is at most Nshift
  // samples short of a complete window), and every sample it has is valid and phased. Then the
  // next packet's samples reach only the kernels' last taps for the prepared windows.
  const std::int64_t have = length - sa;
  if (sa < 0 || have < n - d || have >= n || h.badIn(sa, length) != 0 ||
      (nb_ == 3 && h.phasedIn(sa, length) != have))
    return false;
  const int count = preparedFft_.front()->windows;
  const std::size_t rowLength = rowStride(e.windows);
  double* rows = blockRowsIn(prepared_, d, rowLength);
  // The rows of an interior block (the new samples must be valid and phased too for it to be used),
  // from the samples received so far: the block's later samples are zeros here.
  forEachBlockCorrelation(
      e, blockSequences(h), nb_, d, fitSums_, true,
      [&](auto&& f) { fillAndTransform(e.corr, h.at(sa), h.at(length), 0, f); },
      [&](const AlignedBuffer<cd>& kernel, int r) {
        e.corr.correlate(e.corr.spectrum(), kernel, 0, count,
                         rows + static_cast<std::size_t>(r) * rowLength);
      });
  preparedValid_ = true;
  preparedK0_ = k0;
  preparedLength_ = length;
  return true;
}

bool BlockCorrelator::computePrepared(const SampleHistory& h, std::int64_t k0, int count) {
  if (!preparedValid_ || preparedK0_ != k0 || count > preparedFft_.front()->windows) return false;
  const CalibrationParams& p = calibration_.params();
  const int n = p.nkern, d = p.nshift;
  const std::int64_t sa = calibration_.windowStart(k0);
  const std::int64_t end =
      sa + static_cast<std::int64_t>(count - 1) * d + n;  // past the block's samples
  const std::int64_t l0 = preparedLength_;
  // The new samples [l0, end) must be valid and phased (the prepared rows are interior ones).
  if (end > h.length() || end <= l0 || h.badIn(l0, end) != 0 ||
      (nb_ == 3 && h.phasedIn(l0, end) != end - l0))
    return false;
  // Window k0 + w reads kernel tap j = i - sa - d w of new sample i, tap t0 - d w + (i - l0) of the
  // kept tail KT (the last e.taps taps). With the new samples placed at phi = t0 mod d in the time
  // buffer (zeros elsewhere), the engine's correlation of that buffer with KT at lag r is window
  // k0 + w's new part for r = md - (t0 - phi) / d + w: every lag the block needs is a multiple of
  // d, the taps before the tail are never reached (t0 >= d count), and nothing wraps around m.
  const std::int64_t fresh = end - l0;
  auto fits = [&](const Engine& c) {
    const std::int64_t t = (l0 - sa) - n + c.taps;
    return count <= c.windows && t >= static_cast<std::int64_t>(d) * count && t < c.taps &&
           t + fresh <= c.m;
  };
  // The smallest engine that holds the block.
  auto it = std::find_if(preparedFft_.rbegin(), preparedFft_.rend(),
                         [&](const auto& c) { return fits(*c); });
  if (it == preparedFft_.rend()) return false;
  Engine& e = **it;
  const std::int64_t t0 = (l0 - sa) - n + e.taps;
  const std::int64_t phi = t0 % d;
  const int first = e.md - static_cast<int>((t0 - phi) / d);
  const std::size_t rowLength = rowStride(smallFft_->windows);
  double* rows = blockRowsIn(block_, d, rowLength);
  const double* old = prepared_.data();
  forEachBlockCorrelation(
      e, blockSequences(h), nb_, d, fitSums_, true,
      [&](auto&& f) {
        fillAndTransform(e.corr, h.at(l0), h.at(end), static_cast<std::size_t>(phi), f);
      },
      [&](const AlignedBuffer<cd>& kernel, int r) {
        double* dst = rows + static_cast<std::size_t>(r) * rowLength;
        const double* prior = old + static_cast<std::size_t>(r) * rowLength;
        e.corr.correlate(e.corr.spectrum(), kernel, first, count, dst);
        for (int w = 0; w < count; ++w) dst[w] += prior[w];
      });
  // load() reads the rows with the small engine's stride and kernel sums.
  blockEngine_ = smallFft_.get();
  blockK0_ = k0;
  blockInterior_ = true;
  preparedValid_ = false;
  ++preparedBlocks_;
  return true;
}

void BlockCorrelator::load(int w, const SampleHistory& h, WindowValues& wv) const {
  const Engine& e = *blockEngine_;
  const CalibrationParams& p = calibration_.params();
  const int n = p.nkern, d = p.nshift;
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
    for (int cq = 0; cq < 3 * d; ++cq) wv.p(cq, 0) = e.gSum[static_cast<std::size_t>(cq)];
  if (fitSums_) {
    auto& g = wv.sums.gram;
    const double g00 = blockInterior_ ? e.wSum : row(rowG(d, 0, 0));
    if (nb_ == 3) {
      for (int c = 0; c < 3; ++c)
        wv.sums.moments[c] =
            Eigen::Vector3d(row(rowM(d, c, 0)), row(rowM(d, c, 1)), row(rowM(d, c, 2)));
      const double g01 = row(rowG(d, 0, 1)), g02 = row(rowG(d, 0, 2)), g11 = row(rowG(d, 1, 1)),
                   g12 = row(rowG(d, 1, 2)),
                   g22 = blockInterior_ ? e.wSum - g11 : row(rowG(d, 2, 2));
      g << g00, g01, g02, g01, g11, g12, g02, g12, g22;
    } else {  // the mean alone
      for (int c = 0; c < 3; ++c)
        wv.sums.moments[c] = Eigen::Vector3d(row(rowM(d, c, 0)), 0.0, 0.0);
      g.setZero();
      g(0, 0) = g00;
    }
    if (blockInterior_) {  // every sample of the block is valid and phased
      wv.sums.validCount = n;
      wv.sums.phaseCount = n;
    } else {
      const std::int64_t s = calibration_.windowStart(blockK0_ + w);
      wv.sums.validCount = h.validIn(s, s + n);
      wv.sums.phaseCount = h.phasedIn(s, s + n);
    }
  } else if (nb_ == 0) {
    wv.sums = WindowSums{};
  }
}

}  // namespace staff::calibration
