// FFTW wrappers.
#include "calibration/Fft.hpp"

#include <fftw3.h>
#include <stdlib.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>

#include "core/Error.hpp"
#include "core/Sha256.hpp"

namespace staff::calibration {
namespace {
std::mutex& plannerMutex() {
  static std::mutex m;
  return m;
}
constexpr const char* kWisdomMagic = "staff-sc fftw wisdom v1";
constexpr std::uintmax_t kMaxWisdomBytes = 64u << 20;  // far above any real wisdom (a few KiB)

// FFTW's wisdom as text (the planner lock held).
std::string exportWisdomLocked() {
  char* text = fftw_export_wisdom_to_string();
  if (!text) return {};
  std::string s(text);
  free(text);  // FFTW: "the caller is responsible for deallocating the string with free"
  return s;
}

// The wisdom this process and the file last agreed on: exportWisdomFile writes only when FFTW's
// wisdom differs from it (something new was planned). Guarded by the planner lock.
std::string& syncedWisdom() {
  static std::string s;
  return s;
}

std::string header() {
  return std::string(kWisdomMagic) + "\nbuild: " + wisdomBuildId() +
         "\nmachine: " + wisdomMachineId() + "\n";
}

// Reads a wisdom file and checks its header: the FFTW text, or a status saying why not.
WisdomFileStatus readWisdomFile(const std::string& path, std::string& fftwText) {
  WisdomFileStatus st;
  st.path = path;
  std::error_code ec;
  const bool exists = std::filesystem::exists(path, ec);
  if (!exists) {
    st.kind = WisdomFileStatus::Kind::kAbsent;
    st.message = "fftw wisdom: no file " + path + " yet: plans are measured and written there";
    return st;
  }
  const auto size = std::filesystem::file_size(path, ec);
  std::ifstream in(path, std::ios::binary);
  if (ec || !in) {
    st.kind = WisdomFileStatus::Kind::kUnreadable;
    st.message = "fftw wisdom: cannot read " + path + ": ignored, plans are measured afresh";
    return st;
  }
  if (size > kMaxWisdomBytes) {
    st.kind = WisdomFileStatus::Kind::kCorrupt;
    st.message = "fftw wisdom: " + path + " is " + std::to_string(size) +
                 " octets, not a wisdom file: ignored";
    return st;
  }
  std::string magic, build, machine;
  std::getline(in, magic);
  std::getline(in, build);
  std::getline(in, machine);
  if (magic != kWisdomMagic || build.rfind("build: ", 0) != 0 ||
      machine.rfind("machine: ", 0) != 0) {
    st.kind = WisdomFileStatus::Kind::kCorrupt;
    st.message = "fftw wisdom: " + path + " is not a wisdom file of this program (no '" +
                 kWisdomMagic + "' header): ignored, plans are measured afresh";
    return st;
  }
  if (build.substr(7) != wisdomBuildId()) {
    st.kind = WisdomFileStatus::Kind::kOtherBuild;
    st.message = "fftw wisdom: " + path + " was written by another FFTW build (" + build.substr(7) +
                 "; this is " + wisdomBuildId() +
                 "): ignored, plans are measured afresh and the file replaced";
    return st;
  }
  if (machine.substr(9) != wisdomMachineId()) {
    st.kind = WisdomFileStatus::Kind::kOtherMachine;
    st.message = "fftw wisdom: " + path + " was measured on another processor (" +
                 machine.substr(9) + "; this is " + wisdomMachineId() +
                 "): ignored, plans are measured afresh and the file replaced";
    return st;
  }
  std::stringstream rest;
  rest << in.rdbuf();
  fftwText = rest.str();
  st.kind = WisdomFileStatus::Kind::kLoaded;
  return st;
}

// Imports FFTW text; on failure restores the wisdom held before (FFTW's importer may have taken
// part of it). The planner lock held.
bool importTextLocked(const std::string& text) {
  const std::string before = exportWisdomLocked();
  if (fftw_import_wisdom_from_string(text.c_str()) != 0) return true;
  fftw_forget_wisdom();
  if (!before.empty()) fftw_import_wisdom_from_string(before.c_str());
  return false;
}

}  // namespace

std::string wisdomBuildId() {
  return std::string(fftw_version) + " " + fftw_cc + " " + fftw_codelet_optim;
}

std::string wisdomMachineId() {
  static const std::string id = [] {
    std::ifstream in("/proc/cpuinfo");
    std::string line, vendor, model, flags;
    while (std::getline(in, line)) {
      auto value = [&](const char* key, std::string& out) {
        if (out.empty() && line.rfind(key, 0) == 0) {
          const auto colon = line.find(':');
          if (colon != std::string::npos)
            out = line.substr(colon + (colon + 1 < line.size() ? 2 : 1));
        }
      };
      value("vendor_id", vendor);
      value("model name", model);
      value("flags", flags);
    }
    if (model.empty() && flags.empty()) return std::string("unknown processor");
    // The feature flags decide which FFTW codelets (SSE2, AVX, ...) can run and which are fastest.
    return vendor + " " + model + ", cpu flags sha256 " + core::sha256Hex(flags).substr(0, 16);
  }();
  return id;
}

std::string defaultWisdomPath() {
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg)
    return (std::filesystem::path(xdg) / "staff" / "fftw-wisdom").string();
  if (const char* home = std::getenv("HOME"); home && *home)
    return (std::filesystem::path(home) / ".cache" / "staff" / "fftw-wisdom").string();
  return {};
}

