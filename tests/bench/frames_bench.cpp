// Benchmarks of the frames stage per vector sample, as SpacecraftPipeline::emit runs it: the
// rotation SCS -> DSS -> SR2 at the sample's spin phase, and SR2 -> GSE from the attitude (GEI
// J2000 -> GSE interpolated between exact ERFA nodes), plus one exact GeiToGse for scale.
// Run: build/tests/bench/staff_bench_frames (deploy/bench.sh runs it with repetitions).
#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "core/Time.hpp"
#include "frames/AttitudeHistory.hpp"
#include "frames/FrameChain.hpp"
#include "frames/GeiToGse.hpp"

namespace staff::frames {
namespace {

constexpr int kSamples = 4500;                             // 10 s of HBR per iteration
constexpr core::Tt2000Ns kStart = 54'000'000'000'000'000;  // 2001-09 (TT2000 ns), any date works
constexpr core::Tt2000Ns kStepNs = 1'000'000'000 / 450;    // HBR sample spacing (rounded)

std::vector<core::Vec3<core::frame::Scs>> someVectors() {
  std::vector<core::Vec3<core::frame::Scs>> v;
  for (int i = 0; i < kSamples; ++i) v.emplace_back(std::sin(0.01 * i), std::cos(0.013 * i), 0.5);
  return v;
}

// args: path (0 general, 1 simplified paper 5.9). SCS -> DSS -> SR2, one matrix built per sample.
void BM_FrameRotation(benchmark::State& state) {
  const FrameChain chain{FrameChainConfig{}};
  const auto path = state.range(0) ? ChainPath::kSimplified : ChainPath::kGeneral;
  const auto in = someVectors();
  double sum = 0.0;
  for (auto _ : state) {
    for (int i = 0; i < kSamples; ++i) {
      const double phi = 2 * std::numbers::pi * i / (4.0 * 450.0);
      const auto dss = chain.scsToDss() * in[static_cast<std::size_t>(i)];
      const auto sr2 = chain.dssToSr2(phi, path) * dss;
      sum += sr2.x();
    }
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(state.iterations() * kSamples);
}
BENCHMARK(BM_FrameRotation)->Arg(0)->Arg(1);

// SR2 -> GSE per sample through AttitudeHistory (what the pipeline calls), one attitude in force.
// args: GSE node spacing in s (60: the default; 0: exact ERFA at every sample, for scale).
void BM_Sr2ToGse(benchmark::State& state) {
  AttitudeHistoryConfig cfg;
  cfg.gseNodeSpacingS = static_cast<double>(state.range(0));
  AttitudeHistory att(cfg);
  att.add(kStart - core::kNsPerSecond, 90.0, -63.0);
  const int n = state.range(0) == 0 ? 45 : kSamples;
  core::Tt2000Ns t = kStart;
  double sum = 0.0;
  const core::Vec3<core::frame::Sr2> b(1.0, 2.0, 3.0);
  for (auto _ : state) {
    for (int i = 0; i < n; ++i) {
      t += kStepNs;
      if (const auto m = att.sr2ToGse(t)) sum += (*m * b).z();
    }
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(state.iterations() * n);
}
BENCHMARK(BM_Sr2ToGse)->Arg(60)->Arg(0);

// One exact GEI J2000 -> GSE (ERFA precession, obliquity, Sun with aberration).
void BM_GeiToGseExact(benchmark::State& state) {
  core::Tt2000Ns t = kStart;
  for (auto _ : state) {
    t += kStepNs;
    const GeiToGse g(t);
    benchmark::DoNotOptimize(g.geiJ2000ToGse().matrix()(0, 0));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_GeiToGseExact);

}  // namespace
}  // namespace staff::frames

BENCHMARK_MAIN();
