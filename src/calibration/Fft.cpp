// FFTW wrappers.
#include "calibration/Fft.hpp"

#include <fftw3.h>

#include <mutex>

#include "core/Error.hpp"

namespace staff::calibration {
namespace {
std::mutex& plannerMutex() {
  static std::mutex m;
  return m;
}
}  // namespace

template <class T>
AlignedBuffer<T>::AlignedBuffer(std::size_t n)
    : ptr_(static_cast<T*>(fftw_malloc(sizeof(T) * (n == 0 ? 1 : n)))), size_(n) {
  STAFF_ASSERT(ptr_ != nullptr, "fftw_malloc failed");
  for (std::size_t i = 0; i < n; ++i) ptr_.get()[i] = T{};
}

template <class T>
void AlignedBuffer<T>::Free::operator()(T* p) const {
  fftw_free(p);
}

template class AlignedBuffer<double>;
template class AlignedBuffer<std::complex<double>>;

RealFft::RealFft(int n, FftEffort effort) : n_(n) {
  STAFF_ASSERT(n >= 2, "FFT size must be at least 2");
  AlignedBuffer<double> r(static_cast<std::size_t>(n));
  AlignedBuffer<std::complex<double>> c(static_cast<std::size_t>(n / 2 + 1));
  const unsigned flags = (effort == FftEffort::kMeasure ? FFTW_MEASURE : FFTW_ESTIMATE);
  std::lock_guard<std::mutex> lock(plannerMutex());
  forward_ = fftw_plan_dft_r2c_1d(n, r.data(), reinterpret_cast<fftw_complex*>(c.data()), flags);
  inverse_ = fftw_plan_dft_c2r_1d(n, reinterpret_cast<fftw_complex*>(c.data()), r.data(), flags);
  STAFF_ASSERT(forward_ != nullptr && inverse_ != nullptr, "FFTW could not make a plan");
}

RealFft::~RealFft() {
  std::lock_guard<std::mutex> lock(plannerMutex());
  if (forward_) fftw_destroy_plan(static_cast<fftw_plan>(forward_));
  if (inverse_) fftw_destroy_plan(static_cast<fftw_plan>(inverse_));
}

RealFft::RealFft(RealFft&& o) noexcept : n_(o.n_), forward_(o.forward_), inverse_(o.inverse_) {
  o.forward_ = o.inverse_ = nullptr;
}

RealFft& RealFft::operator=(RealFft&& o) noexcept {
  if (this != &o) {
    std::swap(n_, o.n_);
    std::swap(forward_, o.forward_);
    std::swap(inverse_, o.inverse_);
  }
  return *this;
}

void RealFft::forward(const double* in, std::complex<double>* out) const {
  // FFTW's new-array interface: buffers must be aligned like the planning ones (AlignedBuffer).
  fftw_execute_dft_r2c(static_cast<fftw_plan>(forward_), const_cast<double*>(in),
                       reinterpret_cast<fftw_complex*>(out));
}

void RealFft::inverse(std::complex<double>* in, double* out) const {
  fftw_execute_dft_c2r(static_cast<fftw_plan>(inverse_), reinterpret_cast<fftw_complex*>(in), out);
}

}  // namespace staff::calibration
