// SpectralMatrix: averaged 3x3 Hermitian spectral matrices of the SR2 waveform.
#include "monitors/SpectralMatrix.hpp"

#include <algorithm>
#include <cmath>

#include "core/Error.hpp"

namespace staff::monitors {

int SpectralMatrixConfig::hop() const {
  return std::max(1, nfft - static_cast<int>(std::lround(overlap * nfft)));
}

void SpectralMatrixConfig::validate(const std::string& prefix) const {
  if (!(sampleRateHz > 0.0 && std::isfinite(sampleRateHz)))
    throw core::ConfigError(prefix + ".sample_rate_hz", "must be a positive rate",
                            "use the waveform's rate: 25 (NBR) or 450 (HBR)");
  if (nfft < 16 || nfft % 2 != 0 || nfft > 65536)
    throw core::ConfigError(prefix + ".nfft", "must be even and in [16, 65536]",
                            "use 256 at NBR (0.1 Hz bins) or 1024 at HBR (0.44 Hz bins)");
  if (!(overlap >= 0.0 && overlap <= 0.9))
    throw core::ConfigError(prefix + ".overlap", "must be in [0, 0.9]",
                            "use 0.5 (the spectra topic's Welch overlap)");
  if (averages < 1 || averages > 1024)
    throw core::ConfigError(prefix + ".averages", "must be in [1, 1024]",
                            "use 8: a spectral matrix needs several FFTs averaged to be of rank 3");
  if (minAverages < 1 || minAverages > averages)
    throw core::ConfigError(prefix + ".min_averages", "must be in [1, averages]",
                            "use about three quarters of averages (6 for 8)");
  window.validate();
}

SpectralMatrix::SpectralMatrix(const SpectralMatrixConfig& config)
    : config_(config), fft_((config.validate(), config.nfft)) {
  nfft_ = config_.nfft;
  hop_ = config_.hop();
  periodNs_ = 1e9 / config_.sampleRateHz;
  window_ = calibration::makeWindow(config_.window, nfft_);
  for (double w : window_) windowPower_ += w * w;
  for (auto& b : buffer_) b.assign(static_cast<std::size_t>(nfft_), 0.0);
  bad_.assign(static_cast<std::size_t>(nfft_), 0);
  times_.assign(static_cast<std::size_t>(nfft_), 0);
  sum_.assign(static_cast<std::size_t>(bins()), Eigen::Matrix3cd::Zero());
  out_.assign(static_cast<std::size_t>(bins()), Eigen::Matrix3cd::Zero());
  in_ = calibration::AlignedBuffer<double>(static_cast<std::size_t>(nfft_));
  for (auto& s : spec_)
    s = calibration::AlignedBuffer<std::complex<double>>(static_cast<std::size_t>(bins()));
  cell_.binHz = config_.sampleRateHz / nfft_;
  cell_.matrices = std::span<const Eigen::Matrix3cd>(out_.data(), out_.size());
}

void SpectralMatrix::reset() {
  if (segmentsInCell_ > 0) ++droppedCells_;
  restart();
  haveLast_ = false;
}

void SpectralMatrix::restart() {
  fill_ = 0;
  badCount_ = 0;
  segmentsInCell_ = 0;
  validInCell_ = 0;
  for (auto& m : sum_) m.setZero();
}

SpectralMatrix::Result SpectralMatrix::process(std::span<const Sr2Sample> in) {
  Result r;
  for (const Sr2Sample& s : in) {
    ++r.consumed;
    // A gap (or any clock step): no segment spans it; the partial cell is dropped.
    if (haveLast_ &&
        std::abs(static_cast<double>(s.time - lastTime_) - periodNs_) > 0.5 * periodNs_) {
      ++discontinuities_;
      if (segmentsInCell_ > 0) ++droppedCells_;
      restart();
    }
    haveLast_ = true;
    lastTime_ = s.time;
    const bool bad = (s.flags & config_.rejectFlags) != 0 || !std::isfinite(s.b.x()) ||
                     !std::isfinite(s.b.y()) || !std::isfinite(s.b.z());
    if (fill_ == 0 && segmentsInCell_ == 0) cellStart_ = s.time;
    buffer_[0][fill_] = s.b.x();
    buffer_[1][fill_] = s.b.y();
    buffer_[2][fill_] = s.b.z();
    bad_[fill_] = bad ? 1 : 0;
    times_[fill_] = s.time;
    badCount_ += bad ? 1 : 0;
    if (++fill_ < nfft_) continue;
    // A complete segment.
    if (badCount_ == 0) {
      transformSegment();
      ++validInCell_;
    }
    ++segmentsInCell_;
    const core::Tt2000Ns segmentEnd =
        times_[nfft_ - 1] + static_cast<core::Tt2000Ns>(std::llround(periodNs_));
    // Advance by hop: keep the last nfft - hop samples as the start of the next segment.
    const int keep = nfft_ - hop_;
    for (auto& b : buffer_) std::copy(b.begin() + hop_, b.end(), b.begin());
    std::copy(bad_.begin() + hop_, bad_.end(), bad_.begin());
    std::copy(times_.begin() + hop_, times_.end(), times_.begin());
    fill_ = keep;
    badCount_ = 0;
    for (int j = 0; j < keep; ++j) badCount_ += bad_[j];
    if (segmentsInCell_ == config_.averages) {
      cell_.start = cellStart_;
      cell_.end = segmentEnd;
      finishCell();
      cellStart_ = fill_ > 0 ? times_[0] : 0;
      r.cellReady = true;
      return r;
    }
  }
  return r;
}

void SpectralMatrix::transformSegment() {
  for (int c = 0; c < 3; ++c) {
    const std::vector<double>& b = buffer_[c];
    double mean = 0.0;
    for (double x : b) mean += x;
    mean /= nfft_;
    for (int j = 0; j < nfft_; ++j) in_[j] = (b[j] - mean) * window_[j];
    fft_.forward(in_.data(), spec_[c].data());
  }
  const int n = bins();
  for (int k = 0; k < n; ++k) {
    const std::complex<double> x = spec_[0][k], y = spec_[1][k], z = spec_[2][k];
    Eigen::Matrix3cd& m = sum_[k];
    // Upper triangle; the lower one is filled by conjugation when the cell finishes.
    m(0, 0) += std::norm(x);
    m(1, 1) += std::norm(y);
    m(2, 2) += std::norm(z);
    m(0, 1) += x * std::conj(y);
    m(0, 2) += x * std::conj(z);
    m(1, 2) += y * std::conj(z);
  }
}

void SpectralMatrix::finishCell() {
  cell_.segments = segmentsInCell_;
  cell_.validSegments = validInCell_;
  cell_.valid = validInCell_ >= config_.minAverages;
  const int n = bins();
  if (cell_.valid) {
    // One-sided density (WelchPsd): 2 |X|^2 / (fs sum w^2), DC and Nyquist not doubled.
    const double scale = 1.0 / (config_.sampleRateHz * windowPower_ * validInCell_);
    for (int k = 0; k < n; ++k) {
      const double c = (k == 0 || k == nfft_ / 2) ? scale : 2.0 * scale;
      Eigen::Matrix3cd m = sum_[k] * c;
      m(1, 0) = std::conj(m(0, 1));
      m(2, 0) = std::conj(m(0, 2));
      m(2, 1) = std::conj(m(1, 2));
      for (int d = 0; d < 3; ++d) m(d, d) = m(d, d).real();
      out_[k] = m;
    }
  } else {
    for (auto& m : out_) m.setZero();
    ++invalidCells_;
  }
  ++cellsOut_;
  segmentsInCell_ = 0;
  validInCell_ = 0;
  for (auto& m : sum_) m.setZero();
}

}  // namespace staff::monitors
