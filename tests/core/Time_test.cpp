// Tests of core/Time: TT2000, CUC (ICD 3), UTC text with leap seconds, sample clocks.
#include "core/Time.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <random>

namespace staff::core {
namespace {

TEST(Time, Tt2000EpochIsJ2000Tt) {
  // TT2000 = 0 at 2000-01-01T12:00:00 TT = 11:58:55.816 UTC (TT - UTC = 32 s + 32.184 s).
  EXPECT_EQ(parseUtcIso("2000-01-01T11:58:55.816Z"), 0);
  EXPECT_EQ(formatUtcIso(0, 3), "2000-01-01T11:58:55.816Z");
}

TEST(Time, KnownCdfValuesAroundLeapSecond2016) {
  // CDF's TT2000 for 2017-01-01T00:00:00 UTC is 536500869184000000.
  EXPECT_EQ(parseUtcIso("2017-01-01T00:00:00Z"), 536500869184000000);
  EXPECT_EQ(parseUtcIso("2016-12-31T23:59:60Z"), 536500868184000000);
  EXPECT_EQ(parseUtcIso("2016-12-31T23:59:59.5Z"), 536500867684000000);
  EXPECT_EQ(formatUtcIso(536500868184000000, 0), "2016-12-31T23:59:60Z");
  EXPECT_EQ(formatUtcIso(536500869184000000, 9), "2017-01-01T00:00:00.000000000Z");
  // No leap second at the end of 2015-12-31.
  EXPECT_FALSE(parseUtcIso("2015-12-31T23:59:60Z").has_value());
}

TEST(Time, RejectsMalformedText) {
  EXPECT_FALSE(parseUtcIso("").has_value());
  EXPECT_FALSE(parseUtcIso("2001-13-01T00:00:00").has_value());
  EXPECT_FALSE(parseUtcIso("2001-01-01 00:00").has_value());
  EXPECT_FALSE(parseUtcIso("2001-01-01T00:00:00.").has_value());
  EXPECT_FALSE(parseUtcIso("2001-01-01T00:00:00.1234567890").has_value());
  EXPECT_FALSE(parseUtcIso("1960-01-01T00:00:00").has_value());  // before integral TAI-UTC
}

TEST(Time, CucToTt2000MatchesTheIcdOffset) {
  // ICD 3 / issue 2: TT2000 = TAI seconds since 1958 minus 1325419167.816 s.
  EXPECT_EQ(cucToTt2000(CucTime{1325419167, 0}), -816'000'000);
  // fine = 2^15 is exactly half a second.
  EXPECT_EQ(cucToTt2000(CucTime{1325419168, 32768}), 184'000'000 + 500'000'000);
  // fine = 1: 15258.789 ns rounds to 15259.
  EXPECT_EQ(cucToTt2000(CucTime{0, 1}) - cucToTt2000(CucTime{0, 0}), 15259);
}

TEST(Time, CucRoundTripIsWithinHalfATick) {
  std::mt19937_64 rng(12345);
  std::uniform_int_distribution<std::int64_t> dist(-1'000'000'000'000'000'000,
                                                   2'000'000'000'000'000'000);
  for (int i = 0; i < 10000; ++i) {
    const Tt2000Ns t = dist(rng);
    const auto cuc = tt2000ToCuc(t);
    ASSERT_TRUE(cuc.has_value());
    EXPECT_LE(std::llabs(cucToTt2000(*cuc) - t), 7630);  // half of 2^-16 s, rounded up
    EXPECT_EQ(tt2000ToCuc(cucToTt2000(*cuc)), cuc);      // CUC -> TT2000 -> CUC is exact
  }
  EXPECT_FALSE(tt2000ToCuc(-kTaiSince1958AtTt2000EpochNs - 1).has_value());
}

TEST(Time, SampleClockIsExactRational) {
  const SampleClock hbr(1000, 450);
  EXPECT_EQ(hbr.timeNs(0), 1000);
  EXPECT_EQ(hbr.timeNs(9), 1000 + 20'000'000);  // 9 samples at 450 Hz = 20 ms exactly
  EXPECT_EQ(hbr.timeNs(1), 1000 + 2'222'222);   // 2222222.22 rounds down
  EXPECT_EQ(hbr.timeNs(4), 1000 + 8'888'889);   // 8888888.89 rounds up
  EXPECT_EQ(hbr.timeNs(-9), 1000 - 20'000'000);
  // 10^12 samples do not overflow and stay exact.
  EXPECT_EQ(hbr.timeNs(450'000'000'000), 1000 + 1'000'000'000'000'000'000);
  EXPECT_DOUBLE_EQ(hbr.secondsFrom(1000, 1), 1.0 / 450.0);
  EXPECT_NEAR(hbr.secondsFrom(1000 + 1'000'000'000'000'000'000, 450'000'000'001), 1.0 / 450.0,
              1e-15);
  EXPECT_EQ(hbr.nearestIndex(1000 + 20'000'000), 9);
}

TEST(Time, SampleCursorGivesTheClocksBits) {
  // Every rate of the ICD and odd ones, from sample 0 and from later starts, against a reference
  // far before and after t0: the same nanoseconds and the same double seconds as SampleClock.
  for (const std::int64_t rate : {1LL, 7LL, 25LL, 450LL, 999LL, 1'000'000'007LL}) {
    const SampleClock clock(*parseUtcIso("2016-12-31T23:59:58Z") + 123'456'789, rate);
    for (const std::int64_t k0 : {0LL, 1LL, 449LL, 1'234'567LL}) {
      SampleCursor cur(clock, k0);
      for (std::int64_t k = k0; k < k0 + 2000; ++k, cur.next()) {
        ASSERT_EQ(cur.index(), k);
        ASSERT_EQ(cur.timeNs(), clock.timeNs(k)) << rate << " " << k;
        for (const Tt2000Ns ref :
             {clock.t0(), clock.t0() - 86'400 * kNsPerSecond, clock.timeNs(k) + 3})
          ASSERT_EQ(cur.secondsFrom(ref), clock.secondsFrom(ref, k)) << rate << " " << k;
      }
    }
  }
}

TEST(Time, JulianDateSplitKeepsPrecision) {
  const auto jd = tt2000ToJulianDateTt(86400LL * 1'000'000'000 * 365 + 43'200'000'000'000);
  EXPECT_DOUBLE_EQ(jd.jd1, 2451545.0 + 365.0);
  EXPECT_DOUBLE_EQ(jd.jd2, 0.5);
  const auto neg = tt2000ToJulianDateTt(-1);
  EXPECT_DOUBLE_EQ(neg.jd1, 2451544.0);
  EXPECT_NEAR(neg.jd2, 1.0 - 1.0 / 86400e9, 1e-16);
}

// UtcConverter against formatUtcIso (ERFA per call) and Unix time across the 2016-12-31 leap
// second.
TEST(Time, UtcConverterMatchesFormatUtcIsoAcrossTheLeapSecond) {
  const Tt2000Ns leapStart = *parseUtcIso("2016-12-31T23:59:60Z");
  UtcConverter conv;
  std::mt19937_64 rng(99);
  std::uniform_int_distribution<std::int64_t> offset(-3 * kNsPerSecond, 3 * kNsPerSecond);
  for (int i = 0; i < 5000; ++i) {
    const Tt2000Ns t = leapStart + offset(rng);
    std::string iso;
    conv.appendIso(t, iso);
    ASSERT_EQ(iso, formatUtcIso(t, 9)) << t;
  }
  // 450 Hz samples through the leap second: Unix time steps by 1/450 s except inside 23:59:60,
  // where it stays at 23:59:59.999999999; it never decreases.
  const std::int64_t unix2017 = 1483228800LL * kNsPerSecond;  // 2017-01-01T00:00:00Z
  EXPECT_EQ(conv.unixNs(leapStart + kNsPerSecond), unix2017);
  EXPECT_EQ(conv.unixNs(leapStart - 1), unix2017 - 1);
  EXPECT_EQ(conv.unixNs(leapStart), unix2017 - 1);
  EXPECT_EQ(conv.unixNs(leapStart + kNsPerSecond - 1), unix2017 - 1);
  EXPECT_EQ(conv.unixNs(leapStart - kNsPerSecond / 2), unix2017 - kNsPerSecond / 2);
  std::int64_t last = std::numeric_limits<std::int64_t>::min();
  const SampleClock clock(leapStart - 2 * kNsPerSecond, 450);
  for (int k = 0; k < 450 * 4; ++k) {
    const std::int64_t u = conv.unixNs(clock.timeNs(k));
    EXPECT_GE(u, last);
    last = u;
  }
  // Far from a leap second: Unix = TT2000 - (TT - UTC) with TT - UTC = 32.184 + 37 s in 2017+.
  const Tt2000Ns t2020 = *parseUtcIso("2020-06-01T12:34:56.123456789Z");
  EXPECT_EQ(conv.unixNs(t2020), 1591014896123456789LL);
  std::string iso;
  conv.appendIso(t2020, iso);
  EXPECT_EQ(iso, "2020-06-01T12:34:56.123456789Z");
}

}  // namespace
}  // namespace staff::core
