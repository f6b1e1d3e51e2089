// Benchmarks of the calibration core: reference (paper, window by window) vs streaming deconvolver
// on the same input, per output vector sample. Run: build/tests/bench/staff_bench_calibration
#include <benchmark/benchmark.h>

#include "calibration/CalibrationFixture.hpp"
#include "calibration/ReferenceCalibrator.hpp"
#include "calibration/StreamingDeconvolver.hpp"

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

Setup makeSetup(core::BitRate rate, int nshift, int nkern, int samples) {
  CalibrationParams p = CalibrationParams::caa(rate);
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
BENCHMARK(BM_Reference)->Args({1, 2})->Args({1, 1})->Args({0, 2})->Unit(benchmark::kMillisecond);

// args: rate, nshift, latency (0 low, 1 throughput), nkern (0 = preset)
void BM_Streaming(benchmark::State& state) {
  const auto rate = static_cast<core::BitRate>(state.range(0));
  const int nshift = static_cast<int>(state.range(1));
  const Setup s = makeSetup(rate, nshift, static_cast<int>(state.range(3)), 1 << 19);
  DeconvolverOptions o;
  o.latency = state.range(2) ? DeconvolverLatency::kThroughput : DeconvolverLatency::kLow;
  StreamingDeconvolver d(s.cal, o);
  std::vector<CalOutputSample> out;
  out.reserve(s.in.size());
  const std::size_t packet = 450;  // one second of HBR per call, as the pipeline feeds it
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
BENCHMARK(BM_Streaming)
    ->Args({1, 2, 1, 0})
    ->Args({1, 2, 0, 0})
    ->Args({1, 1, 1, 0})
    ->Args({0, 2, 1, 0})
    ->Unit(benchmark::kMillisecond);

// Nkern sweep (HBR, Nshift 2, throughput): cost per sample should grow like log N.
BENCHMARK(BM_Streaming)
    ->Args({1, 2, 1, 256})
    ->Args({1, 2, 1, 1024})
    ->Args({1, 2, 1, 4096})
    ->Args({1, 2, 1, 16384})
    ->Name("BM_StreamingNkernSweep")
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace staff::calibration

BENCHMARK_MAIN();
