// Options of the streaming deconvolver (method, latency, FFT sizes, planning) and its output
// channel.
#pragma once

#include <cstddef>
#include <functional>
#include <vector>

#include "calibration/CalSample.hpp"
#include "calibration/Fft.hpp"

namespace staff::calibration {

enum class DeconvolverMethod {
  kAuto,  // direct dot products for a few windows, overlap-save FFT for more (cost-model crossover)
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
  // FFT size ~ factor x Nkern (2 .. 16). 4 measured fastest per sample at CAA HBR and NBR once
  // the block results were laid out in contiguous rows (docs/performance.md,
  // BM_StreamingFftFactor): 75 % of each block's transform is new output instead of 50 % at 2.
  int fftSizeFactor = 4;
  // A second, smaller FFT size, ~ factor x Nkern (a 2^a 3^b 5^c multiple of Nshift), for blocks
  // that fit in it: in kLow a live packet completes a few hundred windows (225 for a one-second HBR
  // packet), which the larger engine would compute at several times the cost. 1.25 holds
  // Nkern / (4 Nshift) + 1 windows (513 at CAA HBR). 0: one engine only; else in (1, 16].
  double smallBlockFftSizeFactor = 1.25;
  // kLow, with prepareNextBlock() called between packets: the FFT size, ~ factor x Nkern (a
  // 2^a 3^b 5^c multiple of Nshift), of the part of the next small block that only the samples of
  // the new packet determine; the rest was computed from the samples already received. Blocks of
  // up to (m / Nshift - 1) / 2 windows take this path (511 at CAA HBR: packets of up to ~1000
  // samples); engines of a half, a quarter and an eighth of it (not below 16 Nshift) serve smaller
  // packets at less cost (450-sample packets at CAA HBR: 0.25 Nkern). 0: off; else in (0, 1].
  double preparedBlockFftSizeFactor = 0.5;
  // FFTW planning rigour. kEstimate (the default) chooses the plans from the sizes alone, so the
  // output bits are the same from run to run and the planning takes milliseconds; kMeasure times
  // candidate plans (seconds at start-up) and may choose differently on every run, which changes
  // the output at the rounding level (about 1e-13 of the rms). Measured here, CAA HBR and NBR full
  // blocks: the two are equally fast within the noise (docs/performance.md, "FFT planning").
  FftEffort effort = FftEffort::kEstimate;
  int directThreshold = 0;  // kAuto crossover in windows (>= 0); 0 = the cost model's

  // Throws core::ConfigError naming the field ("deconvolver.<name>") and the accepted range. The
  // FFT factors are checked unless the method is kDirect (which builds no FFT engine).
  void validate() const;
};

struct DeconvolverStatus {
  std::size_t consumed = 0;  // input samples taken
  std::size_t produced = 0;  // output samples appended (including those handed on in chunks)
};

// The one output channel of a deconvolver call: output samples are appended to `samples`. With a
// hand-on function, whenever `samples` holds `chunkSamples` samples in the middle of an FFT block,
// handOn(samples) is called and must consume and clear them (without it, a CAA HBR full block is
// 12 290 samples, 1.1 MiB, at once); what is left at the end of the call stays in `samples`.
// Converts implicitly from a vector (everything appended, nothing handed on). Lives for one call,
// so the hand-on function may capture that call's destination by reference.
class DeconvolverOutput {
 public:
  using HandOn = std::function<void(std::vector<CalOutputSample>&)>;
  DeconvolverOutput(std::vector<CalOutputSample>& samples)
      : samples_(&samples) {}  // NOLINT: implicit
  DeconvolverOutput(std::vector<CalOutputSample>& samples, std::size_t chunkSamples, HandOn handOn);

  std::vector<CalOutputSample>& samples() { return *samples_; }
  // Hands a full chunk on (no-op without a hand-on function or below chunkSamples); returns the
  // samples handed on.
  std::size_t handOnIfFull() {
    if (!handOn_ || samples_->size() < chunkSamples_) return 0;
    return handOnNow();
  }

 private:
  std::size_t handOnNow();

  std::vector<CalOutputSample>* samples_;  // the call's output vector
  std::size_t chunkSamples_ = 0;           // hand-on size (with handOn_)
  HandOn handOn_;                          // empty: nothing handed on
};

}  // namespace staff::calibration
