// The deconvolver's sample history: values by segment index and prefix counts survive appends in
// any chunking and drops from the front; drops wait for their threshold.
#include "calibration/SampleHistory.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace staff::calibration {
namespace {

std::vector<CalInputSample> randomSamples(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<CalInputSample> v(n);
  for (std::size_t i = 0; i < n; ++i) {
    v[i].volts = {u(rng), u(rng), u(rng)};
    v[i].fitPhaseRad = i % 11 == 3 ? kUnknown : 3.0 * u(rng);
    v[i].spinPeriodS = 4.0 + u(rng);
    v[i].flags = i % 17 == 5 ? core::kSlewLimited : 0u;
  }
  return v;
}

// Brute-force counts over [a, b) clamped to the `length` samples received.
struct Counts {
  std::int64_t valid = 0, phased = 0, bad = 0;
};
Counts bruteCounts(const std::vector<CalInputSample>& v, std::int64_t length, std::int64_t a,
                   std::int64_t b) {
  Counts c;
  for (std::int64_t i = std::max<std::int64_t>(a, 0); i < std::min(b, length); ++i) {
    const auto& s = v[static_cast<std::size_t>(i)];
    const bool bad = (s.flags & core::kBadInputMask) != 0;
    c.valid += bad ? 0 : 1;
    c.phased += !bad && std::isfinite(s.fitPhaseRad) ? 1 : 0;
    c.bad += bad ? 1 : 0;
  }
  return c;
}

TEST(SampleHistory, ValuesAndCountsSurviveChunkedAppendsAndDrops) {
  const auto in = randomSamples(5000, 7);
  for (std::size_t chunk : {std::size_t{1}, std::size_t{7}, std::size_t{1000}, in.size()}) {
    SampleHistory h;
    h.reserve(2048);
    std::int64_t drops = 0;
    for (std::size_t i = 0; i < in.size(); i += chunk) {
      const std::size_t n = std::min(chunk, in.size() - i);
      h.append(std::span(in).subspan(i, n));
      ASSERT_EQ(h.length(), static_cast<std::int64_t>(i + n));
      // Keep the last 300 samples, drop in batches of at least 500.
      if (h.dropBefore(h.length() - 300, 500)) ++drops;
      ASSERT_LE(h.length() - h.base(), 300 + 500 + static_cast<std::int64_t>(chunk));
      // Every kept sample by its segment index.
      for (std::int64_t s = h.base(); s < h.length(); s += 37) {
        const auto& ref = in[static_cast<std::size_t>(s)];
        const std::size_t x = h.at(s);
        for (int c = 0; c < 3; ++c)
          ASSERT_EQ(h.volts(c)[x], ref.volts[static_cast<std::size_t>(c)]);
        ASSERT_EQ(h.flags()[x], ref.flags);
        ASSERT_EQ(h.valid()[x], (ref.flags & core::kBadInputMask) ? 0.0 : 1.0);
        if (std::isfinite(ref.fitPhaseRad)) {
          ASSERT_EQ(h.cosines()[x], std::cos(ref.fitPhaseRad));
          ASSERT_EQ(h.sines()[x], std::sin(ref.fitPhaseRad));
        } else {
          ASSERT_EQ(h.cosines()[x], 0.0);
          ASSERT_EQ(h.sines()[x], 0.0);
        }
      }
      // Counts over ranges that start at or after base, some past either end of the segment.
      for (std::int64_t a : {h.base(), h.base() + 13, h.length() - 5}) {
        for (std::int64_t len : {0, 1, 40, 299, 1000}) {
          const Counts c = bruteCounts(in, h.length(), a, a + len);
          ASSERT_EQ(h.validIn(a, a + len), c.valid);
          ASSERT_EQ(h.phasedIn(a, a + len), c.phased);
          ASSERT_EQ(h.badIn(a, a + len), c.bad);
        }
      }
    }
    EXPECT_GE(drops, chunk == in.size() ? 1 : 5) << "chunk " << chunk;
    h.reset();
    EXPECT_EQ(h.length(), 0);
    EXPECT_EQ(h.base(), 0);
    EXPECT_EQ(h.validIn(0, 10), 0);
  }
}

TEST(SampleHistory, DropsWaitForTheThreshold) {
  const auto in = randomSamples(1000, 3);
  SampleHistory h;
  h.append(in);
  EXPECT_FALSE(h.dropBefore(499, 500));  // 499 droppable: below the threshold
  EXPECT_EQ(h.base(), 0);
  EXPECT_TRUE(h.dropBefore(500, 500));
  EXPECT_EQ(h.base(), 500);
  EXPECT_EQ(h.volts(0)[h.at(500)], in[500].volts[0]);
  EXPECT_FALSE(h.dropBefore(400, 1));  // before base: nothing to drop
  EXPECT_TRUE(h.dropBefore(5000, 1));  // past the end: everything received
  EXPECT_EQ(h.base(), 1000);
  EXPECT_EQ(h.badIn(1000, 2000), 0);
}

}  // namespace
}  // namespace staff::calibration
