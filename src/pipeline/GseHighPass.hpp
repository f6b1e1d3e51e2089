// The optional high-pass applied to the SR2 waveform (step 4) before the rotation to GSE (paper
// 5.7, docs/frames.md 7): a linear-phase FIR, the input delayed minus a cascade of boxcar means.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace staff::pipeline {

// y[n - D] = x[n - D] - (B_M * ... * B_M)(x)[n], K boxcars B_M of odd length M, D = K (M - 1) / 2.
// The low-pass is symmetric about n - D, so the high-pass has exactly zero phase once the delay D
// is taken out: H(f) = 1 - (sin(pi f M / fs) / (M sin(pi f / fs)))^K, real. It removes DC exactly;
// with K = 4 its pass-band ripple is below 0.25% (the fourth power of the boxcar's first side
// lobe). M is the odd length whose -3 dB frequency is closest to the requested cut-off (cutoffHz()
// gives the one obtained). O(K) per sample with running sums, refreshed exactly every M samples so
// rounding never accumulates over months. A non-finite input makes the outputs whose windows hold
// it NaN, nothing more.
class LinearPhaseHighPass {
 public:
  static constexpr int kStages = 4;

  LinearPhaseHighPass(double cutoffHz, double sampleRateHz);

  int delay() const { return delay_; }
  int boxcarLength() const { return m_; }
  double cutoffHz() const { return cutoffHz_; }
  // |H(f)| at frequency f (real and >= 0 below fs/2 except in the stop band's tiny side lobes).
  double response(double f) const;

  // Forgets the history. The next push primes the filter as if its value had been there forever
  // (a constant extension of the segment to the left).
  void reset() { primed_ = false; }
  // Takes x[n]; returns the high-passed value of x[n - D] (with the left extension, the first D
  // returns belong to virtual samples before the first one).
  Eigen::Vector3d push(const Eigen::Vector3d& x);

 private:
  struct Boxcar {
    std::vector<Eigen::Vector3d> ring;  // the last M inputs (non-finite ones stored as 0)
    std::vector<bool> bad;              // which of them were non-finite
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int badCount = 0;
    int pos = 0;
    Eigen::Vector3d push(const Eigen::Vector3d& x, int m);
    void prime(const Eigen::Vector3d& x, int m);
  };
  void prime(const Eigen::Vector3d& x);

  double fs_;
  int m_;
  int delay_;
  double cutoffHz_;
  bool primed_ = false;
  Boxcar stages_[kStages];
  std::vector<Eigen::Vector3d> delayLine_;  // the last D + 1 inputs
  int delayPos_ = 0;
};

}  // namespace staff::pipeline
