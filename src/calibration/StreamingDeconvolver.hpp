// Streaming sliding-kernel deconvolver: the paper's continuous calibration (Sect. 6.4) computed as
// FIR filters, equal to ReferenceCalibrator sample for sample (docs/calibration.md, "FIR
// equivalence"), with the same edges, flags and spin-tone outputs.
#pragma once

#include <array>
#include <complex>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <span>
#include <vector>

#include "calibration/CalSample.hpp"
#include "calibration/Calibration.hpp"
#include "calibration/Fft.hpp"
#include "calibration/SpinToneTracker.hpp"

namespace staff::calibration {

enum class DeconvolverMethod {
  kAuto,    // direct dot products for a few windows, overlap-save FFT for more (cost-model crossover)
  kDirect,  // always direct
  kFft,     // always FFT blocks
};
enum class DeconvolverLatency {
  kLow,         // every window is computed as soon as its last sample arrives (live streams)
  kThroughput,  // windows wait for a full FFT block (replay, reprocessing); flush() drains
};

struct DeconvolverOptions {
  DeconvolverMethod method = DeconvolverMethod::kAuto;
  DeconvolverLatency latency = DeconvolverLatency::kLow;
  // FFT size ~ factor x Nkern (2, 4 or 8). 4 measured fastest per sample at CAA HBR and NBR once
  // the block results were laid out in contiguous rows (docs/performance.md,
  // BM_StreamingFftFactor): 75 % of each block's transform is new output instead of 50 % at 2.
  int fftSizeFactor = 4;
  // A second, smaller FFT size, ~ factor x Nkern (a 2^a 3^b 5^c multiple of Nshift), for blocks
  // that fit in it: in kLow a live packet completes a few hundred windows (225 for a one-second HBR
  // packet), which the larger engine would compute at several times the cost. 1.25 holds
  // Nkern / (4 Nshift) + 1 windows (513 at CAA HBR). 0: one engine only.
  double smallBlockFftSizeFactor = 1.25;
  // kLow, with prepareNextBlock() called between packets: the FFT size, ~ factor x Nkern (a
  // 2^a 3^b 5^c multiple of Nshift), of the part of the next small block that only the samples of
  // the new packet determine; the rest was computed from the samples already received. Blocks of
  // up to (m / Nshift - 1) / 2 windows take this path (511 at CAA HBR: packets of up to ~1000
  // samples); engines of a half, a quarter and an eighth of it (not below 16 Nshift) serve smaller
  // packets at less cost (450-sample packets at CAA HBR: 0.25 Nkern). 0: off.
  double preparedBlockFftSizeFactor = 0.5;
  // FFTW planning rigour. kEstimate (the default) chooses the plans from the sizes alone, so the
  // output bits are the same from run to run and the planning takes milliseconds; kMeasure times
  // candidate plans (seconds at start-up) and may choose differently on every run, which changes the
  // output at the rounding level (about 1e-13 of the rms). Measured here, CAA HBR and NBR full
  // blocks: the two are equally fast within the noise (docs/performance.md, "FFT planning").
  FftEffort effort = FftEffort::kEstimate;
  int directThreshold = 0;               // kAuto crossover in windows; 0 = the cost model's
};

struct DeconvolverStatus {
  std::size_t consumed = 0;  // input samples taken
  std::size_t produced = 0;  // output samples appended
};

// Per output sample n (window k = n / Nshift, start s = k Nshift - c0, kept position c = n - s):
//   y_i(n) = sum_j g_i^(c)_j v_i(s+j) - theta_i(k) . sum_j g_i^(c)_j inseg(s+j) b(s+j)
//   theta_i(k) = G(k)^-1 q_i(k),  G(k) = sum_j u_j m(s+j) b b^T,  q_i(k) = sum_j u_j m(s+j) v_i b
// Every sum is a correlation of a per-sample sequence with a fixed kernel (g^(c), the fit weight u,
// or ones for uniform weights), evaluated once per window: by direct dot products, or for many
// windows at once by overlap-save FFT with the spectrum folded to evaluate only every Nshift-th
// lag. Uniform fit weights use sliding sums instead, recomputed exactly every Nkern/Nshift windows
// so they never drift. State: the last Nkern + one block of input samples (SoA ring of volts,
// cos/sin of the fit phase, masks, periods, flags) and prefix counts of valid/phased/flagged
// samples. Latency: Nkern - 1 - (Nkern/2 - Nshift/2) samples behind the newest input (plus one FFT
// block in kThroughput). Not thread-safe; one per spacecraft stream. Output independent of
// chunking.
class StreamingDeconvolver {
 public:
  explicit StreamingDeconvolver(std::shared_ptr<const Calibration> calibration,
                                const DeconvolverOptions& options = {});
  ~StreamingDeconvolver();
  StreamingDeconvolver(const StreamingDeconvolver&) = delete;
  StreamingDeconvolver& operator=(const StreamingDeconvolver&) = delete;

