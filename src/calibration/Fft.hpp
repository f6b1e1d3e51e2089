// RAII wrappers of FFTW plans and aligned buffers (real-to-complex and complex-to-real).
#pragma once

#include <complex>
#include <cstddef>
#include <memory>
#include <span>
#include <string>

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
// The plans a RealFft makes: both, or the one direction its user executes (each plan costs its
// planning time at start-up, milliseconds for the block sizes even with FFTW_ESTIMATE).
enum class FftDirections { kBoth, kForward, kInverse };

// One real transform size n: forward r2c (n reals -> n/2+1 complex) and inverse c2r (unnormalised,
// so inverse(forward(x)) = n x). The plans work on any AlignedBuffer of the right sizes.
// Plan creation is serialised by a global lock (FFTW's planner is not thread-safe); execution is
// thread-safe for distinct buffers.
class RealFft {
 public:
  // forward() needs directions kBoth or kForward, inverse() kBoth or kInverse.
  explicit RealFft(int n, FftEffort effort = FftEffort::kEstimate,
                   FftDirections directions = FftDirections::kBoth);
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

// FFTW wisdom (FFTW's record of the plans it measured, FFTW manual 4.7) kept in a file, so that a
// second run of any command plans nothing new. The file is FFTW's exported text behind a header
// naming the FFTW build and the machine it was measured on: FFTW itself refuses wisdom of another
// FFTW version or configuration (fftw_import_wisdom fails), but accepts that of another machine,
// whose plans are then valid but not the fastest there (FFTW manual 3.3.1, "Caveats in Using
// Wisdom"); the header catches both. A file that cannot be used is ignored with a warning, and the
// process plans afresh. Import and export hold the planner lock.
struct WisdomFileStatus {
  enum class Kind {
    kLoaded,        // imported
    kAbsent,        // no file yet (first run): plans are measured and the file written afterwards
    kDisabled,      // no path configured ("off", or no cache directory known)
    kUnreadable,    // exists but cannot be read
    kCorrupt,       // not a wisdom file of this project, or FFTW refused its content
    kOtherBuild,    // written by another FFTW version or configuration
    kOtherMachine,  // written on another processor
  };
  Kind kind = Kind::kDisabled;
  std::string path;
  std::string message;  // one line for the log: what happened and, for a warning, why
  bool warning() const {
    return kind == Kind::kUnreadable || kind == Kind::kCorrupt || kind == Kind::kOtherBuild ||
           kind == Kind::kOtherMachine;
  }
};

// $XDG_CACHE_HOME/staff/fftw-wisdom, else $HOME/.cache/staff/fftw-wisdom; empty when neither is
// set.
std::string defaultWisdomPath();
// A configured value to a path: "" is the default path, "off" is none (empty).
std::string resolveWisdomPath(const std::string& configured);
// Imports the file's wisdom into this process (merged with what it has). Never throws.
WisdomFileStatus importWisdomFile(const std::string& path);
// Writes this process's wisdom to `path` when it holds plans the file did not have: the file's
// current content is imported first (another process may have added plans since), then the whole
// is written to a temporary file in the same directory and renamed over it, so that concurrent
// writers never leave a partial file. `written` false: nothing new was planned (or no path), or the
// write failed (message says which). Never throws.
struct WisdomSaveResult {
  bool written = false;
  bool failed = false;
  std::string message;
};
WisdomSaveResult exportWisdomFile(const std::string& path);
// The identity written in the file's header (FFTW version and build; processor), for tests.
std::string wisdomBuildId();
std::string wisdomMachineId();

}  // namespace staff::calibration
