// Overlap-save correlation of a real sequence with fixed kernels, evaluated at every d-th lag.
#include "calibration/OverlapSaveCorrelator.hpp"

#include <algorithm>

#include "core/Error.hpp"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace staff::calibration {

using cd = std::complex<double>;

namespace {
#if defined(__SSE2__)
// The complex product x k of two interleaved (re, im) pairs, 16-byte aligned, as [ac - be, bc + ae]
// for x = a + ib, k = c + ie: the same roundings as the scalar expressions (a negated product added
// is the product subtracted), so both paths give the same bits.
inline __m128d complexProduct(const double* x, const double* k) {
  const __m128d xv = _mm_load_pd(x);
  const __m128d kv = _mm_load_pd(k);
  const __m128d t1 = _mm_mul_pd(xv, _mm_unpacklo_pd(kv, kv));                         // [ac, bc]
  const __m128d t2 = _mm_mul_pd(_mm_shuffle_pd(xv, xv, 1), _mm_unpackhi_pd(kv, kv));  // [be, ae]
  return _mm_add_pd(t1, _mm_xor_pd(t2, _mm_set_pd(0.0, -0.0)));
}
#endif
}  // namespace

OverlapSaveCorrelator::OverlapSaveCorrelator(int m, int d, FftEffort effort)
    : m_(m),
      md_(m / d),
      d_(d),
      full_(m, effort, FftDirections::kForward),        // kernelSpectrum() and transform()
      folded_(m / d, effort, FftDirections::kInverse),  // correlate()
      time_(static_cast<std::size_t>(m)),
      spectrum_(static_cast<std::size_t>(m / 2 + 1)),
      fold_(static_cast<std::size_t>(m / d / 2 + 1)),
      out_(static_cast<std::size_t>(m / d)) {
  STAFF_ASSERT(d >= 1 && m % d == 0 && m % 2 == 0,
               "an even FFT size that is a multiple of the decimation");
}

AlignedBuffer<cd> OverlapSaveCorrelator::kernelSpectrum(std::span<const double> k) {
  STAFF_ASSERT(k.size() <= static_cast<std::size_t>(m_), "a kernel within the FFT size");
  std::fill(time_.data(), time_.data() + m_, 0.0);
  std::copy(k.begin(), k.end(), time_.data());
  AlignedBuffer<cd> spec(static_cast<std::size_t>(m_ / 2 + 1));
  full_.forward(time_.data(), spec.data());
  // Conjugated and scaled by 1/m, the inverse's normalisation (exact for the power-of-two sizes
  // of Nshift 1 and 2), so that correlate() copies the inverse out as it is.
  const double scale = 1.0 / m_;
  for (int i = 0; i <= m_ / 2; ++i)
    spec[static_cast<std::size_t>(i)] = std::conj(spec[static_cast<std::size_t>(i)]) * scale;
  return spec;
}

// The products are written out in real arithmetic: the same operations as std::complex's operator*
// for finite values (bit for bit), without its NaN recovery branch, which kept the loop scalar
// (perf: 11 % of the CAA HBR deconvolver in this loop before).
void OverlapSaveCorrelator::correlate(const AlignedBuffer<cd>& x, const AlignedBuffer<cd>& k,
                                      int first, int count, double* dst) {
  const int m = m_, md = md_, d = d_;
  const int half = m / 2;
  const double* xr = reinterpret_cast<const double*>(x.data());
  const double* kr = reinterpret_cast<const double*>(k.data());
  double* fr = reinterpret_cast<double*>(fold_.data());
  if (d == 1) {
#if defined(__SSE2__)
    for (int n = 0; n <= half; ++n)
      _mm_store_pd(fr + 2 * n, complexProduct(xr + 2 * n, kr + 2 * n));
#else
    for (int n = 0; n <= half; ++n) {
      const double a = xr[2 * n], b = xr[2 * n + 1], c = kr[2 * n], e = kr[2 * n + 1];
      fr[2 * n] = a * c - b * e;
      fr[2 * n + 1] = a * e + b * c;
    }
#endif
  } else if (d == 2) {
    // md = m/2: fold[n] = P[n] + P[n + m/2], the second above m/2 for n > 0 (conj(P[m/2 - n])).
    auto prod = [&](int i, double& pr, double& pi) {
      const double a = xr[2 * i], b = xr[2 * i + 1], c = kr[2 * i], e = kr[2 * i + 1];
      pr = a * c - b * e;
      pi = a * e + b * c;
    };
    double pr0, pi0, pr1, pi1;
    prod(0, pr0, pi0);
    prod(half, pr1, pi1);
    fr[0] = pr0 + pr1;
    fr[1] = pi0 + pi1;
#if defined(__SSE2__)
    const __m128d conjugate = _mm_set_pd(-0.0, 0.0);  // flips the sign of the imaginary lane
    for (int n = 1; n <= md / 2; ++n) {
      const int j = half - n;
      const __m128d pn = complexProduct(xr + 2 * n, kr + 2 * n);
      const __m128d pj = complexProduct(xr + 2 * j, kr + 2 * j);
      _mm_store_pd(fr + 2 * n, _mm_add_pd(pn, _mm_xor_pd(pj, conjugate)));
    }
#else
    for (int n = 1; n <= md / 2; ++n) {
      const int j = half - n;
      const double a = xr[2 * n], b = xr[2 * n + 1], c = kr[2 * n], e = kr[2 * n + 1];
      const double a1 = xr[2 * j], b1 = xr[2 * j + 1], c1 = kr[2 * j], e1 = kr[2 * j + 1];
      fr[2 * n] = (a * c - b * e) + (a1 * c1 - b1 * e1);
      fr[2 * n + 1] = (a * e + b * c) - (a1 * e1 + b1 * c1);
    }
#endif
  } else {
    for (int n = 0; n <= md / 2; ++n) {
      double zr = 0.0, zi = 0.0;
      for (int l = 0; l < d; ++l) {
        const int idx = n + l * md;
        const int src = idx <= half ? idx : m - idx;
        const double a = xr[2 * src], b = xr[2 * src + 1], c = kr[2 * src], e = kr[2 * src + 1];
        const double pr = a * c - b * e, pi = a * e + b * c;
        zr += pr;
        zi += idx <= half ? pi : -pi;
      }
      fr[2 * n] = zr;
      fr[2 * n + 1] = zi;
    }
  }
  folded_.inverse(fold_.data(), out_.data());
  std::copy(out_.data() + first, out_.data() + first + count, dst);
}

}  // namespace staff::calibration