  // Appends samples of the current segment and every output whose window is now complete.
  DeconvolverStatus process(std::span<const CalInputSample> in, std::vector<CalOutputSample>& out);
  // Ends the segment: outputs the remaining samples (edge windows, as the reference), then resets.
  DeconvolverStatus flush(std::vector<CalOutputSample>& out);
  // Forgets the current segment without output.
  void reset();
  // Changes the latency mode mid-segment (outputs are independent of it up to the direct/FFT
  // rounding): a live daemon with packets queued behind this one defers windows to full FFT blocks
  // (kThroughput) and returns to kLow when its queue is empty. After a change to kLow the next
  // process() call, even with no samples, outputs every window that is complete.
  void setLatency(DeconvolverLatency latency);
  // Hands the output on in pieces: whenever the output vector holds `chunkSamples` samples in the
  // middle of an FFT block, sink(out) is called and must consume and clear it (without it, a CAA
  // HBR full block is 12 290 samples, 1.1 MiB, at once). The counts in DeconvolverStatus include them.
  void setOutputSink(std::size_t chunkSamples, std::function<void(std::vector<CalOutputSample>&)> sink) {
    chunkSamples_ = chunkSamples;
    sink_ = std::move(sink);
  }
  DeconvolverLatency latency() const { return options_.latency; }
  // Idle-time work for a live stream (kLow): computes the part of the next small block that the
  // samples already received determine (their correlations, for the windows the next packet can
  // complete), so that the next process() call transforms only the new samples (an FFT of
  // preparedBlockFftSizeFactor x Nkern instead of smallBlockFftSizeFactor x Nkern) and adds the two
  // parts. Outputs are the same up to the FFT rounding. Returns false when there is nothing to
  // prepare: not kLow, no engine for it, or the history is not all valid and phased (the next block
  // is then computed in full, as without this call). Samples received after it are the new part.
  bool prepareNextBlock();
  // Blocks computed from prepared parts since construction (for tests and metrics).
  std::uint64_t preparedBlocks() const { return preparedBlocks_; }

  // Samples received in this segment whose output has not been produced yet.
  std::int64_t pending() const { return length_ - nextWindow_ * calibration_->params().nshift; }
  std::int64_t samplesInSegment() const { return length_; }
  // Samples of a segment of `length` samples whose windows are complete, so that a kLow
  // deconvolver has output them (a pure function of the parameters: what happens in kThroughput
  // later, kLow does at once).
  std::int64_t completeSamples(std::int64_t length) const;
  const Calibration& calibration() const { return *calibration_; }
  int directThreshold() const { return directThreshold_; }
  int blockWindows() const { return blockWindows_; }

 private:
  struct WindowValues;  // sums and correlations of one window
  struct FftEngine;     // plans, kernel spectra and scratch for overlap-save blocks

  // powerOfTwo: md = m / Nshift a power of two (else 5-smooth). preparedTail: the engine of the new
  // samples' part of a prepared block (kernels cut to their last taps, see FftEngine::taps).
  std::unique_ptr<FftEngine> makeEngine(double factor, bool powerOfTwo, bool preparedTail = false) const;
  void buildSmallEngine();  // smallFft_, if configured and not built yet
  std::int64_t completeWindows(bool final) const;  // windows that can be computed now (exclusive end)
  void computeDirect(std::int64_t k, WindowValues& wv) const;
  // Correlations of windows k0 .. k0 + count - 1 by overlap-save FFT into block_ (one row per
  // quantity); loadWindow(w, wv) then gathers window k0 + w with its fit sums.
  void computeBlock(std::int64_t k0, int count);
  // The block of windows k0 .. k0 + count - 1 from prepared_ plus the new samples' part; false
  // (nothing computed) when the prepared part does not apply to it.
  bool computePreparedBlock(std::int64_t k0, int count);
  void loadWindow(int w, WindowValues& wv);
  void uniformSums(std::int64_t k, WindowValues& wv);
  void emit(std::int64_t k, const WindowValues& wv, bool final, std::vector<CalOutputSample>& out);
  void run(bool final, std::vector<CalOutputSample>& out, DeconvolverStatus& st);
  void prune();
  std::int64_t pruneThreshold() const;  // samples no longer needed before prune() drops them
  void reserveHistory();
  int costModelThreshold() const;  // kAuto crossover in windows, from the configuration alone

