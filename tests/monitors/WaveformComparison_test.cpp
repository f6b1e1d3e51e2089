// Tests of monitors/WaveformComparison: two instruments sampling the same waves at their own rates
// (25 Hz and 22.4 Hz), with a gain and a timing offset between them, recovered per band; the PSD
// normalisation against a sinusoid's power; no signal, coverage, unmatched intervals,
// configuration.
#include "monitors/WaveformComparison.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "core/Error.hpp"

namespace staff::monitors {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr core::Tt2000Ns kT0 = 536500860000000000;  // a multiple of 60 s
constexpr double kFgmPeriodS = 0.044643;

// Waves at 1.0 and 6.2 Hz, linear, along different directions, plus a constant field.
Eigen::Vector3d field(double t, double amp1 = 2.0, double amp6 = 0.5) {
  return Eigen::Vector3d(0.6, 0.8, 0.0) * amp1 * std::cos(2 * kPi * 1.0 * t + 0.3) +
         Eigen::Vector3d(0.0, 0.6, -0.8) * amp6 * std::cos(2 * kPi * 6.2 * t + 1.1);
}

struct Feed {
  double gain = 1.0, timingS = 0.0, amp1 = 2.0, amp6 = 0.5;
  double seconds = 300.0;
  double staffDropFrom = -1.0, staffDropTo = -1.0;  // seconds with no STAFF samples
  double staffRateHz = 25.0;
  double staffOnlyHz = 0.0, staffOnlyAmp = 0.0;  // a wave FGM does not see (out of the bands)
  double flagFrom = -1.0, flagTo = -1.0;         // seconds of STAFF samples flagged kBadInputMask
  double nanAt = -1.0;                           // one NaN STAFF sample at this second
};

std::vector<BandComparison> run(const Feed& feed, WaveformComparison& wc) {
  std::mt19937 rng(4);
  std::normal_distribution<double> noise(0.0, 0.001);  // FGM: 1 pT rms per vector
  std::vector<Sr2Sample> staff;
  const core::Tt2000Ns end = kT0 + static_cast<core::Tt2000Ns>(feed.seconds * 1e9);
  core::Tt2000Ns tf = kT0 + 7'000'000;  // FGM's own clock, not aligned to STAFF's
  std::vector<BandComparison> out;
  std::vector<BandComparison> buf(16);
  const core::Tt2000Ns step = std::llround(1e9 / feed.staffRateHz);
  for (core::Tt2000Ns ts = kT0; ts < end; ts += step) {
    const double t = static_cast<double>(ts - kT0) * 1e-9;
    if (!(t >= feed.staffDropFrom && t < feed.staffDropTo)) {
      Sr2Sample s{
          ts,
          core::Vec3<core::frame::Sr2>(field(t, feed.amp1, feed.amp6) + Eigen::Vector3d(0, 0, 3.0) +
                                       Eigen::Vector3d(0.0, 0.0, feed.staffOnlyAmp) *
                                           std::cos(2 * kPi * feed.staffOnlyHz * t)),
          0};
      if (t >= feed.flagFrom && t < feed.flagTo) s.flags = core::kBadInputMask;
      if (feed.nanAt >= 0.0 && std::abs(t - feed.nanAt) < 0.5 / feed.staffRateHz)
        s.b.v[1] = std::numeric_limits<double>::quiet_NaN();
      wc.addStaff(std::span(&s, 1), feed.staffRateHz);
    }
    for (; tf <= ts; tf += static_cast<core::Tt2000Ns>(kFgmPeriodS * 1e9)) {
      const double u = static_cast<double>(tf - kT0) * 1e-9 - feed.timingS;
      Eigen::Vector3d b =
          feed.gain * field(u, feed.amp1, feed.amp6) + Eigen::Vector3d(40.0, -20.0, 10.0);
      for (int c = 0; c < 3; ++c) b[c] += noise(rng);
      wc.addFgm(tf, core::Vec3<core::frame::Sr2>(b), kFgmPeriodS);
    }
    const std::size_t n = wc.take(buf);
    out.insert(out.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n));
  }
  wc.flush();
  const std::size_t n = wc.take(buf);
  out.insert(out.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n));
  return out;
}

