#include "pipeline/GseHighPass.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "core/Error.hpp"

namespace staff::pipeline {
namespace {

bool finite(const Eigen::Vector3d& v) {
  return v.allFinite();
}

// Boxcar cascade response at f for length m.
double lowPass(double f, double fs, int m, int stages) {
  const double s = std::sin(std::numbers::pi * f / fs);
  const double h = std::abs(s) < 1e-300 ? 1.0 : std::sin(std::numbers::pi * f * m / fs) / (m * s);
  return std::pow(h, stages);
}

// The -3 dB frequency of 1 - lowPass for length m (bisection: 1 - H rises from 0 at DC).
double minus3dB(double fs, int m, int stages) {
  const double target = 1.0 / std::numbers::sqrt2;
  double lo = 0.0, hi = fs / m;  // 1 - H reaches 1 at the first null fs / m
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (lo + hi);
    (1.0 - lowPass(mid, fs, m, stages) < target ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

LinearPhaseHighPass::LinearPhaseHighPass(double cutoffHz, double sampleRateHz) : fs_(sampleRateHz) {
  if (!(sampleRateHz > 0.0) || !(cutoffHz > 0.0) || !(cutoffHz < 0.25 * sampleRateHz))
    throw core::ConfigError("calibration.gse_high_pass_hz",
                            "must be in (0, fs/4); got " + std::to_string(cutoffHz) + " Hz at fs " +
                                std::to_string(sampleRateHz) + " Hz",
                            "use 0.6 (paper 5.7) or 0 (off)");
  // The -3 dB frequency scales as fs / M: start from the estimate and keep the best odd length.
  const double x = minus3dB(1.0, 101, kStages) * 101.0;  // cutoff * M / fs, nearly independent of M
  const int estimate = static_cast<int>(std::lround(x * sampleRateHz / cutoffHz)) | 1;
  m_ = 3;
  double best = std::numeric_limits<double>::infinity();
  for (int m = std::max(3, estimate - 4); m <= estimate + 4; m += 2) {
    const double fc = minus3dB(sampleRateHz, m, kStages);
    if (std::abs(fc - cutoffHz) < best) {
      best = std::abs(fc - cutoffHz);
      m_ = m;
      cutoffHz_ = fc;
    }
  }
  delay_ = kStages * (m_ - 1) / 2;
  for (Boxcar& b : stages_) {
    b.ring.assign(static_cast<std::size_t>(m_), Eigen::Vector3d::Zero());
    b.bad.assign(static_cast<std::size_t>(m_), false);
  }
  delayLine_.assign(static_cast<std::size_t>(delay_ + 1), Eigen::Vector3d::Zero());
}

double LinearPhaseHighPass::response(double f) const {
  return 1.0 - lowPass(f, fs_, m_, kStages);
}

void LinearPhaseHighPass::Boxcar::prime(const Eigen::Vector3d& x, int m) {
  const bool isBad = !finite(x);
  const Eigen::Vector3d v = isBad ? Eigen::Vector3d::Zero() : x;
  std::fill(ring.begin(), ring.end(), v);
  std::fill(bad.begin(), bad.end(), isBad);
  sum = v * m;
  badCount = isBad ? m : 0;
  pos = 0;
}

Eigen::Vector3d LinearPhaseHighPass::Boxcar::push(const Eigen::Vector3d& x, int m) {
  const auto i = static_cast<std::size_t>(pos);
  const bool isBad = !finite(x);
  const Eigen::Vector3d v = isBad ? Eigen::Vector3d::Zero() : x;
  sum += v - ring[i];
  badCount += (isBad ? 1 : 0) - (bad[i] ? 1 : 0);
  ring[i] = v;
  bad[i] = isBad;
  if (++pos == m) {  // once per M samples: the exact sum again, so rounding cannot accumulate
    pos = 0;
    sum.setZero();
    for (const Eigen::Vector3d& r : ring) sum += r;
  }
  if (badCount > 0) return Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  return sum / m;
}

void LinearPhaseHighPass::prime(const Eigen::Vector3d& x) {
  for (Boxcar& b : stages_) b.prime(x, m_);
  const Eigen::Vector3d v =
      finite(x) ? x : Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  std::fill(delayLine_.begin(), delayLine_.end(), v);
  delayPos_ = 0;
  primed_ = true;
}

Eigen::Vector3d LinearPhaseHighPass::push(const Eigen::Vector3d& x) {
  if (!primed_) prime(x);
  Eigen::Vector3d y = x;
  for (Boxcar& b : stages_) y = b.push(y, m_);
  // The delay line holds x[n - D .. n]; after the write, the next slot holds x[n - D], the centre
  // of the low-pass window.
  delayLine_[static_cast<std::size_t>(delayPos_)] = x;
  delayPos_ = (delayPos_ + 1) % (delay_ + 1);
  return delayLine_[static_cast<std::size_t>(delayPos_)] - y;
}

}  // namespace staff::pipeline
