// Tests of monitors/NoiseFloorMonitor on synthetic PSD frames drawn around the sensitivity curve
// (chi-squared scatter of one Welch segment per frame): nothing flagged on a clean stream, a noise
// increase and a line flagged in the first interval that holds them, the spin Doppler mapping of
// the curve (paper 9.4.5), frames of another size, configuration errors.
#include "monitors/NoiseFloorMonitor.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/Error.hpp"

namespace staff::monitors {
namespace {

constexpr core::Tt2000Ns kS = 1'000'000'000;
constexpr core::Tt2000Ns kT0 = 536500860000000000;  // a multiple of 60 s

SensitivityCurve shippedCurve() {
  return SensitivityCurve::load(std::string(STAFF_SOURCE_DIR) +
                                "/config/sensitivity/staff-sc-sensitivity.csv");
}

// Frames of `nfft` at the rate's fs, every frameS, PSD = scale x curve (with the Doppler mapping at
// a 4 s spin) x a chi-squared variable of 2 dof (one Welch segment), plus an optional line.
class FrameSource {
 public:
  FrameSource(const NoiseFloorMonitor& m, int nfft, double frameS)
      : m_(m),
        fs_(static_cast<double>(core::sampleRateHz(m.config().rate))),
        nfft_(nfft),
        frameS_(frameS) {
    for (auto& p : psd_) p.assign(static_cast<std::size_t>(nfft / 2 + 1), 0.0);
  }
  double scale = 1.0;
  double lineHz = 0.0, linePsd = 0.0;  // added to the line's bin and half to each neighbour (Hann)
  double changeAtS = 0.0;              // scale and line apply to frames starting from here

  PsdFrame next() {
    std::exponential_distribution<double> chi2(1.0);
    const double bin = fs_ / nfft_;
    const bool changed = static_cast<double>(t_ - kT0) * 1e-9 >= changeAtS;
    const double gain = changed ? scale : 1.0;
    const double line = changed ? lineHz : 0.0;
    for (int c = 0; c < 3; ++c)
      for (std::size_t k = 0; k < psd_[c].size(); ++k) {
        const double f = static_cast<double>(k) * bin;
        psd_[c][k] = k == 0 ? 0.0 : gain * m_.curveNt2PerHz(f, c, 0.25) * chi2(rng_);
        if (line > 0.0) {
          const double d = std::abs(f - line) / bin;
          if (d < 0.5)
            psd_[c][k] += linePsd;
          else if (d < 1.5)
            psd_[c][k] += 0.5 * linePsd;
        }
      }
    PsdFrame p;
    p.start = t_;
    t_ += static_cast<core::Tt2000Ns>(frameS_ * 1e9);
    p.end = t_;
    p.binHz = bin;
    for (int c = 0; c < 3; ++c) p.psd[c] = psd_[c];
    p.segments = 1;
    p.spinPeriodS = 4.0;
    return p;
  }
  core::Tt2000Ns time() const { return t_; }