  // History accessors by segment index (0 outside [0, length_)).
  std::size_t at(std::int64_t i) const { return static_cast<std::size_t>(i - base_); }
  std::int64_t countIn(const std::vector<std::int64_t>& prefix, std::int64_t a, std::int64_t b) const;

  std::shared_ptr<const Calibration> calibration_;
  DeconvolverOptions options_;
  int nb_ = 0;                 // fit basis size: 3 spin tone, 1 mean, 0 none
  int directThreshold_ = 0;    // kAuto: FFT when at least this many windows are ready
  int blockWindows_ = 0;       // windows per FFT block
  std::unique_ptr<FftEngine> fft_;       // null when only the direct method is used
  std::unique_ptr<FftEngine> smallFft_;  // smallBlockFftSizeFactor's engine (null: none)
  FftEngine* blockEngine_ = nullptr;     // the engine of the block in block_
  // Engines of the new samples' part: preparedBlockFftSizeFactor's, then up to three halvings of
  // it (not below 16 Nshift); a prepared block takes the smallest that holds it (empty: none).
  std::vector<std::unique_ptr<FftEngine>> preparedFft_;
  // prepareNextBlock's part: rows as block_ (small engine stride) for windows preparedK0_ ..
  // preparedK0_ + preparedFft_.front()->windows - 1 from the samples < preparedLength_ of this segment.
  std::vector<double> prepared_;
  bool preparedValid_ = false;
  std::int64_t preparedK0_ = 0;
  std::int64_t preparedLength_ = 0;
  std::uint64_t preparedBlocks_ = 0;

  // History of the current segment, element 0 = segment index base_.
  std::int64_t base_ = 0;
  std::int64_t length_ = 0;                   // samples received in the segment
  std::int64_t nextWindow_ = 0;               // first window not yet output
  std::array<std::vector<double>, 3> volts_;  // per component, volts
  std::vector<double> cos_, sin_;             // cos/sin of the fit phase, 0 where unknown
  std::vector<double> valid_;                 // 1 if the sample enters the fit (not slew/saturated)
  std::vector<double> period_;                // spin period, s (NaN unknown)
  std::vector<double> phase_;                 // fit phase, rad (NaN unknown)
  std::vector<core::QualityFlags> flags_;     // input flags
  // Prefix counts over the segment (prefix[i - base_] = count over samples < i).
  std::vector<std::int64_t> validPrefix_, phasedPrefix_, badPrefix_;
  // Sliding sums of the uniform-weight fit: valid for window slideK_ (kNoSlide: none yet).
  static constexpr std::int64_t kNoSlide = std::numeric_limits<std::int64_t>::min();
  std::int64_t slideK_ = kNoSlide;
  std::int64_t slideAnchor_ = 0;              // window at which the sums were last recomputed exactly
  Eigen::Matrix3d slideGram_;
  std::array<Eigen::Vector3d, 3> slideMoments_;
  std::unique_ptr<WindowValues> values_;  // one window's values, reused
  std::vector<double> block_;             // computeBlock's rows, rowStride(blockEngine_->windows) apart
  std::int64_t blockK0_ = 0;              // first window of block_
  bool blockInterior_ = false;            // block_ read only valid, phased samples
  double alphaPeriod_ = kUnknown;                      // spin period alphaAtSpin_ was evaluated at
  std::array<std::complex<double>, 3> alphaAtSpin_{};  // alpha(c, 1/alphaPeriod_) per component
  // The spin tone's slope from window to window (params.toneTracking, toneChangeFlagNtPerS); null
  // when neither is on (caa, themis).
  std::unique_ptr<SpinToneTracker> tracker_;
  std::vector<std::complex<double>> toneTerms_;  // the tracker's output terms of the window emitted
  std::size_t chunkSamples_ = 0;                               // setOutputSink (0: none)
  std::function<void(std::vector<CalOutputSample>&)> sink_;    // setOutputSink
};

}  // namespace staff::calibration
