// Welch power spectral density.
#include "calibration/WelchPsd.hpp"

#include <cmath>
#include <numbers>

#include "core/Error.hpp"

namespace staff::calibration {

WelchPsd::WelchPsd(int nfft, double sampleRateHz)
    : nfft_(nfft),
      fs_(sampleRateHz),
      fft_(nfft),
      in_(static_cast<std::size_t>(nfft)),
      out_(static_cast<std::size_t>(nfft / 2 + 1)) {
  STAFF_ASSERT(nfft >= 16 && nfft % 2 == 0, "Welch segment length: even, >= 16");
  window_.resize(static_cast<std::size_t>(nfft));
  for (int j = 0; j < nfft; ++j) {
    window_[j] = 0.5 - 0.5 * std::cos(2.0 * std::numbers::pi * j / nfft);
    windowPower_ += window_[j] * window_[j];
  }
  for (auto& b : buffer_) b.assign(static_cast<std::size_t>(nfft), 0.0);
  for (auto& s : sum_) s.assign(static_cast<std::size_t>(nfft / 2 + 1), 0.0);
}

void WelchPsd::reset() {
  fill_ = 0;
  bad_ = false;
  segments_ = 0;
  for (auto& s : sum_) std::fill(s.begin(), s.end(), 0.0);
}

void WelchPsd::add(const std::array<double, 3>& v) {
  for (int c = 0; c < 3; ++c) {
    buffer_[c][fill_] = v[c];
    bad_ |= !std::isfinite(v[c]);
  }
  if (++fill_ < nfft_) return;
  if (!bad_) transformSegment();
  // 50% overlap: keep the second half as the start of the next segment.
  const int half = nfft_ / 2;
  bad_ = false;
  for (int c = 0; c < 3; ++c) {
    std::copy(buffer_[c].begin() + half, buffer_[c].end(), buffer_[c].begin());
    for (int j = 0; j < half; ++j) bad_ |= !std::isfinite(buffer_[c][j]);
  }
  fill_ = half;
}

void WelchPsd::transformSegment() {
  for (int c = 0; c < 3; ++c) {
    double mean = 0.0;
    for (double x : buffer_[c]) mean += x;
    mean /= nfft_;
    for (int j = 0; j < nfft_; ++j) in_[j] = (buffer_[c][j] - mean) * window_[j];
    fft_.forward(in_.data(), out_.data());
    for (int k = 0; k <= nfft_ / 2; ++k) sum_[c][k] += std::norm(out_[k]);
  }
  ++segments_;
}

WelchPsd::Result WelchPsd::take() {
  Result r;
  r.segments = segments_;
  const int bins = nfft_ / 2 + 1;
  for (int k = 0; k < bins; ++k) r.frequencyHz.push_back(k * fs_ / nfft_);
  // One-sided density: 2 |X|^2 / (fs sum w^2), except DC and Nyquist (not doubled).
  const double scale = segments_ > 0 ? 1.0 / (fs_ * windowPower_ * segments_) : 0.0;
  for (int c = 0; c < 3; ++c) {
    r.psd[c].resize(static_cast<std::size_t>(bins));
    for (int k = 0; k < bins; ++k) {
      const double twoSided = (k == 0 || k == nfft_ / 2) ? 1.0 : 2.0;
      r.psd[c][k] = sum_[c][k] * scale * twoSided;
    }
    std::fill(sum_[c].begin(), sum_[c].end(), 0.0);
  }
  segments_ = 0;
  return r;
}

}  // namespace staff::calibration
