// Streaming sliding-kernel deconvolver: the paper's continuous calibration (Sect. 6.4) computed as
// FIR filters, equal to ReferenceCalibrator sample for sample (docs/calibration.md, "FIR
// equivalence"), with the same edges, flags and spin-tone outputs.
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <vector>

#include "calibration/CalSample.hpp"
#include "calibration/Calibration.hpp"
#include "calibration/DeconvolverOptions.hpp"
#include "calibration/SampleHistory.hpp"

namespace staff::calibration {

class BlockCorrelator;
class WindowEmitter;
struct WindowValues;

// Per output sample n (window k = n / Nshift, start s = k Nshift - c0, kept position c = n - s):
//   y_i(n) = sum_j g_i^(c)_j v_i(s+j) - theta_i(k) . sum_j g_i^(c)_j inseg(s+j) b(s+j)
//   theta_i(k) = G(k)^-1 q_i(k),  G(k) = sum_j u_j m(s+j) b b^T,  q_i(k) = sum_j u_j m(s+j) v_i b
// Every sum is a correlation of a per-sample sequence with a fixed kernel (g^(c), the fit weight u,
// or ones for uniform weights), evaluated once per window. The parts, each in its own file:
//   SampleHistory     the segment's samples that windows still read (a buffer pruned from the front
//                     in batches) and prefix counts of valid/phased/flagged samples;
//   directWindowValues  one window by direct dot products (WindowValues.hpp);
//   BlockCorrelator   many windows at once by overlap-save FFT (OverlapSaveCorrelator), in full,
//                     small and prepared blocks;
//   WindowEmitter     the window fit and its Nshift output samples with tone and flags.
// This class chooses direct or FFT per call (kAuto: a cost-model crossover), keeps the sliding sums
// of uniform fit weights (recomputed exactly every Nkern/Nshift windows so they never drift), and
// prunes the history. Latency: Nkern - 1 - (Nkern/2 - Nshift/2) samples behind the newest input
// (plus one FFT block in kThroughput, plus the fit span's delay x Nshift, KernelSet::fitSpanDelay).
// Not thread-safe; one per spacecraft stream. kThroughput output is bit-identical whatever the
// chunking; kLow output depends on the chunking only through the direct/FFT choice and block sizes
// (FFT rounding: a few 1e-14 of the rms on the test streams, docs/calibration.md 4).
class StreamingDeconvolver {
 public:
  // Throws core::ConfigError when options.validate() does.
  explicit StreamingDeconvolver(std::shared_ptr<const Calibration> calibration,
                                const DeconvolverOptions& options = {});
  ~StreamingDeconvolver();
  StreamingDeconvolver(const StreamingDeconvolver&) = delete;
  StreamingDeconvolver& operator=(const StreamingDeconvolver&) = delete;

  // Appends samples of the current segment and outputs every window that is now complete.
  DeconvolverStatus process(std::span<const CalInputSample> in, DeconvolverOutput out);
  // Ends the segment: outputs the remaining samples (edge windows, as the reference), then resets.
  DeconvolverStatus flush(DeconvolverOutput out);
  // Forgets the current segment without output.
  void reset();
  // The segment's first sample as a sample number in absolute time (llround of its time since
  // J2000 x fs; SpacecraftPipeline gives it when a segment starts): anchors the `staff` preset's
  // tone-tracking updates (SpinToneTracker::setWindowOrigin), so that a run that starts earlier or
  // later in the same stream gives the same output. Not called: window 0 is the anchor.
  void setFirstSampleNumber(std::int64_t n);
  // Changes the latency mode mid-segment (outputs are independent of it up to the direct/FFT
  // rounding): a live daemon with packets queued behind this one defers windows to full FFT blocks
  // (kThroughput) and returns to kLow when its queue is empty. After a change to kLow the next
  // process() call, even with no samples, outputs every window that is complete.
  void setLatency(DeconvolverLatency latency);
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
  std::uint64_t preparedBlocks() const;

  // Samples received in this segment whose output has not been produced yet.
  std::int64_t pending() const;
  std::int64_t samplesInSegment() const { return history_.length(); }
  // Samples of a segment of `length` samples whose windows are complete, so that a kLow
  // deconvolver has output them (a pure function of the parameters: what happens in kThroughput
  // later, kLow does at once).
  std::int64_t completeSamples(std::int64_t length) const;
  const Calibration& calibration() const { return *calibration_; }
  int directThreshold() const { return directThreshold_; }
  int blockWindows() const { return blockWindows_; }

 private:
  std::int64_t completeWindows(
      bool final) const;  // windows that can be computed now (exclusive end)
  void uniformSums(std::int64_t k, WindowValues& wv);
  void run(bool final, DeconvolverOutput& out, DeconvolverStatus& st);
  void prune();
  std::int64_t pruneThreshold() const;  // samples no longer needed before prune() drops them
  void reserveHistory();

  std::shared_ptr<const Calibration> calibration_;
  DeconvolverOptions options_;
  int nb_ = 0;                   // fit basis size: 3 spin tone, 1 mean, 0 none
  bool uniformFit_ = false;      // nb_ > 0 with uniform fit weights: the sliding sums below
  int directThreshold_ = 0;      // kAuto: FFT when at least this many windows are ready
  int blockWindows_ = 0;         // windows per FFT block
  SampleHistory history_;        // the segment's samples from one window before window nextWindow_
  std::int64_t nextWindow_ = 0;  // first window not yet output
  std::unique_ptr<BlockCorrelator>
      blocks_;  // the FFT path (null when only the direct method is used)
  std::unique_ptr<WindowEmitter> emitter_;  // fit and output of one window
  std::unique_ptr<WindowValues> values_;    // one window's values, reused
  // Sliding sums of the uniform-weight fit: valid for window slideK_ (kNoSlide: none yet).
  static constexpr std::int64_t kNoSlide = std::numeric_limits<std::int64_t>::min();
  std::int64_t slideK_ = kNoSlide;
  std::int64_t slideAnchor_ = 0;  // window at which the sums were last recomputed exactly
  Eigen::Matrix3d slideGram_;
  std::array<Eigen::Vector3d, 3> slideMoments_;
};

}  // namespace staff::calibration
