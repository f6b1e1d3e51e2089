// Kernel design.
#include "calibration/KernelDesign.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <mutex>
#include <numbers>
#include <optional>
#include <sstream>

#include "calibration/Fft.hpp"
#include "calibration/LeastSquaresKernel.hpp"
#include "calibration/TransferFunctionSet.hpp"
#include "core/Error.hpp"

namespace staff::calibration {

std::complex<double> effectiveAlpha(const TransferFunction& tf, const CalibrationParams& params,
                                    double f) {
  std::complex<double> a = tf.evaluate(f, params.interpolation);
  if (params.minGainVPerNt > 0.0 && std::abs(a) < params.minGainVPerNt) {
    a = std::abs(a) > 0.0 ? a * (params.minGainVPerNt / std::abs(a))
                          : std::complex<double>(params.minGainVPerNt);
  }
  return a;
}

namespace {

std::vector<double> fitWeightFor(const CalibrationParams& p, double fs,
                                 const std::vector<double>& window) {
  if (p.fitWindow.kind == FitWindowKind::kKernelWindow) return window;
  const int n = p.nkern;
  const double width = p.fitWindow.widthSeconds() * fs;  // samples
  std::vector<double> u(static_cast<std::size_t>(n));
  for (int j = 0; j < n; ++j) {
    const double t = j - (n - 1) / 2.0;
    double v = 0.0;
    if (p.fitWindow.kind == FitWindowKind::kGaussian) {
      v = std::exp(-0.5 * (t / width) * (t / width));
    } else {
      const double x = t / (width > 0.0 ? width : static_cast<double>(n));  // -1/2 .. 1/2 inside
      const double a = 2.0 * std::numbers::pi * x;
      if (std::abs(x) <= 0.5) {
        switch (p.fitWindow.kind) {
          case FitWindowKind::kBlackman:
            v = 0.42 + 0.5 * std::cos(a) + 0.08 * std::cos(2.0 * a);
            break;
          case FitWindowKind::kKaiser: {
            // Without its pedestal 1 / I0(beta): zero at the ends, so that the side lobes fall as
            // 1 / f^2 far from the spin frequency (a plain Kaiser's fall as 1 / f).
            const double beta = p.fitWindow.kaiserBeta;
            v = (std::cyl_bessel_i(0.0, beta * std::sqrt(std::max(0.0, 1.0 - 4.0 * x * x))) - 1.0) /
                (std::cyl_bessel_i(0.0, beta) - 1.0);
            break;
          }
          default:
            v = 0.5 + 0.5 * std::cos(a);
            break;  // Hann
        }
      }
    }
    u[static_cast<std::size_t>(j)] = v;
  }
  return u;
}

// The span's Kaiser comb and the effective weight's second moment (KernelSet::fitMoment2).
void setFitSpan(const CalibrationParams& p, double fs, KernelSet& k) {
  const int n = p.nkern;
  double sum = 0.0, second = 0.0;  // of u alone, in the order SpinToneTracker summed it
  for (int j = 0; j < n; ++j) {
    const double tau = (j - (n - 1) / 2.0) / fs;
    sum += k.fitWeight[static_cast<std::size_t>(j)];
    second += k.fitWeight[static_cast<std::size_t>(j)] * tau * tau;
  }
  k.fitMoment2 = second / sum;
  k.windowFitMoment2 = k.fitMoment2;
  const int m = p.fitSpan.halfTaps(fs, p.nshift);
  if (m == 0) return;
  k.fitSpanStep = p.fitSpan.stepWindows(fs, p.nshift);
  const double beta = p.fitSpan.kaiserBeta;
  double total = 0.0, spread = 0.0;
  for (int i = -m; i <= m; ++i) {
    const double x = static_cast<double>(i) / (m + 1);
    const double c = std::cyl_bessel_i(0.0, beta * std::sqrt(1.0 - x * x));
    k.fitSpanTaps.push_back(c);
    total += c;
    const double shift = static_cast<double>(i) * k.fitSpanStep * p.nshift / fs;  // s
    spread += c * shift * shift;
  }
  for (double& c : k.fitSpanTaps) c /= total;
  // u is symmetric about the window centre and the comb about m = 0: the cross terms vanish.
  k.fitMoment2 += spread / total;
}

}  // namespace

namespace {

using ComponentTaps = std::array<std::vector<std::vector<double>>, 3>;

// designKernels; the least-squares taps taken from `taps` when given (the disk cache).
KernelSet designWith(const CalibrationParams& params, double fs,
                     const std::array<const TransferFunction*, 3>& tfs, ComponentTaps* taps) {
  params.validate(fs);
  KernelSet k;
  k.params = params;
  k.sampleRateHz = fs;
  const int n = params.nkern;
  k.window = makeWindow(params.window, n);
  k.fitWeight = fitWeightFor(params, fs, k.window);
  setFitSpan(params, fs, k);
  const double fMax = params.fMaxFor(fs);
  // The impulse responses' inverse transform (the least-squares design needs none: its plan cost
  // 1 % of a whole `staff calibrate` for nothing).
  std::optional<RealFft> fft;
  if (params.kernelDesign != KernelDesign::kLeastSquares)
    fft.emplace(n, FftEffort::kEstimate, FftDirections::kInverse);
  AlignedBuffer<std::complex<double>> spec(static_cast<std::size_t>(n / 2 + 1));
  AlignedBuffer<double> real(static_cast<std::size_t>(n));
  for (int comp = 0; comp < 3; ++comp) {
    STAFF_ASSERT(tfs[comp] != nullptr, "a transfer function per component");
    tfs[comp]->requireCoverage(params.fCutHz, fMax);
    ComponentKernel& ck = k.components[comp];
    ck.inverseResponse.assign(static_cast<std::size_t>(n / 2 + 1), 0.0);
    for (int b = 0; b <= n / 2; ++b) {
      const double f = b * fs / n;
      if (f >= params.fCutHz && f <= fMax)
        ck.inverseResponse[b] = 1.0 / effectiveAlpha(*tfs[comp], params, f);
    }
    if (n % 2 == 0) ck.inverseResponse[n / 2] = ck.inverseResponse[n / 2].real();
    ck.inverseResponse[0] = ck.inverseResponse[0].real();
    if (params.kernelDesign == KernelDesign::kLeastSquares) {
      const TransferFunction& tf = *tfs[comp];
      ck.kernels = taps ? std::move((*taps)[comp])
                        : designLeastSquaresKernels(
                              params, fs, [&](double f) { return effectiveAlpha(tf, params, f); });
      continue;
    }
    for (int b = 0; b <= n / 2; ++b) spec[b] = ck.inverseResponse[b];
    fft->inverse(spec.data(), real.data());
    ck.impulse.resize(static_cast<std::size_t>(n));
    for (int m = 0; m < n; ++m) ck.impulse[m] = real[m] / n;
    for (int i = 0; i < params.nshift; ++i) {
      const int c = params.firstKept() + i;
      std::vector<double> g(static_cast<std::size_t>(n));
      for (int j = 0; j < n; ++j) g[j] = ck.impulse[((c - j) % n + n) % n] * k.window[j];
      ck.kernels.push_back(std::move(g));
    }
  }
  return k;
}

}  // namespace

KernelSet designKernels(const CalibrationParams& params, double fs,
                        const std::array<const TransferFunction*, 3>& tfs) {
  return designWith(params, fs, tfs, nullptr);
}

namespace {

struct CacheEntry {
  std::array<std::vector<TransferFunctionNode>, 3> nodes;  // the tables' values, compared exactly
  std::weak_ptr<const KernelSet> kernels;
};

bool sameNodes(const std::vector<TransferFunctionNode>& a,
               const std::vector<TransferFunctionNode>& b) {
  return a.size() == b.size() &&
         std::equal(a.begin(), a.end(), b.begin(), [](const auto& x, const auto& y) {
           return x.frequencyHz == y.frequencyHz && x.gainVPerNt == y.gainVPerNt &&
                  x.phaseDeg == y.phaseDeg;
         });
}

std::mutex cacheMutex;
std::multimap<std::string, CacheEntry> cache;  // guarded by cacheMutex
std::uint64_t designs = 0;                     // guarded by cacheMutex
KernelCacheSettings diskSettings;              // guarded by cacheMutex
KernelCacheCounts diskCounts;                  // guarded by cacheMutex

constexpr char kDiskMagic[8] = {'S', 'T', 'A', 'F', 'F', 'L', 'S', 'K'};

std::filesystem::path diskPath(const std::string& key) {
  return std::filesystem::path(diskSettings.directory) /
         ("ls-" + hex64(fnv1a(key.data(), key.size())));
}

void diskWarn(const std::string& message) {
  ++diskCounts.ignored;
  if (diskSettings.warn) diskSettings.warn(message);
}

// File: magic, key length (u64) and key, then per component the number of kernels and their
// length (u64 each) and the taps (doubles, this machine's byte order), then FNV-1a of everything
// before it. Only a file of exactly this key and shape is used.
std::optional<ComponentTaps> readDiskKernels(const std::string& key, int nshift, int nkern) {
  const std::filesystem::path path = diskPath(key);
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;  // not designed here before
  const std::size_t taps = static_cast<std::size_t>(nshift) * static_cast<std::size_t>(nkern);
  const std::size_t expected =
      sizeof kDiskMagic + 8 + key.size() + 3 * (16 + taps * sizeof(double)) + 8;
  auto ignored = [&](const char* why) {
    diskWarn("kernel cache: " + path.string() + " " + why +
             ": ignored, the kernels are designed again and the file replaced");
    return std::nullopt;
  };
  // One read of the whole file (an istreambuf_iterator copy cost about 90 instructions per octet:
  // 23 M for the two rates' 250 kB, 10 % of a short `staff calibrate`).
  std::error_code sizeError;
  const std::uintmax_t fileSize = std::filesystem::file_size(path, sizeError);
  std::string bytes;
  if (!sizeError && fileSize == expected) {
    bytes.resize(expected);
    in.read(bytes.data(), static_cast<std::streamsize>(expected));
    bytes.resize(static_cast<std::size_t>(in.gcount()));
  }
  if (bytes.size() != expected || std::memcmp(bytes.data(), kDiskMagic, sizeof kDiskMagic) != 0)
    return ignored("is not a kernel file of this key (size or magic)");
  std::uint64_t sum = 0;
  std::memcpy(&sum, bytes.data() + bytes.size() - 8, 8);
  if (sum != fnv1a(bytes.data(), bytes.size() - 8)) return ignored("is damaged (checksum)");
  std::size_t at = sizeof kDiskMagic;
  auto u64 = [&] {
    std::uint64_t v = 0;
    std::memcpy(&v, bytes.data() + at, 8);
    at += 8;
    return v;
  };
  if (u64() != key.size() || bytes.compare(at, key.size(), key) != 0)
    return ignored("holds another design");
  at += key.size();
  ComponentTaps out;
  for (auto& comp : out) {
    if (u64() != static_cast<std::uint64_t>(nshift) || u64() != static_cast<std::uint64_t>(nkern))
      return ignored("holds kernels of another shape");
    comp.assign(static_cast<std::size_t>(nshift),
                std::vector<double>(static_cast<std::size_t>(nkern)));
    for (auto& g : comp) {
      std::memcpy(g.data(), bytes.data() + at, g.size() * sizeof(double));
      at += g.size() * sizeof(double);
    }
  }
  ++diskCounts.loaded;
  return out;
}

void writeDiskKernels(const std::string& key, const KernelSet& k) {
  std::string bytes(kDiskMagic, sizeof kDiskMagic);
  auto u64 = [&](std::uint64_t v) { bytes.append(reinterpret_cast<const char*>(&v), 8); };
  u64(key.size());
  bytes += key;
  for (const ComponentKernel& c : k.components) {
    u64(c.kernels.size());
    u64(c.kernels.empty() ? 0 : c.kernels.front().size());
    for (const auto& g : c.kernels)
      bytes.append(reinterpret_cast<const char*>(g.data()), g.size() * sizeof(double));
  }
  u64(fnv1a(bytes.data(), bytes.size()));
  const std::filesystem::path path = diskPath(key);
  std::error_code ec;
  std::filesystem::create_directories(path.parent_path(), ec);
  const std::filesystem::path tmp = path.string() + ".tmp" + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out.flush()) {
      out.close();
      std::filesystem::remove(tmp, ec);
      if (diskSettings.warn)
        diskSettings.warn("kernel cache: cannot write " + tmp.string() + ": not kept");
      return;
    }
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    if (diskSettings.warn)
      diskSettings.warn("kernel cache: cannot write " + path.string() + ": not kept");
    return;
  }
  ++diskCounts.written;
}