 private:
  const NoiseFloorMonitor& m_;
  double fs_;
  int nfft_;
  double frameS_;
  core::Tt2000Ns t_ = kT0;
  std::array<std::vector<double>, 3> psd_;
  std::mt19937 rng_{12};
};

// Runs frames until `intervals` intervals are judged; returns each interval's (flags of any band,
// lines) summary.
struct Judged {
  std::uint8_t flags = 0;
  std::size_t lines = 0;
  double lineHz = 0.0;
  std::uint8_t lineComponents = 0;
  std::array<double, 3> firstBandRatio{};
};
std::vector<Judged> judge(NoiseFloorMonitor& m, FrameSource& src, int intervals) {
  std::vector<Judged> out;
  while (static_cast<int>(out.size()) < intervals) {
    if (!m.process(src.next()).intervalReady) continue;
    Judged j;
    for (const auto& b : m.interval().bands) j.flags |= b.flags;
    j.lines = m.interval().lines.size();
    if (j.lines > 0) {
      j.lineHz = m.interval().lines[0].frequencyHz;
      j.lineComponents = m.interval().lines[0].components;
    }
    j.firstBandRatio = m.interval().bands[0].ratio;
    out.push_back(j);
  }
  return out;
}

TEST(NoiseFloorMonitor, CleanStreamsFlagNothing) {
  for (core::BitRate rate : {core::BitRate::kNbr, core::BitRate::kHbr}) {
    NoiseFloorConfig c;
    c.rate = rate;
    NoiseFloorMonitor m(c, shippedCurve());
    // The spectra topic: 256 points every 5 s at NBR, 1024 every 2.3 s at HBR.
    FrameSource src(m, rate == core::BitRate::kNbr ? 256 : 1024,
                    rate == core::BitRate::kNbr ? 5.0 : 2.0);
    const auto j = judge(m, src, 40);
    for (std::size_t i = 0; i < j.size(); ++i) {
      EXPECT_EQ(j[i].flags, 0) << core::bitRateName(rate) << " interval " << i;
      EXPECT_EQ(j[i].lines, 0u) << core::bitRateName(rate) << " interval " << i << " "
                                << j[i].lineHz;
    }
    // The median of chi-squared(2 x 12) / 24 is 0.97 of the mean.
    EXPECT_NEAR(j[5].firstBandRatio[2], 0.97, 0.15);
    EXPECT_EQ(m.intervalsJudged(), 40u);
  }
}

// A 3x PSD increase from 10 min on: the first interval after it is flagged, excess (3 > 2 x the
// curve) and increase (3 > 2 x the baseline of the clean intervals), on every band and component.
TEST(NoiseFloorMonitor, NoiseIncreaseFlaggedWithinOneInterval) {
  NoiseFloorMonitor m({}, shippedCurve());
  FrameSource src(m, 256, 5.0);
  src.scale = 3.0;
  src.changeAtS = 600.0;
  const auto j = judge(m, src, 11);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(j[i].flags, 0) << i;
  EXPECT_EQ(j[10].flags, kExcessX | kExcessY | kExcessZ | kIncreaseX | kIncreaseY | kIncreaseZ);
  EXPECT_EQ(m.interval().start, kT0 + 600 * kS);
  for (const auto& b : m.interval().bands) {
    EXPECT_EQ(b.flags, 0x3f) << "band " << b.band;
    EXPECT_NEAR(b.ratio[2] / b.baseline[2], 3.0, 0.75);
  }
}

// A 50 Hz line (HBR, 10 x the floor there in one bin) is found in the first interval that holds
// it, at 50 Hz to a bin, on every component; the bands' medians do not move.
TEST(NoiseFloorMonitor, LineFlaggedWithinOneInterval) {
  NoiseFloorConfig c;
  c.rate = core::BitRate::kHbr;
  NoiseFloorMonitor m(c, shippedCurve());
  FrameSource src(m, 1024, 2.0);
  src.lineHz = 50.0;
  src.linePsd = 30.0 * m.curveNt2PerHz(50.0, 2, 0.25);
  src.changeAtS = 300.0;
  const auto j = judge(m, src, 6);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(j[i].lines, 0u) << i;
  EXPECT_EQ(j[5].lines, 1u);
  EXPECT_NEAR(j[5].lineHz, 50.0, 450.0 / 1024);
  EXPECT_EQ(j[5].lineComponents, kExcessX | kExcessY | kExcessZ);
  EXPECT_EQ(j[5].flags, 0);
  const SpectralLine& l = m.interval().lines[0];
  EXPECT_GT(l.peakRatio, 15.0);
  EXPECT_EQ(l.widthBins, 3);
  // Excess power: 30 x floor in the centre bin plus 2 x 15 x floor beside it, times the bin width.
  EXPECT_NEAR(l.excessPowerNt2 / (60.0 * m.curveNt2PerHz(50.0, 2, 0.25) * 450.0 / 1024), 1.0, 0.2);
}

// A broad bump (wider than maxLineWidthBins) is not a line.
TEST(NoiseFloorMonitor, BroadEmissionIsNotALine) {
  NoiseFloorConfig c;
  c.rate = core::BitRate::kHbr;
  c.maxLineWidthBins = 1;
  NoiseFloorMonitor m(c, shippedCurve());
  FrameSource src(m, 1024, 2.0);
  src.lineHz = 50.0;
  src.linePsd = 30.0 * m.curveNt2PerHz(50.0, 2, 0.25);
  const auto j = judge(m, src, 3);
  EXPECT_EQ(j[2].lines, 0u);
}

// Paper 9.4.5: despun, the spin-plane components see the curve at f -+ f_spin; below f_cut in the
// spinning frame nothing is left. Z is the curve itself.
TEST(NoiseFloorMonitor, SpinDopplerMappingOfTheCurve) {
  const SensitivityCurve curve = shippedCurve();
  NoiseFloorMonitor m({}, curve);
  const auto col = SensitivityColumn::kNbr;
  EXPECT_DOUBLE_EQ(m.curveNt2PerHz(1.0, 2, 0.25), curve.psdNt2PerHz(1.0, col));
  EXPECT_DOUBLE_EQ(m.curveNt2PerHz(1.0, 0, 0.25),
                   0.5 * (curve.psdNt2PerHz(0.75, col) + curve.psdNt2PerHz(1.25, col)));
  EXPECT_DOUBLE_EQ(m.curveNt2PerHz(0.3, 1, 0.25),
                   0.5 * curve.psdNt2PerHz(0.55, col));  // 0.05 < f_cut
  EXPECT_DOUBLE_EQ(m.curveNt2PerHz(1.0, 0, std::nan("")), curve.psdNt2PerHz(1.0, col));
  NoiseFloorConfig off;
  off.spinDoppler = false;
  NoiseFloorMonitor n(off, curve);
  EXPECT_DOUBLE_EQ(n.curveNt2PerHz(1.0, 0, 0.25), curve.psdNt2PerHz(1.0, col));
}

TEST(NoiseFloorMonitor, FramesOfAnotherSizeResetAndEmptyOnesAreIgnored) {
  NoiseFloorMonitor m({}, shippedCurve());
  FrameSource a(m, 256, 5.0);
  judge(m, a, 3);
  PsdFrame empty = a.next();
  empty.segments = 0;
  m.process(empty);
  EXPECT_EQ(m.framesIgnored(), 1u);
  FrameSource b(m, 128, 5.0);
  m.process(b.next());
  EXPECT_EQ(m.framesIgnored(), 2u);
  EXPECT_EQ(m.flush().intervalReady, true);
  EXPECT_EQ(m.interval().frames, 1);
  EXPECT_TRUE(std::isnan(m.interval().bands[0].baseline[0]));  // the baselines started again
}

TEST(NoiseFloorMonitor, InvalidConfigurationNamesTheField) {
  auto field = [](const NoiseFloorConfig& c) {
    try {
      NoiseFloorMonitor m(c, shippedCurve());
    } catch (const core::ConfigError& e) {
      return e.field();
    }
    return std::string("accepted");
  };
  NoiseFloorConfig c;
  c.bands = {{1.0, 20.0}};  // above the NBR Nyquist
  EXPECT_EQ(field(c), "monitors.noise.bands[0]");
  c = {};
  c.excessThreshold = 1.0;
  EXPECT_EQ(field(c), "monitors.noise.excess_threshold");
  c = {};
  c.minBaselineIntervals = 40;
  EXPECT_EQ(field(c), "monitors.noise.min_baseline_intervals");
  c = {};
  c.maxLineWidthBins = 20;
  EXPECT_EQ(field(c), "monitors.noise.max_line_width_bins");
  EXPECT_EQ(field(NoiseFloorConfig{}), "accepted");
}

}  // namespace
}  // namespace staff::monitors
