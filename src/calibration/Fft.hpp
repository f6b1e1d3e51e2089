// RAII wrappers of FFTW plans and aligned buffers (real-to-complex and complex-to-real).
#pragma once

#include <complex>
#include <cstddef>
#include <memory>
#include <span>

namespace staff::calibration {

// FFTW-aligned storage that frees itself.
template <class T>
class AlignedBuffer {
 public:
  AlignedBuffer() = default;
  explicit AlignedBuffer(std::size_t n);
  T* data() { return ptr_.get(); }
  const T* data() const { return ptr_.get(); }
  std::size_t size() const { return size_; }
  std::span<T> span() { return {data(), size_}; }
  T& operator[](std::size_t i) { return ptr_.get()[i]; }
  const T& operator[](std::size_t i) const { return ptr_.get()[i]; }

 private:
  struct Free {
    void operator()(T* p) const;
  };
  std::unique_ptr<T, Free> ptr_;  // fftw_malloc'd, SIMD-aligned
  std::size_t size_ = 0;
};

enum class FftEffort { kEstimate, kMeasure };

// One real transform size n: forward r2c (n reals -> n/2+1 complex) and inverse c2r (unnormalised,
// so inverse(forward(x)) = n x). The plans work on any AlignedBuffer of the right sizes.
// Plan creation is serialised by a global lock (FFTW's planner is not thread-safe); execution is
// thread-safe for distinct buffers.
class RealFft {
 public:
  explicit RealFft(int n, FftEffort effort = FftEffort::kEstimate);
  ~RealFft();
  RealFft(const RealFft&) = delete;
  RealFft& operator=(const RealFft&) = delete;
  RealFft(RealFft&&) noexcept;
  RealFft& operator=(RealFft&&) noexcept;

  int size() const { return n_; }
  int bins() const { return n_ / 2 + 1; }
  // in: n reals; out: n/2+1 complex (may alias nothing).
  void forward(const double* in, std::complex<double>* out) const;
  // in: n/2+1 complex (destroyed); out: n reals.
  void inverse(std::complex<double>* in, double* out) const;

 private:
  int n_ = 0;
  void* forward_ = nullptr;  // fftw_plan r2c
  void* inverse_ = nullptr;  // fftw_plan c2r
};

}  // namespace staff::calibration
