// The streaming deconvolver's FFT path: blocks of consecutive windows by overlap-save correlation,
// in full, small and prepared (two-part) blocks.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "calibration/DeconvolverOptions.hpp"
#include "calibration/WindowValues.hpp"

namespace staff::calibration {

class Calibration;
class SampleHistory;

// Computes the values (WindowValues) of `count` consecutive windows at once: every per-sample
// sequence of the history (volts, cos, sin and their masked products) is transformed once and
// correlated with every kernel (g^(c), the fit weight u) by an OverlapSaveCorrelator, whose folded
// spectrum evaluates only every Nshift-th lag; the results are kept as rows (WindowValues.hpp) and
// load() gathers one window. Engines: the full one (~fftSizeFactor Nkern, blockWindows() windows),
// an optional small one for the few hundred windows of a live packet, and the prepared-block
// engines: prepare() computes the part of the next small block that the samples already received
// determine, and computePrepared() adds the part of the new samples only (a smaller FFT). Equal to
// directWindowValues() up to the FFT rounding. Holds the plans, kernel spectra and two result
// buffers (blockRows(Nshift) rows each); allocates nothing after the first blocks. Not thread-safe.
class BlockCorrelator {
 public:
  // nb: fit basis size (3 spin tone, 1 mean, 0 none). options.method must not be kDirect.
  // withSmall: build the small and prepared engines now (kLow) rather than at buildSmallEngines().
  BlockCorrelator(const Calibration& calibration, const DeconvolverOptions& options, int nb,
                  bool withSmall);
  ~BlockCorrelator();
  BlockCorrelator(const BlockCorrelator&) = delete;
  BlockCorrelator& operator=(const BlockCorrelator&) = delete;

  void buildSmallEngines();  // the small and prepared engines, if configured and not built yet
  int blockWindows() const;  // windows of a full block
  int fftSize() const;       // the full engine's FFT size m
  // kAuto's crossover in windows, from a cost model of the configuration alone (never a clock).
  int costModelThreshold() const;

  // Windows k0 .. k0 + count - 1 (count <= blockWindows()) from the history.
  void compute(const SampleHistory& history, std::int64_t k0, int count);
  // The prepared part of the next small block, whose first window is k0 (the first window not
  // output), from the samples received so far; false when it does not apply (no prepared engine,
  // or the history is not all valid and phased from window k0's start, or k0 is not the first
  // incomplete window).
  bool prepare(const SampleHistory& history, std::int64_t k0);
  // The block k0 .. k0 + count - 1 from the prepared part plus the new samples' part; false
  // (nothing computed) when the prepared part does not apply to it.
  bool computePrepared(const SampleHistory& history, std::int64_t k0, int count);
  // The prepared part is stale (a new segment).
  void forgetPrepared() { preparedValid_ = false; }
  bool hasPreparedEngines() const { return !preparedFft_.empty(); }
  std::uint64_t preparedBlocks() const { return preparedBlocks_; }

  // Window blockK0 + w of the last block: the a and p rows and, for window fit weights, the fit
  // sums with the valid and phased counts (nb 0: empty sums; uniform fit weights: the sums are
  // left to the caller's sliding sums).
  void load(int w, const SampleHistory& history, WindowValues& wv) const;

 private:
  struct Engine;  // one correlator with its kernel spectra and block geometry

  // powerOfTwo: md = m / Nshift a power of two (else 5-smooth). preparedTail: the engine of the new
  // samples' part of a prepared block (kernels cut to their last taps, see Engine::taps).
  std::unique_ptr<Engine> makeEngine(double factor, bool powerOfTwo,
                                     bool preparedTail = false) const;

  const Calibration& calibration_;
  DeconvolverOptions options_;
  int nb_ = 0;                           // fit basis size
  bool fitSums_ = false;                 // the fit sums are block rows (window fit weights)
  std::unique_ptr<Engine> fft_;          // the full blocks'
  std::unique_ptr<Engine> smallFft_;     // smallBlockFftSizeFactor's (null: none)
  const Engine* blockEngine_ = nullptr;  // the engine whose geometry the rows in block_ have
  // Engines of the new samples' part: preparedBlockFftSizeFactor's, then up to three halvings of
  // it (not below 16 Nshift); a prepared block takes the smallest that holds it (empty: none).
  std::vector<std::unique_ptr<Engine>> preparedFft_;
  // prepare()'s part: rows as block_ (small engine stride) for windows preparedK0_ ..
  // preparedK0_ + preparedFft_.front()->windows - 1 from the samples < preparedLength_.
  std::vector<double> prepared_;
  bool preparedValid_ = false;
  std::int64_t preparedK0_ = 0;
  std::int64_t preparedLength_ = 0;
  std::uint64_t preparedBlocks_ = 0;  // blocks computed by computePrepared()
  std::vector<double> block_;   // the last block's rows, rowStride(blockEngine_->windows) apart
  std::int64_t blockK0_ = 0;    // first window of block_
  bool blockInterior_ = false;  // block_ read only valid, phased samples in the segment
};

}  // namespace staff::calibration