// designKernels, with the least-squares taps from the disk cache when it holds them.
KernelSet designOrLoad(const CalibrationParams& params, double fs,
                       const std::array<const TransferFunction*, 3>& tfs, const std::string& key) {
  if (diskSettings.directory.empty() || params.kernelDesign != KernelDesign::kLeastSquares)
    return designKernels(params, fs, tfs);
  const std::string diskKey = key + ";revision=" + std::to_string(kKernelCacheRevision);
  if (auto taps = readDiskKernels(diskKey, params.nshift, params.nkern))
    return designWith(params, fs, tfs, &*taps);
  KernelSet k = designKernels(params, fs, tfs);
  writeDiskKernels(diskKey, k);
  return k;
}

}  // namespace

void setKernelCache(KernelCacheSettings settings) {
  std::lock_guard<std::mutex> lock(cacheMutex);
  diskSettings = std::move(settings);
}

std::string defaultKernelCacheDirectory() {
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg)
    return (std::filesystem::path(xdg) / "staff" / "kernels").string();
  if (const char* home = std::getenv("HOME"); home && *home)
    return (std::filesystem::path(home) / ".cache" / "staff" / "kernels").string();
  return {};
}

KernelCacheCounts kernelCacheCounts() {
  std::lock_guard<std::mutex> lock(cacheMutex);
  return diskCounts;
}

