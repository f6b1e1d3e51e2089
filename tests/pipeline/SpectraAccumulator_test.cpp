// Tests of the DC cadence and the spectra accumulator (the dc.sr2 and spectra topics and the batch
// products share them): the live tiling, and the batch tiling's independence of where the input
// starts (reprocessing day files).
#include "pipeline/SpectraAccumulator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "pipeline/DcCadence.hpp"

namespace staff::pipeline {
namespace {

std::vector<CalibratedSample> stream(core::Tt2000Ns t0, int n, core::BitRate rate) {
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.1);
  std::vector<CalibratedSample> out;
  const core::SampleClock clock(t0, core::sampleRateHz(rate));
  for (int k = 0; k < n; ++k) {
    CalibratedSample s;
    s.sampleIndex = static_cast<std::uint64_t>(k);
    s.time = clock.timeNs(k);
    s.rate = rate;
    const double t = static_cast<double>(k) / static_cast<double>(core::sampleRateHz(rate));
    s.bSr2 = core::Vec3<core::frame::Sr2>(std::sin(2 * M_PI * 6 * t) + noise(rng), noise(rng),
                                          noise(rng));
    s.dcSr2 = core::Vec3<core::frame::Sr2>(10.0, 0.0, 0.0);
    out.push_back(s);
  }
  return out;
}

const core::Tt2000Ns kT0 = *core::parseUtcIso("2003-01-01T00:00:00Z");

TEST(DcCadence, FirstSampleAtOrAfterEachMultipleWhereverTheStreamStarts) {
  const auto s = stream(kT0 + 123'456'789, 25 * 10, core::BitRate::kNbr);
  DcCadence a(1.0), b(1.0);
  std::vector<core::Tt2000Ns> all, later;
  for (const auto& x : s)
    if (a.take(x)) all.push_back(x.time);
  for (std::size_t i = 37; i < s.size(); ++i)
    if (b.take(s[i])) later.push_back(s[i].time);
  // The first sample, then the first at or after each whole TT2000 second: 10 of them in the
  // 10 s from 0.123 s (TT2000 seconds fall at .816 s of UTC).
  ASSERT_EQ(all.size(), 11u);
  for (std::size_t i = 1; i < all.size(); ++i) EXPECT_LT(all[i] % core::kNsPerSecond, 40'000'000);
  // A stream starting later takes the same samples from its second slot on.
  ASSERT_GE(later.size(), 2u);
  EXPECT_EQ(
      std::vector<core::Tt2000Ns>(later.begin() + 1, later.end()),
      std::vector<core::Tt2000Ns>(all.end() - static_cast<long>(later.size()) + 1, all.end()));
}

TEST(DcCadence, SamplesWithoutDcFieldAreNotTaken) {
  auto s = stream(kT0, 25 * 3, core::BitRate::kNbr);
  for (auto& x : s) x.dcSr2 = core::Vec3<core::frame::Sr2>(kNaN, kNaN, 0.0);
  DcCadence c(1.0);
  for (const auto& x : s) EXPECT_FALSE(c.take(x));
}

TEST(SpectraAccumulator, LiveIntervalsTileTheTimeAxis) {
  const auto s = stream(kT0, 450 * 10, core::BitRate::kHbr);
  SpectraAccumulator acc({4.0, 256, 1024, SpectraTiling::kFromSegmentStart});
  std::vector<SpectrumResult> out;
  for (const auto& x : s) acc.add(x, out);
  acc.endSegment(s.back().time, out);
  ASSERT_EQ(out.size(), 3u);  // [0, 4), [4, 8), [8, end]
  EXPECT_EQ(out[0].start, s.front().time);
  EXPECT_EQ(out[0].end, out[1].start);
  EXPECT_EQ(out[1].end, out[2].start);
  EXPECT_EQ(out[2].end, s.back().time);
  EXPECT_EQ(out[0].nfft, 1024);
  // The 6 Hz line: the largest bin of x is the one nearest 6 Hz.
  const auto& p = out[0].psd.psd[0];
  const auto peak = std::max_element(p.begin(), p.end()) - p.begin();
  EXPECT_NEAR(out[0].psd.frequencyHz[static_cast<std::size_t>(peak)], 6.0, 450.0 / 1024);
}

TEST(SpectraAccumulator, BatchIntervalsDependOnlyOnTheirOwnSamples) {
  const auto s = stream(kT0 + 700'000'000, 450 * 30, core::BitRate::kHbr);
  auto run = [&](std::size_t from) {
    SpectraAccumulator acc({4.0, 256, 1024, SpectraTiling::kAlignedUtc});
    std::vector<SpectrumResult> out;
    for (std::size_t i = from; i < s.size(); ++i) acc.add(s[i], out);
    acc.endSegment(s.back().time, out);
    return out;
  };
  const auto whole = run(0), later = run(450 * 5 + 77);
  ASSERT_GE(whole.size(), 7u);
  // Every spectrum of the later run but its first (a partial interval) is one of the whole run's.
  for (std::size_t i = 1; i < later.size(); ++i) {
    const auto it = std::find_if(whole.begin(), whole.end(),
                                 [&](const auto& w) { return w.start == later[i].start; });
    ASSERT_NE(it, whole.end());
    EXPECT_EQ(it->end, later[i].end);
    EXPECT_EQ(it->psd.psd, later[i].psd.psd);  // bit for bit
    EXPECT_EQ(it->psd.segments, later[i].psd.segments);
  }
  // Intervals are the UTC multiples of 4 s: interior spectra start at the first sample of one.
  for (std::size_t i = 1; i + 1 < whole.size(); ++i)
    EXPECT_LT(
        (whole[i].start - *core::parseUtcIso("2003-01-01T00:00:00Z")) % (4 * core::kNsPerSecond),
        2'222'223);
}

TEST(SpectraAccumulator, FlaggedSamplesLeaveTheirWelchSegmentsOut) {
  auto s = stream(kT0, 450 * 4, core::BitRate::kHbr);
  for (std::size_t i = 0; i < 100; ++i) s[i].flags = core::kNoSpinFit;
  SpectraAccumulator acc({4.0, 256, 1024, SpectraTiling::kAlignedUtc});
  std::vector<SpectrumResult> out;
  for (const auto& x : s) acc.add(x, out);
  acc.endSegment(s.back().time, out);
  // One 4 s interval of 1800 samples: Welch segments [0, 1024) (flagged samples) and [512, 1536).
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].psd.segments, 1);
}

}  // namespace
}  // namespace staff::pipeline
