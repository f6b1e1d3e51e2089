// Kernel design.
#include "calibration/KernelDesign.hpp"

#include <cmath>
#include <cstring>
#include <map>
#include <mutex>
#include <numbers>
#include <sstream>

#include "calibration/Fft.hpp"
#include "calibration/LeastSquaresKernel.hpp"
#include "calibration/TransferFunctionSet.hpp"
#include "core/Error.hpp"

namespace staff::calibration {

std::complex<double> effectiveAlpha(const TransferFunction& tf, const CalibrationParams& params, double f) {
  std::complex<double> a = tf.evaluate(f, params.interpolation);
  if (params.minGainVPerNt > 0.0 && std::abs(a) < params.minGainVPerNt) {
    a = std::abs(a) > 0.0 ? a * (params.minGainVPerNt / std::abs(a)) : std::complex<double>(params.minGainVPerNt);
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

}  // namespace

KernelSet designKernels(const CalibrationParams& params, double fs,
                        const std::array<const TransferFunction*, 3>& tfs) {
  params.validate(fs);
  KernelSet k;
  k.params = params;
  k.sampleRateHz = fs;
  const int n = params.nkern;
  k.window = makeWindow(params.window, n);
  k.fitWeight = fitWeightFor(params, fs, k.window);
  const double fMax = params.fMaxFor(fs);
  RealFft fft(n);
  AlignedBuffer<std::complex<double>> spec(static_cast<std::size_t>(n / 2 + 1));
  AlignedBuffer<double> real(static_cast<std::size_t>(n));
  for (int comp = 0; comp < 3; ++comp) {
    STAFF_ASSERT(tfs[comp] != nullptr, "a transfer function per component");
    tfs[comp]->requireCoverage(params.fCutHz, fMax);
    ComponentKernel& ck = k.components[comp];
    ck.inverseResponse.assign(static_cast<std::size_t>(n / 2 + 1), 0.0);
    for (int b = 0; b <= n / 2; ++b) {
      const double f = b * fs / n;
      if (f >= params.fCutHz && f <= fMax) ck.inverseResponse[b] = 1.0 / effectiveAlpha(*tfs[comp], params, f);
    }
    if (n % 2 == 0) ck.inverseResponse[n / 2] = ck.inverseResponse[n / 2].real();
    ck.inverseResponse[0] = ck.inverseResponse[0].real();
    if (params.kernelDesign == KernelDesign::kLeastSquares) {
      const TransferFunction& tf = *tfs[comp];
      ck.kernels = designLeastSquaresKernels(
          params, fs, [&](double f) { return effectiveAlpha(tf, params, f); });
      continue;
    }
    for (int b = 0; b <= n / 2; ++b) spec[b] = ck.inverseResponse[b];
    fft.inverse(spec.data(), real.data());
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

}  // namespace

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
  auto k = std::make_shared<const KernelSet>(designKernels(params, fs, tfs));
  ++designs;
  cache.emplace(key.str(), CacheEntry{{tfs[0]->nodes(), tfs[1]->nodes(), tfs[2]->nodes()}, k});
  return k;
}

std::uint64_t kernelDesignsRun() {
  std::lock_guard<std::mutex> lock(cacheMutex);
  return designs;
}

}  // namespace staff::calibration