std::shared_ptr<const KernelSet> sharedKernels(const CalibrationParams& params, double fs,
                                               const std::array<const TransferFunction*, 3>& tfs) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const TransferFunction* tf : tfs) {
    STAFF_ASSERT(tf != nullptr, "a transfer function per component");
    for (const TransferFunctionNode& node : tf->nodes()) {
      const double v[3] = {node.frequencyHz, node.gainVPerNt, node.phaseDeg};
      h = fnv1a(v, sizeof v, h);
    }
  }
  std::ostringstream key;
  key.precision(17);
  key << params.describe() << ";fs=" << fs << ";tables=" << std::hex << h;
  std::lock_guard<std::mutex> lock(cacheMutex);
  // Forget the designs no calibration holds any more.
  for (auto it = cache.begin(); it != cache.end();)
    it = it->second.kernels.expired() ? cache.erase(it) : std::next(it);
  const auto [first, last] = cache.equal_range(key.str());
  for (auto it = first; it != last; ++it) {
    const CacheEntry& e = it->second;
    if (sameNodes(e.nodes[0], tfs[0]->nodes()) && sameNodes(e.nodes[1], tfs[1]->nodes()) &&
        sameNodes(e.nodes[2], tfs[2]->nodes())) {
      if (auto k = e.kernels.lock()) return k;
    }
  }
  // Designed under the lock: a second calibration of the same tables waits and shares it.
  auto k = std::make_shared<const KernelSet>(designOrLoad(params, fs, tfs, key.str()));
  ++designs;
  cache.emplace(key.str(), CacheEntry{{tfs[0]->nodes(), tfs[1]->nodes(), tfs[2]->nodes()}, k});
  return k;
}

std::uint64_t kernelDesignsRun() {
  std::lock_guard<std::mutex> lock(cacheMutex);
  return designs;
}

}  // namespace staff::calibration
