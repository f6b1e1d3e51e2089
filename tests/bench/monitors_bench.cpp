// Benchmarks of the science monitors (src/monitors) per unit of input, so that wiring them into
// staffd can be costed against the daemon's figures (docs/performance.md): SpectralMatrix per SR2
// sample, SvdPolarisation per frequency bin, CrossCalibration per FGM vector (rotation into SR2
// and the waveform bands' sums) and per STAFF DC estimate, the waveform comparison per STAFF
// sample, NoiseFloorMonitor per spectrum. Items are the unit named; docs/science-monitors.md turns
// them into a fraction of a core per spacecraft.
// Run: build/tests/bench/staff_bench_monitors --benchmark_repetitions=3
// --benchmark_report_aggregates_only
#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "monitors/CrossCalibration.hpp"
#include "monitors/NoiseFloorMonitor.hpp"
#include "monitors/SpectralMatrix.hpp"
#include "monitors/SvdPolarisation.hpp"

namespace staff::monitors {
namespace {

constexpr core::Tt2000Ns kT0 = 536500860000000000;  // 2017-01-01, a multiple of 60 s
constexpr double kPi = std::numbers::pi;

std::vector<Sr2Sample> waveform(int n, double fs) {
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0.0, 0.01);
  std::vector<Sr2Sample> v(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double t = i / fs;
    v[i].time = kT0 + static_cast<core::Tt2000Ns>(std::llround(i * 1e9 / fs));
    v[i].b = core::Vec3<core::frame::Sr2>(std::cos(2 * kPi * 3 * t) + noise(rng),
                                          std::sin(2 * kPi * 3 * t) + noise(rng), noise(rng));
  }
  return v;
}

// args: sample rate (25, 450), nfft. Per SR2 sample; averages 8, overlap 0.5 (the defaults).
void BM_SpectralMatrix(benchmark::State& state) {
  const double fs = static_cast<double>(state.range(0));
  SpectralMatrixConfig c;
  c.sampleRateHz = fs;
  c.nfft = static_cast<int>(state.range(1));
  SpectralMatrix sm(c);
  const auto in = waveform(c.nfft * 8, fs);
  std::size_t cells = 0;
  for (auto _ : state) {
    std::span<const Sr2Sample> rest(in);
    while (!rest.empty()) {
      const auto r = sm.process(rest);
      rest = rest.subspan(r.consumed);
      cells += r.cellReady;
    }
    sm.reset();  // the next pass starts a new segment (the timestamps repeat)
  }
  benchmark::DoNotOptimize(cells);
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(in.size()));
}
BENCHMARK(BM_SpectralMatrix)->Args({25, 256})->Args({450, 1024});

// Per frequency bin analysed: a 6x3 Jacobi SVD and the geometry (process() over a cell of 513
// bins of a circular wave plus noise, every bin above the threshold).
void BM_SvdPolarisation(benchmark::State& state) {
  std::mt19937 rng(2);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<Eigen::Matrix3cd> m(513);
  for (auto& s : m) {
    Eigen::Vector3cd a(std::complex<double>(1.0, 0.0), std::complex<double>(0.0, -1.0),
                       0.1 * n(rng));
    s = a * a.adjoint() + 0.01 * Eigen::Matrix3cd::Identity();
  }
  SvdPolarisation svd({});
  std::vector<WaveParameters> out(m.size());
  const PolarisationGeometry g{core::Vec3<core::frame::Sr2>(0.2, 0.3, 1.0),
                               core::Vec3<core::frame::Sr2>(1.0, 0.0, 0.1)};
  for (auto _ : state) {
    const auto r = svd.process(m, 0.44, g, out);
    benchmark::DoNotOptimize(r.analysed);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(m.size() - 1));
}
BENCHMARK(BM_SvdPolarisation);