std::string resolveWisdomPath(const std::string& configured) {
  if (configured == "off") return {};
  return configured.empty() ? defaultWisdomPath() : configured;
}

WisdomFileStatus importWisdomFile(const std::string& path) {
  if (path.empty()) {
    WisdomFileStatus st;
    st.message =
        "fftw wisdom: off (FFTW_ESTIMATE plans, fft.wisdom_file off, or no cache directory)";
    return st;
  }
  std::string text;
  WisdomFileStatus st = readWisdomFile(path, text);
  std::lock_guard<std::mutex> lock(plannerMutex());
  if (st.kind == WisdomFileStatus::Kind::kLoaded) {
    if (importTextLocked(text)) {
      st.message = "fftw wisdom: loaded " + path;
    } else {
      st.kind = WisdomFileStatus::Kind::kCorrupt;
      st.message = "fftw wisdom: FFTW refused the content of " + path +
                   " (damaged or edited): ignored, plans are measured afresh and the file replaced";
    }
  }
  syncedWisdom() =
      st.kind == WisdomFileStatus::Kind::kLoaded ? exportWisdomLocked() : std::string("(none)");
  return st;
}

WisdomSaveResult exportWisdomFile(const std::string& path) {
  WisdomSaveResult r;
  if (path.empty()) {
    r.message = "fftw wisdom: off";
    return r;
  }
  std::lock_guard<std::mutex> lock(plannerMutex());
  std::string now = exportWisdomLocked();
  if (now == syncedWisdom()) {
    r.message = "fftw wisdom: nothing new planned";
    return r;
  }
  // Another process may have written plans since this one read the file: keep them too.
  std::string other;
  if (readWisdomFile(path, other).kind == WisdomFileStatus::Kind::kLoaded &&
      importTextLocked(other))
    now = exportWisdomLocked();
  const std::filesystem::path target(path);
  std::error_code ec;
  if (target.has_parent_path()) std::filesystem::create_directories(target.parent_path(), ec);
  std::string tmp = path + ".tmp.XXXXXX";
  const int fd = mkstemp(tmp.data());
  if (fd < 0) {
    r.failed = true;
    r.message = "fftw wisdom: cannot create a file next to " + path + ": not saved";
    return r;
  }
  const std::string content = header() + now;
  std::size_t done = 0;
  while (done < content.size()) {
    const ssize_t n = ::write(fd, content.data() + done, content.size() - done);
    if (n <= 0) break;
    done += static_cast<std::size_t>(n);
  }
  const bool ok = done == content.size() && ::fsync(fd) == 0;
  ::close(fd);
  if (!ok || std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    r.failed = true;
    r.message = "fftw wisdom: cannot write " + path + ": not saved";
    return r;
  }
  syncedWisdom() = now;
  r.written = true;
  r.message = "fftw wisdom: saved " + path;
  return r;
}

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

RealFft::RealFft(int n, FftEffort effort, FftDirections directions) : n_(n) {
  STAFF_ASSERT(n >= 2, "FFT size must be at least 2");
  AlignedBuffer<double> r(static_cast<std::size_t>(n));
  AlignedBuffer<std::complex<double>> c(static_cast<std::size_t>(n / 2 + 1));
  const unsigned flags = (effort == FftEffort::kMeasure ? FFTW_MEASURE : FFTW_ESTIMATE);
  const bool forward = directions != FftDirections::kInverse;
  const bool inverse = directions != FftDirections::kForward;
  std::lock_guard<std::mutex> lock(plannerMutex());
  if (forward)
    forward_ = fftw_plan_dft_r2c_1d(n, r.data(), reinterpret_cast<fftw_complex*>(c.data()), flags);
  if (inverse)
    inverse_ = fftw_plan_dft_c2r_1d(n, reinterpret_cast<fftw_complex*>(c.data()), r.data(), flags);
  STAFF_ASSERT((forward_ != nullptr) == forward && (inverse_ != nullptr) == inverse,
               "FFTW could not make a plan");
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
  STAFF_ASSERT(forward_ != nullptr, "a RealFft made with its forward plan");
  // FFTW's new-array interface: buffers must be aligned like the planning ones (AlignedBuffer).
  fftw_execute_dft_r2c(static_cast<fftw_plan>(forward_), const_cast<double*>(in),
                       reinterpret_cast<fftw_complex*>(out));
}

void RealFft::inverse(std::complex<double>* in, double* out) const {
  STAFF_ASSERT(inverse_ != nullptr, "a RealFft made with its inverse plan");
  fftw_execute_dft_c2r(static_cast<fftw_plan>(inverse_), reinterpret_cast<fftw_complex*>(in), out);
}

}  // namespace staff::calibration
