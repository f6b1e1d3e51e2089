// Frequency-domain application of a continuous-time response on overlapping blocks.
#include "simulation/ResponseFilter.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/Error.hpp"

namespace staff::simulation {

ResponseFilter::ResponseFilter(double rateHz, int history, int lookahead, int fftLength,
                               const Response& response, const NoiseDensity& noise)
    : fft_(fftLength),
      history_(history),
      lookahead_(lookahead),
      hasNoise_(static_cast<bool>(noise)),
      time_(static_cast<std::size_t>(fftLength)),
      spec_(static_cast<std::size_t>(fftLength / 2 + 1)),
      spec2_(static_cast<std::size_t>(fftLength / 2 + 1)) {
  STAFF_ASSERT(fftLength > 0 && (fftLength & (fftLength - 1)) == 0, "FFT length a power of two");
  STAFF_ASSERT(history >= 0 && lookahead >= 0 && history + lookahead < fftLength,
               "overlap shorter than a block");
  const int bins = fftLength / 2 + 1;
  const double scale = 1.0 / fftLength;
  for (int c = 0; c < 3; ++c) {
    h_[c].resize(bins);
    if (hasNoise_) g_[c].resize(bins);
    for (int k = 0; k < bins; ++k) {
      const double f = rateHz * k / fftLength;
      std::complex<double> h = response(c, f);
      if (k == bins - 1) h = h.real();  // Nyquist bin of a real transform: real
      h_[c][k] = h * scale;
      if (hasNoise_) g_[c][k] = k == 0 ? 0.0 : h_[c][k] * noise(c, f) * std::sqrt(rateHz / 2.0);
    }
  }
}

void ResponseFilter::apply(int component, std::span<const double> in, std::span<const double> white,
                           std::span<double> out) {
  const int n = fft_.size();
  STAFF_ASSERT(static_cast<int>(in.size()) == n, "a block of input");
  STAFF_ASSERT(static_cast<int>(out.size()) == validPerBlock(), "room for the valid outputs");
  const auto& h = h_[component];
  std::copy(in.begin(), in.end(), time_.data());
  fft_.forward(time_.data(), spec_.data());
  const int bins = n / 2 + 1;
  for (int k = 0; k < bins; ++k) spec_[k] *= h[k];
  if (hasNoise_) {
    STAFF_ASSERT(static_cast<int>(white.size()) == n, "a block of white noise");
    std::copy(white.begin(), white.end(), time_.data());
    fft_.forward(time_.data(), spec2_.data());
    const auto& g = g_[component];
    for (int k = 0; k < bins; ++k) spec_[k] += spec2_[k] * g[k];
  }
  fft_.inverse(spec_.data(), time_.data());
  std::copy(time_.data() + history_, time_.data() + history_ + validPerBlock(), out.begin());
}

int ResponseFilter::historyFor(const calibration::InstrumentModelParams& p, double rateHz,
                               double tailTimeConstants) {
  const double tauHighPass = 1.0 / (2.0 * std::numbers::pi * p.preampHighPassHz);
  const double tauCoil = 1.0 / (2.0 * std::numbers::pi * p.coilCornerHz);
  // Butterworth: the pole pair nearest the imaginary axis has real part -w sin(pi / 2n).
  const double tauLowPass = 1.0 / (2.0 * std::numbers::pi * p.lowPassHz *
                                   std::sin(std::numbers::pi / (2.0 * p.lowPassOrder)));
  const double tau = std::max({tauHighPass, tauCoil, tauLowPass});
  return static_cast<int>(std::ceil(tau * tailTimeConstants * rateHz));
}

}  // namespace staff::simulation
