// Options of the streaming deconvolver and its output channel.
#include "calibration/DeconvolverOptions.hpp"

#include <sstream>
#include <string>

#include "core/Error.hpp"

namespace staff::calibration {

namespace {
std::string show(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}
}  // namespace

void DeconvolverOptions::validate() const {
  if (directThreshold < 0)
    throw core::ConfigError("deconvolver.direct_threshold",
                            "must be >= 0 (got " + std::to_string(directThreshold) + ")",
                            "use 0 for the cost model's crossover, or a number of windows");
  if (method == DeconvolverMethod::kDirect) return;  // no FFT engine is built
  if (fftSizeFactor < 2 || fftSizeFactor > 16)
    throw core::ConfigError("deconvolver.fft_size_factor",
                            "must be 2..16 (got " + std::to_string(fftSizeFactor) + ")",
                            "use 4 (the measured fastest, docs/performance.md)");
  if (!(smallBlockFftSizeFactor == 0.0 ||
        (smallBlockFftSizeFactor > 1.0 && smallBlockFftSizeFactor <= 16.0)))
    throw core::ConfigError("deconvolver.small_block_fft_size_factor",
                            "must be 0 or in (1, 16] (got " + show(smallBlockFftSizeFactor) + ")",
                            "use 1.25 (the default), or 0 for one FFT size only");
  if (!(preparedBlockFftSizeFactor >= 0.0 && preparedBlockFftSizeFactor <= 1.0))
    throw core::ConfigError("deconvolver.prepared_block_fft_size_factor",
                            "must be 0 or in (0, 1] (got " + show(preparedBlockFftSizeFactor) + ")",
                            "use 0.5 (the default), or 0 for no prepared blocks");
}

DeconvolverOutput::DeconvolverOutput(std::vector<CalOutputSample>& samples,
                                     std::size_t chunkSamples, HandOn handOn)
    : samples_(&samples), chunkSamples_(chunkSamples), handOn_(std::move(handOn)) {
  STAFF_ASSERT(!handOn_ || chunkSamples_ > 0, "a chunk size with a hand-on function");
}

std::size_t DeconvolverOutput::handOnNow() {
  const std::size_t n = samples_->size();
  handOn_(*samples_);
  STAFF_ASSERT(samples_->empty(), "the output hand-on consumes the samples");
  return n;
}

}  // namespace staff::calibration
