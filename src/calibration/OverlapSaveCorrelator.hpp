// Overlap-save correlation of a real sequence with fixed kernels, evaluated at every d-th lag.
#pragma once

#include <complex>
#include <span>

#include "calibration/Fft.hpp"

namespace staff::calibration {

// One FFT size m and decimation d (m a multiple of d): for a sequence X of m samples (the time
// buffer, zero padded) and a kernel K of at most m taps,
//   out[t] = sum_j K_j X[t d + j]   for t = first .. first + count - 1,
// which is exact (no wrap-around) for t d + len(K) <= m. The product spectrum X K* is folded into
// md = m / d bins (decimation by d in time is aliasing in frequency: fold[n] = sum_l P[n + l md],
// with P[m - i] = conj(P[i]) above m/2) and inverted at size md, so only the lags needed are
// computed. Each sequence is transformed once (transform()) and correlated with any number of
// kernels. Holds two FFTW plans (m and md) and m + 2 (m/2 + 1) + md + md/2 + 1 doubles of scratch;
// allocates nothing after construction except kernelSpectrum's result. Not thread-safe.
class OverlapSaveCorrelator {
 public:
  OverlapSaveCorrelator(int m, int d, FftEffort effort);

  int size() const { return m_; }         // m
  int foldedSize() const { return md_; }  // md = m / d
  int decimation() const { return d_; }   // d

  // K's conjugate spectrum scaled by 1/m (the inverse's normalisation, exact for power-of-two m),
  // m/2 + 1 bins. k.size() <= m. Uses the time buffer.
  AlignedBuffer<std::complex<double>> kernelSpectrum(std::span<const double> k);
  // The time buffer (m doubles): fill it, then transform().
  double* time() { return time_.data(); }
  // The time buffer's spectrum into the spectrum slot.
  void transform() { full_.forward(time_.data(), spectrum_.data()); }
  const AlignedBuffer<std::complex<double>>& spectrum() const { return spectrum_; }
  // out[t] (above) for t = first .. first + count - 1 into dst[0 .. count), from x (a sequence's
  // spectrum, usually spectrum()) and k (kernelSpectrum(K)). first + count <= md.
  void correlate(const AlignedBuffer<std::complex<double>>& x,
                 const AlignedBuffer<std::complex<double>>& k, int first, int count, double* dst);

 private:
  int m_ = 0;                                     // FFT size
  int md_ = 0;                                    // m / d: size of the folded inverse
  int d_ = 1;                                     // decimation of the lags
  RealFft full_;                                  // size m
  RealFft folded_;                                // size md
  AlignedBuffer<double> time_;                    // one sequence in the time domain, m
  AlignedBuffer<std::complex<double>> spectrum_;  // its spectrum, m/2 + 1
  AlignedBuffer<std::complex<double>> fold_;      // folded product spectrum, md/2 + 1
  AlignedBuffer<double> out_;                     // folded inverse, md
};

}  // namespace staff::calibration