TEST(WaveformComparison, RecoversGainAndTimingPerBand) {
  WaveformComparison wc({});
  Feed f;
  f.gain = 1.015;
  f.timingS = 0.002;
  const auto out = run(f, wc);
  ASSERT_EQ(out.size(), 10u);  // 5 intervals x 2 bands (the last closed by flush)
  for (const BandComparison& b : out) {
    ASSERT_EQ(b.verdict, BandVerdict::kCompared) << bandVerdictName(b.verdict);
    const double freq = b.band == 0 ? 1.0 : 6.2;
    // The FGM noise sets the scatter: |X_noise| / |X_wave| = 1e-3 x sqrt(0.375 T dt) / (a T / 4),
    // 1.3e-4 at 6 Hz (a = 0.5 nT), 3e-5 at 1 Hz: ratio to 4 x that, phase to 4 x that in rad.
    EXPECT_NEAR(b.amplitudeRatio * 1.015, 1.0, 5e-4) << b.band;
    EXPECT_NEAR(b.phaseDeg, 360.0 * freq * 0.002, 0.03) << b.band;
    EXPECT_GT(b.coherence, 0.9999);
    EXPECT_GE(b.binsWithSignal, 3);
    EXPECT_EQ(b.intervalEnd - b.intervalStart, 60'000'000'000);
  }
  EXPECT_EQ(wc.intervalsCompared(), 5u);
  EXPECT_EQ(wc.intervalsUnmatched(), 0u);
}

// At HBR (450 Hz) STAFF is low-passed and decimated to 30 Hz first: the same recovery, with a
// strong 23.8 Hz wave in STAFF only (it would fold onto the 6.2 Hz wave at 30 Hz, were it not
// filtered out), a flagged second and a NaN sample (the filter restarts after each: 98 % covered).
TEST(WaveformComparison, HbrDecimatedRecoversGainAndTimingWithoutAliasing) {
  WaveformComparison wc({});
  Feed f;
  f.gain = 1.015;
  f.timingS = 0.002;
  f.staffRateHz = 450.0;
  f.staffOnlyHz = 23.8;
  f.staffOnlyAmp = 5.0;
  f.flagFrom = 100.0;
  f.flagTo = 101.0;
  f.nanAt = 150.0;
  const auto out = run(f, wc);
  ASSERT_EQ(out.size(), 10u);
  for (const BandComparison& b : out) {
    ASSERT_EQ(b.verdict, BandVerdict::kCompared) << bandVerdictName(b.verdict);
    // The holes of the second and third intervals are missing from STAFF's windowed sums only (a
    // bias of the method at any rate, 1-2 % here): the clean intervals are held to the figures.
    const std::int64_t interval = (b.intervalStart - kT0) / 60'000'000'000;
    if (interval == 1 || interval == 2) continue;
    const double freq = b.band == 0 ? 1.0 : 6.2;
    EXPECT_NEAR(b.amplitudeRatio * 1.015, 1.0, 5e-4) << b.band << " " << interval;
    EXPECT_NEAR(b.phaseDeg, 360.0 * freq * 0.002, 0.03) << b.band << " " << interval;
    EXPECT_GT(b.coherence, 0.9999);
  }
  EXPECT_EQ(wc.intervalsCompared(), 5u);
}

// The decimated sums keep the PSD normalisation (the filter's response divided out per bin), and
// a STAFF gap of 6 s at 450 Hz still fails the coverage as at 25 Hz.
TEST(WaveformComparison, HbrDecimatedPsdAndCoverage) {
  {
    WaveformComparisonConfig c;
    c.minPsdNt2PerHz = 1e-6;
    WaveformComparison wc(c);
    Feed f;
    f.seconds = 120.0;
    f.staffRateHz = 450.0;
    const auto out = run(f, wc);
    ASSERT_GE(out.size(), 2u);
    for (int band = 0; band < 2; ++band) {
      const double a = band == 0 ? 2.0 : 0.5;
      const double power = out[band].staffPsdNt2PerHz * out[band].binsWithSignal / 60.0;
      EXPECT_NEAR(power / (a * a / 2.0), 1.0, 2e-3) << band;
    }
  }
  {
    WaveformComparison wc({});
    Feed f;
    f.seconds = 180.0;
    f.staffRateHz = 450.0;
    f.staffDropFrom = 70.0;
    f.staffDropTo = 76.0;
    const auto out = run(f, wc);
    ASSERT_EQ(out.size(), 6u);
    EXPECT_EQ(out[0].verdict, BandVerdict::kCompared);
    EXPECT_EQ(out[2].verdict, BandVerdict::kStaffCoverage);
    EXPECT_EQ(out[4].verdict, BandVerdict::kCompared);
  }
}

// The PSD normalisation: a sinusoid of amplitude a spreads a^2 / 2 over its bins, so the sum of the
// used bins' PSD times the bin width is a^2 / 2 (Hann: 1.5 / T of it is the main lobe's).
TEST(WaveformComparison, PsdOfTheUsedBinsHoldsTheWavePower) {
  WaveformComparisonConfig c;
  c.minPsdNt2PerHz = 1e-6;
  WaveformComparison wc(c);
  Feed f;
  f.seconds = 120.0;
  const auto out = run(f, wc);
  ASSERT_GE(out.size(), 2u);
  for (int band = 0; band < 2; ++band) {
    const BandComparison& b = out[band];
    const double a = band == 0 ? 2.0 : 0.5;
    const double power = b.staffPsdNt2PerHz * b.binsWithSignal / 60.0;
    EXPECT_NEAR(power / (a * a / 2.0), 1.0, 2e-3) << band;
  }
}

TEST(WaveformComparison, NoSignalCoverageAndUnmatched) {
  {
    WaveformComparison wc({});
    Feed f;
    f.amp6 = 1e-4;  // far below 1e-3 nT^2/Hz in the 6 Hz band
    f.seconds = 120.0;
    const auto out = run(f, wc);
    ASSERT_EQ(out.size(), 4u);
    EXPECT_EQ(out[0].verdict, BandVerdict::kCompared);
    EXPECT_EQ(out[1].verdict, BandVerdict::kNoSignal);
    EXPECT_TRUE(std::isnan(out[1].amplitudeRatio));
  }
  {
    WaveformComparison wc({});
    Feed f;
    f.seconds = 180.0;
    f.staffDropFrom = 70.0;  // 6 s of the second interval: 90 % covered
    f.staffDropTo = 76.0;
    const auto out = run(f, wc);
    ASSERT_EQ(out.size(), 6u);
    EXPECT_EQ(out[2].verdict, BandVerdict::kStaffCoverage);
    EXPECT_EQ(out[3].verdict, BandVerdict::kStaffCoverage);
    EXPECT_EQ(out[4].verdict, BandVerdict::kCompared);
  }
  {
    WaveformComparison wc({});
    Feed f;
    f.seconds = 240.0;
    f.staffDropFrom = 60.0;  // no STAFF at all in the second interval: FGM's is unmatched
    f.staffDropTo = 120.0;
    const auto out = run(f, wc);
    EXPECT_EQ(out.size(), 6u);
    EXPECT_EQ(wc.intervalsUnmatched(), 1u);
    EXPECT_EQ(out[2].intervalStart, kT0 + 120'000'000'000);
  }
}

TEST(WaveformComparison, InvalidConfigurationNamesTheField) {
  auto field = [](const WaveformComparisonConfig& c) {
    try {
      WaveformComparison w(c);
    } catch (const core::ConfigError& e) {
      return e.field();
    }
    return std::string("accepted");
  };
  WaveformComparisonConfig c;
  c.intervalS = 1.0;
  EXPECT_EQ(field(c), "monitors.xcal.waveform.interval_s");
  c = {};
  c.bands = {{1.0, 1.001}};
  EXPECT_EQ(field(c), "monitors.xcal.waveform.bands[0]");
  c = {};
  c.minCoverage = 1.5;
  EXPECT_EQ(field(c), "monitors.xcal.waveform.min_coverage");
  EXPECT_EQ(field(WaveformComparisonConfig{}), "accepted");
}

}  // namespace
}  // namespace staff::monitors
