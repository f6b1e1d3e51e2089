// Tests of monitors/SpectralMatrix: the trace is WelchPsd's PSD sum for the same segments (the
// spectra topic's normalisation), Hermitian matrices and the sign convention of a turning field, a
// slow direct-DFT reference, chunk-size independence, gaps, invalid samples and configuration.
#include "monitors/SpectralMatrix.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <random>

#include "calibration/WelchPsd.hpp"
#include "core/Error.hpp"

namespace staff::monitors {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr core::Tt2000Ns kT0 = 536500869184000000;

// n samples at fs: noise plus two sinusoids on different components and a turning field at fTurn.
std::vector<Sr2Sample> testSignal(int n, double fs, std::uint32_t seed, double fTurn = 3.0) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.05);
  std::vector<Sr2Sample> v(static_cast<std::size_t>(n));
  const double periodNs = 1e9 / fs;
  for (int i = 0; i < n; ++i) {
    const double t = i / fs;
    v[i].time = kT0 + static_cast<core::Tt2000Ns>(std::llround(i * periodNs));
    v[i].b = core::Vec3<core::frame::Sr2>(
        0.7 * std::cos(2 * kPi * fTurn * t) + 0.3 * std::sin(2 * kPi * 1.1 * t) + noise(rng) + 5.0,
        0.7 * std::sin(2 * kPi * fTurn * t) + noise(rng) - 2.0,
        0.2 * std::cos(2 * kPi * 7.3 * t + 0.4) + noise(rng));
  }
  return v;
}

// Runs all samples through and returns the cells' matrices.
std::vector<std::vector<Eigen::Matrix3cd>> cellsOf(SpectralMatrix& sm,
                                                   std::span<const Sr2Sample> in,
                                                   std::size_t chunk = 0) {
  std::vector<std::vector<Eigen::Matrix3cd>> cells;
  std::size_t pos = 0;
  while (pos < in.size()) {
    const std::size_t n = chunk == 0 ? in.size() - pos : std::min(chunk, in.size() - pos);
    auto part = in.subspan(pos, n);
    while (!part.empty()) {
      const auto r = sm.process(part);
      part = part.subspan(r.consumed);
      if (r.cellReady) cells.emplace_back(sm.cell().matrices.begin(), sm.cell().matrices.end());
    }
    pos += n;
  }
  return cells;
}

// The spectra topic is calibration::WelchPsd (MessageBuilder): Hann, 50 % overlap, segment mean
// removed. With the same segments, trace(S_k) = psd_x + psd_y + psd_z at every bin, and the
// diagonal is each component's PSD, to rounding.
TEST(SpectralMatrix, TraceIsWelchPsdSumForTheSameSegments) {
  const double fs = 25.0;
  const int nfft = 256, m = 10;
  SpectralMatrixConfig c;
  c.sampleRateHz = fs;
  c.nfft = nfft;
  c.averages = m;
  c.minAverages = m;
  SpectralMatrix sm(c);
  calibration::WelchPsd welch(nfft, fs);
  const auto signal = testSignal(nfft + (m - 1) * nfft / 2, fs, 5);
  for (const auto& s : signal) welch.add({s.b.x(), s.b.y(), s.b.z()});
  const auto cells = cellsOf(sm, signal);
  ASSERT_EQ(cells.size(), 1u);
  ASSERT_TRUE(sm.cell().valid);
  const auto psd = welch.take();
  ASSERT_EQ(psd.segments, m);
  ASSERT_EQ(cells[0].size(), psd.frequencyHz.size());
  double worst = 0.0;
  for (std::size_t k = 0; k < psd.frequencyHz.size(); ++k) {
    const double sum = psd.psd[0][k] + psd.psd[1][k] + psd.psd[2][k];
    const Eigen::Matrix3cd& s = cells[0][k];
    worst = std::max(worst, std::abs(s.trace().real() - sum) / sum);
    for (int d = 0; d < 3; ++d) EXPECT_NEAR(s(d, d).real(), psd.psd[d][k], 1e-12 * sum);
  }
  // Rounding of two sums of m FFT outputs in a different order.
  EXPECT_LT(worst, 1e-12);
  EXPECT_DOUBLE_EQ(sm.cell().binHz, fs / nfft);
}

// Each matrix against a slow direct DFT of the same windowed, mean-removed segments.
TEST(SpectralMatrix, EqualsADirectDftReference) {
  const double fs = 450.0;
  SpectralMatrixConfig c;
  c.sampleRateHz = fs;
  c.nfft = 64;
  c.overlap = 0.25;
  c.averages = 3;
  c.minAverages = 3;
  c.window = {.kind = calibration::WindowKind::kGaussian};
  SpectralMatrix sm(c);
  const int hop = c.hop();
  ASSERT_EQ(hop, 48);
  const auto signal = testSignal(64 + 2 * hop, fs, 9, 40.0);
  const auto cells = cellsOf(sm, signal);
  ASSERT_EQ(cells.size(), 1u);
  const auto w = calibration::makeWindow(c.window, 64);
  double w2 = 0.0;
  for (double x : w) w2 += x * x;
  double worst = 0.0;
  for (int k = 0; k <= 32; ++k) {
    Eigen::Matrix3cd ref = Eigen::Matrix3cd::Zero();
    for (int seg = 0; seg < 3; ++seg) {
      Eigen::Vector3cd x = Eigen::Vector3cd::Zero();
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (int j = 0; j < 64; ++j) mean += signal[seg * hop + j].b.v / 64.0;
      for (int j = 0; j < 64; ++j)
        x += (signal[seg * hop + j].b.v - mean).cast<std::complex<double>>() * w[j] *
             std::polar(1.0, -2 * kPi * k * j / 64.0);
      ref += x * x.adjoint();
    }
    ref *= ((k == 0 || k == 32) ? 1.0 : 2.0) / (fs * w2 * 3);
    worst = std::max(worst, (cells[0][k] - ref).norm() / ref.norm());
    EXPECT_TRUE(cells[0][k].isApprox(cells[0][k].adjoint(), 1e-15)) << "bin " << k;
  }
  EXPECT_LT(worst, 64 * 1e-14);
}

