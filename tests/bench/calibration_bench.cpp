// Benchmarks of the calibration core: reference (paper, window by window) vs streaming deconvolver
// on the same input, per output vector sample; the FFT size factor; the window spin fit.
// Run: build/tests/bench/staff_bench_calibration (deploy/bench.sh runs it with repetitions).
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <numbers>

#include "calibration/CalibrationFixture.hpp"
#include "calibration/ReferenceCalibrator.hpp"
#include "calibration/StreamingDeconvolver.hpp"
#include "calibration/WindowFit.hpp"

namespace staff::calibration {
namespace {

using testing::makeCalibration;
using testing::makeSignal;
using testing::modelFor;
using testing::SignalSpec;

struct Setup {
  std::shared_ptr<const Calibration> cal;
  std::vector<CalInputSample> in;
};

Setup makeSetup(core::BitRate rate, int nshift, int nkern, int samples, CalibrationParams p) {
  p.nshift = nshift;
  if (nkern > 0) p.nkern = nkern;
  const auto model = modelFor(rate);
  SignalSpec s;
  s.rate = rate;
  s.samples = samples;
  s.spinPeriodS = rate == core::BitRate::kNbr ? 4.0 : 2.3;
  s.waves = {{1, 10.0, 1.0, 0.0}, {2, 3.0, 0.5, 0.3}};
  s.noiseVolts = 1e-4;
  return {makeCalibration(p, rate, model), makeSignal(s, model)};
}

Setup makeSetup(core::BitRate rate, int nshift, int nkern, int samples) {
  return makeSetup(rate, nshift, nkern, samples, CalibrationParams::caa(rate));
}

// args: rate (0 NBR, 1 HBR), nshift
void BM_Reference(benchmark::State& state) {
  const auto rate = static_cast<core::BitRate>(state.range(0));
  const int nshift = static_cast<int>(state.range(1));
  const Setup s = makeSetup(rate, nshift, 0, rate == core::BitRate::kNbr ? 4096 : 8192);
  const ReferenceCalibrator ref(*s.cal);
  for (auto _ : state) {
    auto out = ref.calibrate(s.in);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(s.in.size()));
  state.counters["ns_per_sample"] = benchmark::Counter(
      static_cast<double>(state.iterations() * static_cast<std::int64_t>(s.in.size())),
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_Reference)
    ->Args({1, 2})
    ->Args({1, 1})
    ->Args({0, 2})
    ->Args({0, 1})
    ->Unit(benchmark::kMillisecond);

// One deconvolver over the setup's samples fed in packets of `packet` samples, then flushed: the
// timed loop, throughput per input sample.
void timeDeconvolver(benchmark::State& state, const Setup& s, const DeconvolverOptions& o,
                     std::size_t packet) {
  StreamingDeconvolver d(s.cal, o);
  std::vector<CalOutputSample> out;
  out.reserve(s.in.size());
  for (auto _ : state) {
    out.clear();
    for (std::size_t i = 0; i < s.in.size(); i += packet)
      d.process(std::span(s.in).subspan(i, std::min(packet, s.in.size() - i)), out);
    d.flush(out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(s.in.size()));
  state.counters["ns_per_sample"] = benchmark::Counter(
      static_cast<double>(state.iterations() * static_cast<std::int64_t>(s.in.size())),
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

// One deconvolver over 2^19 samples fed in 450-sample packets (one second of HBR per call, as the
// pipeline feeds it), then flushed.
void runStreaming(benchmark::State& state, core::BitRate rate, int nshift,
                  DeconvolverLatency latency, int nkern, int fftSizeFactor, FftEffort effort) {
  const Setup s = makeSetup(rate, nshift, nkern, 1 << 19);
  DeconvolverOptions o;
  o.latency = latency;
  if (fftSizeFactor > 0) o.fftSizeFactor = fftSizeFactor;
  o.effort = effort;
  timeDeconvolver(state, s, o, 450);
}

// args: rate, nshift, latency (0 low, 1 throughput), nkern (0 = preset), FFT size factor (0:
// the default). FFTW_ESTIMATE plans (the default).
void BM_Streaming(benchmark::State& state) {
  runStreaming(state, static_cast<core::BitRate>(state.range(0)), static_cast<int>(state.range(1)),
               state.range(2) ? DeconvolverLatency::kThroughput : DeconvolverLatency::kLow,
               static_cast<int>(state.range(3)), static_cast<int>(state.range(4)),
               FftEffort::kEstimate);
}

// args: rate, latency (0 low, 1 throughput), FFTW planning (0 FFTW_ESTIMATE, the default; 1
// FFTW_MEASURE); CAA, Nshift 2. The deterministic estimated plans against measured ones.
void BM_StreamingPlanning(benchmark::State& state) {
  runStreaming(state, static_cast<core::BitRate>(state.range(0)), 2,
               state.range(1) ? DeconvolverLatency::kThroughput : DeconvolverLatency::kLow, 0, 0,
               state.range(2) ? FftEffort::kMeasure : FftEffort::kEstimate);
}
BENCHMARK(BM_StreamingPlanning)
    ->Args({1, 1, 0})
    ->Args({1, 1, 1})
    ->Args({1, 0, 0})
    ->Args({1, 0, 1})
    ->Args({0, 1, 0})
    ->Args({0, 1, 1})
    ->Unit(benchmark::kMillisecond);

BENCHMARK(BM_Streaming)
    ->Args({1, 2, 1, 0, 0})
    ->Args({1, 2, 0, 0, 0})
    ->Args({1, 1, 1, 0, 0})
    ->Args({0, 2, 1, 0, 0})
    ->Args({0, 1, 1, 0, 0})
    ->Unit(benchmark::kMillisecond);

// issue 15: the presets at the same Nkern, in one run. args: rate, latency (0 low, 1 throughput),
// preset (0 caa; 1 caa with least-squares kernels: only the taps differ; 2 staff: least-squares
// kernels, its own fit window and the tone tracking; 3 staff without the tone tracking and its
// flag; 4 staff without its fit span, as before issue 15's cal3: only NBR has one; 5 the same with
// the tone tracking evaluated at every window, toneTrackingStride 1, the definition before the
// stride).
void BM_StreamingPreset(benchmark::State& state) {
  const auto rate = static_cast<core::BitRate>(state.range(0));
  CalibrationParams p = CalibrationParams::caa(rate);
  if (state.range(2) == 1) {
    const CalibrationParams staff = CalibrationParams::staff(rate);
    p.kernelDesign = staff.kernelDesign;
    p.leastSquares = staff.leastSquares;
  }
  if (state.range(2) >= 2) p = CalibrationParams::staff(rate);
  if (state.range(2) == 3) {
    p.toneTracking = ToneTracking::kOff;
    p.toneChangeFlagNt = 0.0;
  }
  if (state.range(2) >= 4) p.fitSpan = FitSpan{};
  if (state.range(2) == 5) p.toneTrackingStride = 1;
  const Setup s = makeSetup(rate, 2, 0, 1 << 19, p);
  DeconvolverOptions o;
  o.latency = state.range(1) ? DeconvolverLatency::kThroughput : DeconvolverLatency::kLow;
  timeDeconvolver(state, s, o, rate == core::BitRate::kHbr ? 450 : 25);
}
BENCHMARK(BM_StreamingPreset)
    ->Args({1, 1, 0})
    ->Args({1, 1, 1})
    ->Args({1, 1, 2})
    ->Args({1, 1, 3})
    ->Args({1, 0, 0})
    ->Args({1, 0, 1})
    ->Args({1, 0, 2})
    ->Args({0, 1, 0})
    ->Args({0, 1, 1})
    ->Args({0, 1, 2})
    ->Args({0, 1, 4})
    ->Args({1, 1, 5})
    ->Args({0, 1, 5})
    ->Args({0, 0, 2})
    ->Args({0, 0, 4})
    ->Unit(benchmark::kMillisecond);

// The live path with the idle-time preparation (StreamingDeconvolver::prepareNextBlock), CAA HBR or
// NBR, Nshift 2, kLow, one-second packets (450 or 25 samples): the timed figure is the work at each
// packet's arrival (what the latency sees); prepare_ns_per_sample is the idle-time part, so the two
// add up to the CPU per sample of the live path (BM_Streaming/.../0/0/0 is the same without it).
// args: rate, 0/1 prepare between packets.
void BM_StreamingLivePrepared(benchmark::State& state) {
  using Clock = std::chrono::steady_clock;
  const auto rate = static_cast<core::BitRate>(state.range(0));
  const bool prepare = state.range(1) != 0;
  const Setup s = makeSetup(rate, 2, 0, 1 << 18);
  StreamingDeconvolver d(s.cal);
  std::vector<CalOutputSample> out;
  out.reserve(s.in.size());
  const std::size_t packet = rate == core::BitRate::kHbr ? 450 : 25;
  double prepareS = 0.0;
  std::uint64_t prepared = 0;
  for (auto _ : state) {
    out.clear();
    double arrivalS = 0.0;
    for (std::size_t i = 0; i < s.in.size(); i += packet) {
      auto t0 = Clock::now();
      d.process(std::span(s.in).subspan(i, std::min(packet, s.in.size() - i)), out);
      auto t1 = Clock::now();
      arrivalS += std::chrono::duration<double>(t1 - t0).count();
      if (prepare) {
        d.prepareNextBlock();
        prepareS += std::chrono::duration<double>(Clock::now() - t1).count();
      }
    }
    d.flush(out);
    benchmark::DoNotOptimize(out.data());
    state.SetIterationTime(arrivalS);
  }
  prepared = d.preparedBlocks();
  const auto samples =
      static_cast<double>(state.iterations() * static_cast<std::int64_t>(s.in.size()));
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(s.in.size()));
  state.counters["ns_per_sample"] =
      benchmark::Counter(samples, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["prepare_ns_per_sample"] = 1e9 * prepareS / samples;
  state.counters["prepared_blocks"] = static_cast<double>(prepared);
}
BENCHMARK(BM_StreamingLivePrepared)
    ->Args({1, 0})
    ->Args({1, 1})
    ->Args({0, 0})
    ->Args({0, 1})
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

// FFT size factor (m ~ factor x Nkern), CAA HBR and NBR, throughput: the block/overlap trade-off
// (the default is 2).
BENCHMARK(BM_Streaming)
    ->Args({1, 2, 1, 0, 2})
    ->Args({1, 2, 1, 0, 4})
    ->Args({1, 2, 1, 0, 8})
    ->Args({0, 2, 1, 0, 2})
    ->Args({0, 2, 1, 0, 4})
    ->Args({0, 2, 1, 0, 8})
    ->Name("BM_StreamingFftFactor")
    ->Unit(benchmark::kMillisecond);

// Nkern sweep (HBR, Nshift 2, throughput): cost per sample should grow like log N.
BENCHMARK(BM_Streaming)
    ->Args({1, 2, 1, 256, 0})
    ->Args({1, 2, 1, 1024, 0})
    ->Args({1, 2, 1, 4096, 0})
    ->Args({1, 2, 1, 16384, 0})
    ->Name("BM_StreamingNkernSweep")
    ->Unit(benchmark::kMillisecond);

// The window spin-tone fit (paper Sect. 6.4, WindowFit): 3x3 LDLT, condition check, three
// solves, once per window (every Nshift output samples) in both calibrators. Sums of one CAA HBR
// window (Nkern 4096, Gaussian weights, 2.3 s spin at 450 Hz) of a unit spin tone.
// args: 0 solveWindowFit (the fast path), 1 solveWindowFitLdlt (its Eigen LDLT reference).
void BM_SpinFit(benchmark::State& state) {
  const int n = 4096;
  const double fs = 450.0, period = 2.3;
  WindowSums sums;
  for (int j = 0; j < n; ++j) {
    const double u = std::exp(-0.5 * std::pow((j - n / 2) / (n / 6.0), 2));
    const double ph = 2 * std::numbers::pi * j / (period * fs);
    const Eigen::Vector3d b(1.0, std::cos(ph), std::sin(ph));
    sums.gram += u * b * b.transpose();
    for (int c = 0; c < 3; ++c) sums.moments[c] += u * (0.1 * c + std::cos(ph + c)) * b;
  }
  sums.validCount = sums.phaseCount = n;
  for (auto _ : state) {
    benchmark::DoNotOptimize(sums);
    const WindowFit fit = state.range(0) ? solveWindowFitLdlt(sums, FitModel::kSpinTone, period, fs)
                                         : solveWindowFit(sums, FitModel::kSpinTone, period, fs);
    benchmark::DoNotOptimize(fit);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_SpinFit)->Arg(0)->Arg(1);

}  // namespace
}  // namespace staff::calibration

BENCHMARK_MAIN();