struct Frames {
  frames::AttitudeHistory attitude;
  frames::FrameChain chain{frames::FrameChainConfig{}};
  frames::SpinPhaseModel spin{frames::SpinPhaseModelConfig{}, 0.0};
  Frames() {
    attitude.add(kT0 - 3600'000'000'000, 40.0, 55.0);
    for (int i = -10; i < 2000; ++i) spin.addPulse(kT0 + i * 4'000'000'000LL + 123'000'000, 4.0);
  }
};

// Per FGM vector at 22.4 Hz: rotation into SR2 (attitude, GEI -> GSE interpolated), the DC
// buffer and the waveform bands' sums (2 bands, 242 bins at 60 s), then the STAFF estimates of the
// same second released (1 per 22.4 vectors).
void BM_CrossCalibrationFgm(benchmark::State& state) {
  const Frames f;
  const FrameInputs in{f.attitude, f.spin, f.chain};
  constexpr int kVectors = 2240;  // 100 s
  const core::Tt2000Ns period = 44'643'000;
  std::vector<FgmVector> fgm(kVectors);
  std::vector<StaffDcEstimate> dc(100);
  std::vector<DcComparison> out(256);
  core::Tt2000Ns t = kT0;
  for (auto _ : state) {
    state.PauseTiming();
    CrossCalibration xc({});
    for (int i = 0; i < kVectors; ++i, t += period) {
      const auto sr2 = core::Vec3<core::frame::Sr2>(30.0 + std::sin(i * 0.01), -20.0, 10.0);
      fgm[i] = {t, *f.attitude.sr2ToGse(t) * sr2};
    }
    for (int i = 0; i < 100; ++i) dc[i] = {fgm[0].time + i * 1'000'000'000LL, 30.0, -20.0, 4.0, 0};
    state.ResumeTiming();
    xc.addFgm(fgm, 0.044643, in);
    const auto r = xc.process(dc, out);
    benchmark::DoNotOptimize(r.written);
  }
  state.SetItemsProcessed(state.iterations() * kVectors);
}
BENCHMARK(BM_CrossCalibrationFgm);

// Per STAFF SR2 sample into the waveform bands (2 bands, 242 bins at 60 s). args: rate 25, 450.
void BM_CrossCalibrationStaffWaveform(benchmark::State& state) {
  const double fs = static_cast<double>(state.range(0));
  const auto in = waveform(static_cast<int>(fs * 60.0), fs);
  CrossCalibration xc({});
  std::vector<BandComparison> bands(16);
  for (auto _ : state) {
    xc.addStaffWaveform(in, fs);
    benchmark::DoNotOptimize(xc.takeBands(bands));
    state.PauseTiming();
    xc.reset();  // the same minute again
    state.ResumeTiming();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(in.size()));
}
BENCHMARK(BM_CrossCalibrationStaffWaveform)->Arg(25)->Arg(450);

// Per spectrum (the spectra topic: 129 bins at NBR, 513 at HBR), a judgement every 60 s included.
void BM_NoiseFloor(benchmark::State& state) {
  const bool hbr = state.range(0) != 0;
  NoiseFloorConfig c;
  c.rate = hbr ? core::BitRate::kHbr : core::BitRate::kNbr;
  NoiseFloorMonitor m(c, SensitivityCurve::load(std::string(STAFF_SOURCE_DIR) +
                                                "/config/sensitivity/staff-sc-sensitivity.csv"));
  const std::size_t bins = hbr ? 513 : 129;
  const double binHz = hbr ? 450.0 / 1024 : 25.0 / 256;
  std::array<std::vector<double>, 3> psd;
  std::mt19937 rng(3);
  std::exponential_distribution<double> chi2(1.0);
  for (int comp = 0; comp < 3; ++comp)
    for (std::size_t k = 0; k < bins; ++k)
      psd[comp].push_back(
          k == 0 ? 0.0 : m.curveNt2PerHz(static_cast<double>(k) * binHz, comp, 0.25) * chi2(rng));
  PsdFrame f;
  f.binHz = binHz;
  for (int comp = 0; comp < 3; ++comp) f.psd[comp] = psd[comp];
  f.segments = 1;
  f.spinPeriodS = 4.0;
  const core::Tt2000Ns step = hbr ? 2'275'000'000 : 5'120'000'000;
  core::Tt2000Ns t = kT0;
  std::uint64_t judged = 0;
  for (auto _ : state) {
    f.start = t;
    t += step;
    f.end = t;
    judged += m.process(f).intervalReady;
  }
  benchmark::DoNotOptimize(judged);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_NoiseFloor)->Arg(0)->Arg(1);

}  // namespace
}  // namespace staff::monitors

BENCHMARK_MAIN();