// A field turning from +x towards +y (counter-clockwise about +z) gives Im S_xy > 0 at its bin.
TEST(SpectralMatrix, TurningFieldSignConvention) {
  SpectralMatrixConfig c;
  c.averages = 4;
  c.minAverages = 4;
  SpectralMatrix sm(c);
  const auto cells = cellsOf(sm, testSignal(256 * 3, 25.0, 1, 3.0));
  ASSERT_EQ(cells.size(), 1u);
  const int k = static_cast<int>(std::lround(3.0 / sm.cell().binHz));
  EXPECT_GT(cells[0][k](0, 1).imag(), 0.9 * std::abs(cells[0][k](0, 1)));
}

// Stateful stage: the same cells whatever the chunking (1, 7, all at once), and after reset the
// same as a new instance.
TEST(SpectralMatrix, ChunkSizeAndResetDoNotChangeTheOutput) {
  SpectralMatrixConfig c;
  c.nfft = 32;
  c.averages = 3;
  c.minAverages = 2;
  const auto signal = testSignal(32 * 10 + 5, 25.0, 3);
  SpectralMatrix a(c);
  const auto all = cellsOf(a, signal);
  ASSERT_EQ(all.size(), 6u);  // (330 - 32) / 16 + 1 = 19 segments: 6 cells of 3
  for (std::size_t chunk : {std::size_t{1}, std::size_t{7}}) {
    SpectralMatrix b(c);
    const auto cells = cellsOf(b, signal, chunk);
    ASSERT_EQ(cells.size(), all.size());
    for (std::size_t i = 0; i < cells.size(); ++i)
      for (std::size_t k = 0; k < cells[i].size(); ++k) EXPECT_EQ(cells[i][k], all[i][k]) << chunk;
  }
  SpectralMatrix r(c);
  cellsOf(r, std::span(signal).first(100));
  r.reset();
  EXPECT_EQ(r.droppedCells(), 1u);
  const auto again = cellsOf(r, signal);
  ASSERT_EQ(again.size(), all.size());
  for (std::size_t i = 0; i < again.size(); ++i) EXPECT_EQ(again[i][5], all[i][5]);
}

// A time jump restarts the segment: no segment spans a gap; the partial cell is dropped, counted.
TEST(SpectralMatrix, GapRestartsAndDropsThePartialCell) {
  SpectralMatrixConfig c;
  c.nfft = 32;
  c.averages = 2;
  c.minAverages = 2;
  SpectralMatrix sm(c);
  auto signal = testSignal(200, 25.0, 4);
  for (std::size_t i = 40; i < signal.size(); ++i) signal[i].time += 10 * 1'000'000'000LL;
  const auto cells = cellsOf(sm, signal);
  EXPECT_EQ(sm.discontinuities(), 1u);
  EXPECT_EQ(sm.droppedCells(), 1u);  // the first 40 samples held one segment of the first cell
  // After the gap: 160 samples = 9 segments of 32 at hop 16 = 4 cells.
  EXPECT_EQ(cells.size(), 4u);
  EXPECT_EQ(sm.cell().start, signal[40 + 3 * 32].time);
}

// A flagged or NaN sample leaves out every segment holding it; below minAverages the cell is
// output invalid (zero matrices) and counted.
TEST(SpectralMatrix, InvalidSamplesLeaveTheirSegmentsOut) {
  SpectralMatrixConfig c;
  c.nfft = 32;
  c.averages = 4;
  c.minAverages = 3;
  auto signal = testSignal(32 + 3 * 16, 25.0, 6);
  signal[20].flags = core::kNoSpinFit;  // in segments 0 and 1
  SpectralMatrix sm(c);
  auto cells = cellsOf(sm, signal);
  ASSERT_EQ(cells.size(), 1u);
  EXPECT_EQ(sm.cell().validSegments, 2);
  EXPECT_FALSE(sm.cell().valid);
  EXPECT_EQ(cells[0][3], Eigen::Matrix3cd::Zero());
  EXPECT_EQ(sm.invalidCells(), 1u);
  signal[20].flags = core::kEdge;     // not a reject flag by default
  signal[60].b.v.y() = std::nan("");  // in segments 2 and 3
  SpectralMatrix sm2(c);
  cellsOf(sm2, signal);
  EXPECT_EQ(sm2.cell().validSegments, 2);
}

TEST(SpectralMatrix, InvalidConfigurationNamesTheField) {
  auto field = [](SpectralMatrixConfig c) {
    try {
      SpectralMatrix sm(c);
    } catch (const core::ConfigError& e) {
      return e.field();
    }
    return std::string("accepted");
  };
  SpectralMatrixConfig c;
  c.nfft = 100 + 1;
  EXPECT_EQ(field(c), "monitors.spectral_matrix.nfft");
  c = {};
  c.overlap = 0.95;
  EXPECT_EQ(field(c), "monitors.spectral_matrix.overlap");
  c = {};
  c.minAverages = 9;
  EXPECT_EQ(field(c), "monitors.spectral_matrix.min_averages");
  c = {};
  c.sampleRateHz = 0.0;
  EXPECT_EQ(field(c), "monitors.spectral_matrix.sample_rate_hz");
  EXPECT_EQ(field(SpectralMatrixConfig{}), "accepted");
}

}  // namespace
}  // namespace staff::monitors
